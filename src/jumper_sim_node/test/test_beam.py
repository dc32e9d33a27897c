"""Beam model of the snap (Sec. 3.5): closed forms, the 1-DOF limit, conservation, symmetry,
convergence and the paper's transition times."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jumper_analysis.metrics.jump import jump_metrics
from jumper_description import load_description
from jumper_sim_node.models.beam.parts import BeamError, LinearConstraint
from jumper_sim_node.models.beam.snap import simulate_beam_snap
from jumper_sim_node.models.beam.structure import build_structure
from jumper_sim_node.models.beam.system import System
from jumper_sim_node.models.prb import snap as prb_snap
from jumper_sim_node.models.prb.dynamics import PrbParameters, contact_acceleration
from jumper_sim_node.models.prb.kinematics import kinematics

D = load_description()


def _cantilever(n, a=0.12, EI=0.047, EA=2.0e6):
    X0 = np.column_stack([np.linspace(0.0, a, n + 1), np.zeros(n + 1)])
    return System(X0, np.arange(n), np.arange(1, n + 1), np.full(n, EA), np.full(n, EI),
                  np.zeros(n + 1), np.zeros(n + 1), np.zeros(3 * (n + 1)),
                  lconstraints=[LinearConstraint((k,), (1.0,)) for k in range(3)])


@pytest.mark.parametrize('turn', [70.0, 270.0])
def test_constant_end_moment_bends_a_cantilever_into_a_circle(turn):
    """Nodes on the circle of radius EI/M through the clamp, tip rotation M a / EI."""
    n, a, EI = 40, 0.12, 0.047
    s = _cantilever(n, a, EI)
    M = EI * math.radians(turn) / a
    u, lam = np.zeros(s.ndof), None
    for k in range(1, 9):
        s.f_ext[3 * n + 2] = M * k / 8
        u, lam, _ = s.solve_static(u, lam)
    x, z = s.X0[:, 0] + u[0::3], s.X0[:, 1] + u[1::3]
    R = EI / M
    assert np.max(np.abs(np.hypot(x, z - R) - R)) / R <= 1e-6
    assert u[-1] == pytest.approx(math.radians(turn), rel=1e-9)


def test_element_tangent_is_the_derivative_of_the_forces():
    s = _cantilever(6)
    u = np.random.default_rng(1).normal(size=s.ndof) * 2e-3
    f, K = s.element_force_tangent(u)
    h = 1e-7
    for i in range(3):          # dofs of the first element's first node
        up, um = u.copy(), u.copy()
        up[i] += h
        um[i] -= h
        fd = (s.element_force_tangent(up)[0] - s.element_force_tangent(um)[0]) / (2 * h)
        assert np.allclose(K[0, :, i], fd[0], rtol=1e-5, atol=1e-6 * np.max(np.abs(K[0])))
    # forces are the gradient of the strain energy
    i = 7
    up, um = u.copy(), u.copy()
    up[i] += h
    um[i] -= h
    grad = (s.strain_energy(up) - s.strain_energy(um)) / (2 * h)
    fg = np.bincount(s.edofs.ravel(), weights=f.ravel(), minlength=s.ndof)
    assert fg[i] == pytest.approx(grad, rel=1e-6)


def _prb_liftoff(case):
    """Eq. 14 integrated to the zero of the foot force (independent of jumper_analysis)."""
    p = PrbParameters.from_description(D, case=case, gravity=0.0)

    def rhs(t, y):
        return [y[1], contact_acceleration(p, y[0], y[1], f1_active=False)[0]]

    def force(t, y):
        return contact_acceleration(p, y[0], y[1], f1_active=False)[1]
    force.terminal = True
    sol = solve_ivp(rhs, (0.0, 0.05), [D.snap.start_angle, 0.0], events=force, rtol=1e-11,
                    atol=1e-12, method='DOP853')
    t = sol.t_events[0][0]
    th, thd = sol.y_events[0][0]
    k = kinematics(p.geometry, th)
    ke = p.geometry.m * ((k.xb_d * thd) ** 2 + (k.xt_d * thd) ** 2)    # Eq. 16
    return t, ke


@pytest.mark.parametrize('case', ['without', 'with'])
def test_circular_leaf_reproduces_the_one_dof_model(case):
    r = simulate_beam_snap(D, case, circular=True, tol=1e-7)
    j = jump_metrics(r.trajectory)
    t, ke = _prb_liftoff(case)
    assert j.transition_time_s == pytest.approx(t, rel=5e-3)
    assert j.vertical_ke_j == pytest.approx(ke, rel=5e-3)


def test_circular_leaf_reproduces_prb_snap():
    for case in ('without', 'with'):
        ref = prb_snap.simulate_snap(D, case, gravity=0.0)
        jr = jump_metrics(ref.trajectory)
        j = jump_metrics(simulate_beam_snap(D, case, circular=True, tol=1e-7).trajectory)
        assert j.transition_time_s == pytest.approx(jr.transition_time_s, rel=5e-3)
        assert j.vertical_ke_j == pytest.approx(jr.vertical_ke_j, rel=5e-3)


def test_alpha_zero_conserves_energy_up_to_liftoff():
    """alpha = 0 (trapezoidal rule, constant step): E = T + V conserved to 1e-4 up to
    liftoff, the drift falling as h^2."""
    drift = {}
    for h in (8e-6, 16e-6):
        r = simulate_beam_snap(D, 'with', hht_alpha=0.0, fixed_step=h)
        tr = r.trajectory
        E = tr.extras['energy'][tr.t <= r.liftoff_time]
        drift[h] = np.max(np.abs(E - E[0])) / abs(E[0])
    assert drift[8e-6] <= 1e-4
    assert drift[16e-6] / drift[8e-6] > 2.5


def test_full_model_equals_the_half_model():
    half = simulate_beam_snap(D, 'with', tol=1e-5)
    full = simulate_beam_snap(D, 'with', tol=1e-5, full=True)
    jh, jf = jump_metrics(half.trajectory), jump_metrics(full.trajectory)
    assert full.trajectory.total_mass == pytest.approx(half.trajectory.total_mass, rel=1e-12)
    assert jf.transition_time_s == pytest.approx(jh.transition_time_s, rel=1e-6)
    assert jf.vertical_ke_j == pytest.approx(jh.vertical_ke_j, rel=1e-6)
    nodes = full.liftoff_shape['nodes']
    n = full.n_elements + 1
    # the left leaf is the mirror image of the right one
    assert np.allclose(nodes[n:, 0], -nodes[:n, 0], atol=1e-9)
    assert np.allclose(nodes[n:, 1], nodes[:n, 1], atol=1e-9)


def test_element_convergence_is_monotone():
    ts = [simulate_beam_snap(D, 'without', n_elements=ne, tol=3e-6).liftoff_time
          for ne in (10, 20, 40)]
    d1, d2 = abs(ts[1] - ts[0]), abs(ts[2] - ts[1])
    assert d2 < d1
    assert d2 / ts[2] < 2e-3


@pytest.mark.parametrize('case,paper', [('without', 6.4e-3), ('with', 7.4e-3)])
def test_simplified_transition_time_matches_the_paper(case, paper):
    r = simulate_beam_snap(D, case)
    j = jump_metrics(r.trajectory)
    assert j.transition_time_s == pytest.approx(paper, rel=0.03)
    # the integrator's own crossing, the Lagrange multiplier's and jump_metrics' agree
    assert r.liftoff_time == pytest.approx(j.liftoff_time_s, rel=1e-9)
    assert r.reaction_liftoff_time == pytest.approx(j.liftoff_time_s, rel=2e-3)
    tr = r.trajectory
    assert tr.total_mass == pytest.approx(D.masses.total)
    assert tr.contact[0] and not tr.contact[-1]
    assert r.liftoff_shape['nodes'].shape == (D.beam.leaf_elements + 1, 2)


def test_distributed_mass_model_has_the_whole_mass_and_lifts_off():
    """The distributed-mass rows: at the default step tolerance the report's 8.480 ms and
    0.1105 J (README, Table 1 beam rows; issue 9 holds them to 0.1 %); a 10 x coarser
    tolerance within 0.2 % of it. Source of the 0.2 %: the measured step convergence of
    t_lift, 0.074 % from tol 1e-5 to 1e-6 and 0.061 % from 1e-6 to 1.25e-7 (falling), so
    the coarse run's error stays below their sum with margin."""
    st = build_structure(D, 'with', mass_model='distributed')
    assert st.total_mass == pytest.approx(D.masses.total, rel=1e-12)
    r = simulate_beam_snap(D, 'with', mass_model='distributed', sample_rate_hz=100e3)
    j = jump_metrics(r.trajectory)
    assert j.transition_time_s == pytest.approx(8.480e-3, rel=1e-3)
    assert j.vertical_ke_j == pytest.approx(0.1105, rel=1e-3)
    assert np.allclose(np.diff(r.trajectory.t), 1e-5)
    # the 100 kHz samples locate the crossing to a fraction of their 10 us spacing
    assert j.transition_time_s == pytest.approx(r.liftoff_time, abs=1e-5)
    coarse = simulate_beam_snap(D, 'with', mass_model='distributed', tol=1e-5)
    assert coarse.liftoff_time == pytest.approx(r.liftoff_time, rel=2e-3)


def test_bad_input_and_failures_are_clear():
    with pytest.raises(ValueError, match='case'):
        simulate_beam_snap(D, 'sideways')
    with pytest.raises(ValueError, match='mass_model'):
        simulate_beam_snap(D, mass_model='heavy')
    with pytest.raises(ValueError, match='hht_alpha'):
        simulate_beam_snap(D, hht_alpha=0.5)
    with pytest.raises(BeamError, match=r'step limit .* t = '):
        simulate_beam_snap(D, max_steps=5)
    with pytest.raises(BeamError, match=r'no liftoff within'):
        simulate_beam_snap(D, t_max=1e-3)


def test_assembled_tangent_is_the_derivative_of_the_residual():
    """The whole Newton matrix (elements, F2 springs, attached tape masses with gravity,
    point constraints and their Hessians) against central differences of the residual:
    static part [F; s g] in (u, lam), and the inertia part with a = a0 + cm du,
    v = v0 + cv du; once as built, once with the leaf softened 1e6 x so that the small
    spring, mass and constraint terms are not lost beside the element stiffness."""
    import dataclasses

    from jumper_sim_node.models.beam.assembly import band_to_dense
    from jumper_sim_node.models.beam.structure import place_structure
    st = build_structure(D, 'with', mass_model='distributed', gravity=9.81)
    u, _ = place_structure(st, D.snap.start_angle)
    for c in st.rotation_constraints:
        c.active = False
    rng = np.random.default_rng(3)
    u = u + rng.normal(size=st.system.ndof) * 1e-4
    for soft in (1.0, 1e-6):
        s = dataclasses.replace(st.system, EA=st.system.EA * soft, EI=st.system.EI * soft)
        P = s.pattern()
        lam = rng.normal(size=P['nc'])
        sc = s.constraint_scale()
        n, h = s.ndof, 1e-7

        def static(x, s=s, n=n, sc=sc):
            F, _, g, _, _ = s.assemble(x[:n], x[n:], scale=sc, want_k=False)
            return np.concatenate([F, sc * g])

        x0 = np.concatenate([u, lam])
        A = band_to_dense(s.assemble(u, lam, scale=sc)[3], P)
        fd = np.column_stack([(static(x0 + h * e) - static(x0 - h * e)) / (2 * h)
                              for e in np.eye(len(x0))])
        assert np.allclose(A, fd, rtol=1e-6, atol=1e-8 * np.max(np.abs(A)))
        v0, a0 = rng.normal(size=n), rng.normal(size=n) * 100.0
        cm, cv = 3e8, 2e4

        def inertia(du, *, s=s, lam=lam, v0=v0, a0=a0, cm=cm, cv=cv, sc=sc):
            return s.assemble(u + du, lam, kstat=0.0, vel=v0 + cv * du, acc=a0 + cm * du,
                              cm=cm, cv=cv, scale=sc, want_k=False)[1]

        Ad = band_to_dense(s.assemble(u, lam, kstat=0.0, vel=v0, acc=a0, cm=cm, cv=cv,
                                      scale=sc)[3], P)[:n, :n]
        fdd = np.column_stack([(inertia(h * e) - inertia(-h * e)) / (2 * h)
                               for e in np.eye(n)])
        assert np.allclose(Ad, fdd, rtol=1e-6, atol=1e-8 * np.max(np.abs(Ad)))
