"""The paper-mode 1-DOF snap (Santer Sec. 3.4) against Table 1, conservation and convergence."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.models.prb import dynamics as dyn
from jumper_sim_node.models.prb.batch import batch_snap, batch_snap_description, stack_geometries
from jumper_sim_node.models.prb.kinematics import Geometry
from jumper_sim_node.models.prb.snap import (
    DEFAULT_DT,
    SnapError,
    scalar_model,
    simulate_snap,
    snap_parameters,
)
from jumper_sim_node.models.trajectory import STREAM_FIELDS, Trajectory

D = load_description()
G = D.environment.gravity


@pytest.fixture(scope='module')
def runs():
    """Default-step RK4 and adaptive runs of the three readings (gravity 0, Eq. 4)."""
    out = {}
    for key, case, f2 in (('without', 'without', None), ('with', 'with', None),
                          ('2f2', 'with', 2)):
        out[key] = simulate_snap(D, case, f2_springs_per_half=f2)
        out[key + '/adaptive'] = simulate_snap(D, case, f2_springs_per_half=f2,
                                               integrator='adaptive')
    return out


# --- the one formulation ------------------------------------------------------------------
@pytest.mark.parametrize('case,gravity,f2', [('without', 0.0, None), ('with', 0.0, None),
                                             ('with', 9.81, 2), ('without', 9.81, None)])
def test_scalar_fast_path_equals_prb_dynamics(case, gravity, f2):
    p = snap_parameters(D, case, gravity=gravity, f2_springs_per_half=f2)
    contact, flight = scalar_model(p)
    rng = np.random.default_rng(1)
    # through the straight-leaf angle (35 deg, the sinc series branch) and beyond
    th = np.concatenate([np.radians(np.linspace(-1.0, 44.0, 181)),
                         [D.straight_leaf_angle + d for d in (-1e-3, -1e-5, 0.0, 1e-7, 3e-3)]])
    thd = rng.uniform(-50.0, 150.0, th.size)
    ref_thdd, ref_lam, _ = dyn.contact_acceleration(p, th, thd, 0.0, 0.0, f1_active=False)
    ref_fthdd, ref_zdd, _ = dyn.flight_acceleration(p, th, thd, 0.0, 0.0, f1_active=False)
    got = np.array([contact(a, b) for a, b in zip(th, thd)])
    fgot = np.array([flight(a, b) for a, b in zip(th, thd)])
    for x, ref in ((got[:, 0], ref_thdd), (got[:, 1], ref_lam), (fgot[:, 0], ref_fthdd),
                   (fgot[:, 1], ref_zdd)):
        assert np.all(np.abs(x - ref) <= 1e-12 * (np.abs(ref) + np.max(np.abs(ref)) * 1e-3))


# --- Table 1, analytic model --------------------------------------------------------------
def test_without_reset_actuation_matches_table1(runs):
    lo = runs['without'].liftoff
    assert lo.t == pytest.approx(0.0061, rel=0.02)            # transition time 6.1 ms
    assert lo.eq17_height(G) == pytest.approx(0.254, rel=0.04)  # Eq. 17 height 0.254 m
    assert lo.com_height(G) < lo.eq17_height(G)               # vibration KE is not height


def test_with_reset_actuation_transition_time(runs):
    assert runs['with'].liftoff.t == pytest.approx(0.0072, rel=0.05)
    # reset actuation absorbs energy: slower and lower than without
    assert runs['with'].liftoff.t > runs['without'].liftoff.t
    assert runs['with'].liftoff.ke_vertical < runs['without'].liftoff.ke_vertical


def test_literal_two_f2_reading_is_much_slower(runs):
    assert runs['2f2'].liftoff.t > 0.008
    assert runs['2f2'].liftoff.ke_vertical < runs['with'].liftoff.ke_vertical


def test_liftoff_is_the_zero_of_the_ground_force(runs):
    for key in ('without', 'with', '2f2'):
        r = runs[key]
        tr = r.trajectory
        lam = tr.extras['ground_force_per_foot']
        assert np.all(lam[:-1] > 0.0)
        scale = 2.0 * D.masses.lumped * np.max(np.abs(tr.a_com))
        assert abs(lam[-1]) < 1e-9 * scale                   # located, not "the step after"
        assert tr.t[-1] == r.liftoff.t == tr.event_liftoff_time
        assert tr.eq15_factor == pytest.approx(120.0 / 170.0)
        assert np.all(tr.extras['eq15_R'][:-1] < 0.0)          # Eq. 15's R rises to zero
        assert tr.ke_vertical[-1] == pytest.approx(r.liftoff.ke_vertical, rel=1e-12)


def test_gravity_variant_lifts_off_later():
    lo0 = simulate_snap(D, 'without').liftoff
    lo = simulate_snap(D, 'without', gravity=G)
    assert lo.trajectory.gravity == G
    # the ground force must reach zero while the centre of mass decelerates at g
    assert lo.liftoff.t > lo0.t
    assert lo.trajectory.a_com[-1] == pytest.approx(-G, rel=1e-9)


# --- conservation, convergence, cross-check -----------------------------------------------
@pytest.mark.parametrize('key', ['without', 'with', '2f2'])
def test_energy_conserved_at_default_step(runs, key):
    r = runs[key]
    assert r.dt == DEFAULT_DT
    assert r.energy_drift < 1e-9
    e = r.kinetic_energy + r.potential_energy
    assert np.ptp(e) < 1e-9 * r.kinetic_energy[-1]
    assert r.kinetic_energy[0] == 0.0


@pytest.mark.parametrize('case', ['without', 'with'])
def test_rk4_is_fourth_order(case):
    """theta at t = 5 ms (before liftoff) with h, h/2, h/4, h/8."""
    theta = []
    for n in (10, 20, 40, 80):
        tr = simulate_snap(D, case, dt=5e-3 / n, sample_rate_hz=200.0).trajectory
        assert tr.t[1] == 5e-3 and tr.contact[1]
        theta.append(tr.extras['theta'][1])
    d = np.abs(np.diff(theta))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


@pytest.mark.parametrize('key', ['without', 'with', '2f2'])
def test_rk4_and_adaptive_agree(runs, key):
    a, b = runs[key].liftoff, runs[key + '/adaptive'].liftoff
    assert a.t == pytest.approx(b.t, rel=1e-6)
    assert a.ke_vertical == pytest.approx(b.ke_vertical, rel=1e-6)
    assert a.theta == pytest.approx(b.theta, rel=1e-6)
    assert runs[key + '/adaptive'].energy_drift < 1e-9


@pytest.mark.parametrize('integrator', ['rk4', 'adaptive'])
def test_sampled_trajectory_converges_to_the_event(integrator):
    lo = simulate_snap(D, 'without', integrator=integrator).liftoff
    gaps, ke_gaps = [], []
    for rate in (1e3, 1e4, 1e5):
        tr = simulate_snap(D, 'without', integrator=integrator, sample_rate_hz=rate).trajectory
        k = np.arange(len(tr))
        assert np.allclose(tr.t, k / rate, rtol=0, atol=1e-15)
        assert tr.contact[:-1].all() and not tr.contact[-1]    # first sample after liftoff
        assert tr.t[-2] <= lo.t < tr.t[-1]
        assert tr.event_liftoff_time == pytest.approx(lo.t, rel=1e-9)
        gaps.append(tr.t[-1] - lo.t)
        ke_gaps.append(abs(tr.ke_vertical[-2] - lo.ke_vertical))
        assert tr.extras['z_feet'][-1] >= 0.0                   # in flight
    assert all(g <= 1.0 / r for g, r in zip(gaps, (1e3, 1e4, 1e5)))
    assert ke_gaps[2] <= ke_gaps[1] <= ke_gaps[0] and ke_gaps[2] < ke_gaps[0]
    assert ke_gaps[2] < 1e-3 * lo.ke_vertical


def test_trajectory_is_a_stream_ready_trajectory(runs):
    tr = runs['with'].trajectory
    assert isinstance(tr, Trajectory) and tr.model == 'prb' and tr.case == 'with'
    m = D.masses.lumped
    assert tr.total_mass == pytest.approx(4 * m) and tr.corner_mass == pytest.approx(m)
    rows = tr.stream_rows()
    assert rows.shape == (len(tr), len(STREAM_FIELDS)) and np.all(np.isfinite(rows))
    # heights above the ground: foot tip at 0, bottom corner L2 sin(theta)
    th = tr.extras['theta']
    assert np.allclose(tr.z_bottom, D.corner.l2 * np.sin(th), rtol=1e-14)
    assert np.allclose(tr.z_top - tr.z_bottom, D.chord(th), rtol=1e-12)
    assert np.allclose(tr.ke_vertical, m * (tr.v_top ** 2 + tr.v_bottom ** 2), rtol=1e-14)
    assert np.allclose(tr.v_com, 0.5 * (tr.v_bottom + tr.v_top))
    # the velocities are the time derivatives of the heights (RK4 steps, central difference)
    vt = np.gradient(tr.z_top, tr.t)
    assert np.allclose(vt[1:-2], tr.v_top[1:-2], rtol=2e-3, atol=1e-3)


# --- impossible designs and bad requests --------------------------------------------------
def test_snap_error_on_impossible_design():
    weak = load_description(overrides={'leaf_spring.bending_stiffness_Nmm2': 1000.0})
    with pytest.raises(SnapError, match='no motion'):
        simulate_snap(weak, 'with')
    with pytest.raises(SnapError, match='no liftoff before'):
        simulate_snap(D, 'with', t_end=1e-3)
    with pytest.raises(SnapError, match='no liftoff before'):
        simulate_snap(D, 'with', t_end=1e-3, integrator='adaptive')
    for kw in ({'case': 'maybe'}, {'integrator': 'euler'}, {'dt': -1.0},
               {'sample_rate_hz': 0.0}, {'gravity': float('nan')}):
        with pytest.raises(SnapError):
            simulate_snap(D, **{'case': 'with', **kw})
    assert issubclass(SnapError, ValueError)


# --- batch kernel ---------------------------------------------------------------------------
def test_batch_agrees_with_simulate_snap():
    g = Geometry.from_description(D)
    for case, f2 in (('without', 1), ('with', 1), ('with', 2)):
        ref = simulate_snap(D, case, f2_springs_per_half=f2, integrator='adaptive').liftoff
        for dt, tol in ((1e-4, 1e-8), (2e-5, 1e-10)):
            single = simulate_snap(D, case, f2_springs_per_half=f2, dt=dt).liftoff
            b = batch_snap(g, D.tape_law, D.actuation.niti, case=case, f2_count=f2, dt=dt)
            assert b.success.tolist() == [True]
            # the same RK4 steps: equal to the scalar path far below the step's accuracy
            assert b.t_liftoff[0] == pytest.approx(single.t, rel=1e-11)
            assert b.ke_vertical[0] == pytest.approx(single.ke_vertical, rel=1e-10)
            # and within the step's accuracy of the converged value
            assert b.t_liftoff[0] == pytest.approx(ref.t, rel=tol)
            assert b.ke_vertical[0] == pytest.approx(ref.ke_vertical, rel=10 * tol)
            assert b.v_com[0] == pytest.approx(ref.v_com, rel=10 * tol)
            assert b.eq17_height(G)[0] == pytest.approx(ref.eq17_height(G), rel=10 * tol)


def test_batch_many_designs_each_matches_its_own_snap():
    base = Geometry.from_description(D)
    alphas = np.radians([50.0, 55.0, 60.0])
    eis = np.array([0.8, 1.0, 1.2]) * base.ei
    geoms = [replace(base, alpha=float(al), ei=float(ei)) for al in alphas for ei in eis]
    weak = replace(base, ei=0.02 * base.ei)                  # cannot beat M*: no motion
    b = batch_snap(stack_geometries(geoms + [weak]), D.tape_law, D.actuation.niti,
                   case='with', dt=5e-5, t_end=0.03)
    assert b.success.tolist() == [True] * len(geoms) + [False]
    assert b.status[-1] == 1 and math.isnan(b.t_liftoff[-1])
    for i, gi in enumerate(geoms):
        d = D.with_overrides({'corner.alpha_deg': math.degrees(gi.alpha),
                              'leaf_spring.bending_stiffness_Nmm2': gi.ei * 1e6})
        lo = simulate_snap(d, 'with', dt=5e-5).liftoff
        assert b.t_liftoff[i] == pytest.approx(lo.t, rel=1e-11)
        assert b.ke_vertical[i] == pytest.approx(lo.ke_vertical, rel=1e-10)
    # a short horizon: those that have not lifted off are reported, not raised
    short = batch_snap(stack_geometries(geoms), D.tape_law, D.actuation.niti, case='with',
                       t_end=0.004)
    assert set(short.status.tolist()) <= {0, 3} and 3 in short.status
    assert np.all(np.isnan(short.t_liftoff[short.status == 3]))


def test_batch_snap_description_sweeps_a_geometry_field():
    alpha = np.radians([52.0, 55.0, 58.0])
    b = batch_snap_description(D, case='without', alpha=alpha)
    assert b.success.all() and b.t_liftoff.shape == (3,)
    mid = simulate_snap(D, 'without', dt=b.dt).liftoff
    assert b.t_liftoff[1] == pytest.approx(mid.t, rel=1e-11)
    with pytest.raises(SnapError, match='unknown Geometry field'):
        batch_snap_description(D, beta=alpha)
