"""The beam model as a StructureModel (beam.model): energies against forces, equilibria
against the pseudo-rigid model with a circular leaf, the impact law against the
impulse-momentum identity, free flight against the ballistic parabola, HHT's numerical
dissipation over the snap, and the snap through the cycle engine against the PRB model's."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.cycle.engine import CycleEngine
from jumper_sim_node.laws.contact import V_STICK
from jumper_sim_node.models.beam.hht import impulse
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.beam.structure import vertical_state
from jumper_sim_node.models.prb.equilibria import equilibrium_angle
from jumper_sim_node.models.prb.model import PrbModel
from jumper_sim_node.models.structure import SAMPLE_VALUES, Mode

D = load_description()


@pytest.fixture(scope='module')
def beam():
    return BeamModel(D, 'with')


@pytest.fixture(scope='module')
def circular():
    return BeamModel(D, 'with', circular=True)


def _potential(model, y, mode):
    e = model.energies(y, mode)
    return e['strain'] + e['actuator_elastic'] + e['gravity']


def test_energies_are_the_potential_of_the_assembled_forces(beam):
    """dV/du by central differences of the energy parts (whole structure = 2 x the half
    model) equals twice the assembled static force of the half model, at a perturbed state
    with both actuators partly hot: tape laws, F1, F2, leaf and gravity all in play."""
    mode = Mode(True, False, 0.4, 0.6)
    y = beam.equilibrium('s2')
    rng = np.random.default_rng(7)
    u = y.hs.u + rng.normal(size=y.hs.u.size) * 1e-5
    yy = beam.rig.rest(0.0, u, y.hs.lam, True, None)
    beam.rig.set_mode(mode)
    F = beam.sys.assemble(u, None, want_k=False)[0]
    n = len(beam.sys.n1)
    dofs = [0, 1, 2, 3 * (n // 2), 3 * (n // 2) + 1, 3 * (n // 2) + 2, 3 * n, 3 * n + 1, 3 * n + 2]
    h = 1e-7
    for k in dofs:
        up, um = u.copy(), u.copy()
        up[k] += h
        um[k] -= h
        fd = (_potential(beam, beam.rig.rest(0.0, up, y.hs.lam, True, None), mode)
              - _potential(beam, beam.rig.rest(0.0, um, y.hs.lam, True, None), mode)) / (2 * h)
        # central difference error h^2 V''' ~ 1e-14 * EA: a few 1e-7 of the largest force
        assert fd == pytest.approx(2.0 * F[k], rel=1e-5, abs=1e-6 * np.max(np.abs(F)))
    assert beam.energies(yy, mode)['kinetic'] == 0.0
    # the samples' corner and centre-of-mass sums equal beam.structure.vertical_state's
    v, a = rng.normal(size=u.size), rng.normal(size=u.size) * 100.0
    ref = vertical_state(beam.st, u[None], v[None], a[None])
    for key, val in beam.outputs.vertical(u, v, a).items():
        assert val == pytest.approx(float(ref[key][0]), rel=1e-12, abs=1e-15)


def test_circular_leaf_equilibria_energies_and_damping_equal_the_prb_model(circular):
    """A leaf held circular is the PRB model: the same equilibria (root of the same Q,
    solved independently), energies by part and the damping coefficient of the cold S2
    mode (beam: generalised eigenproblem of the linearised constrained structure; PRB:
    finite-difference stiffness and A)."""
    prb = PrbModel(D, 'with')
    for branch, xi1, xi2 in (('s1', 0.0, 0.0), ('s2', 0.0, 0.0), ('s1', 0.3, 0.2),
                             ('s2', 0.5, 0.0)):
        y = circular.equilibrium(branch, xi1, xi2)
        th = equilibrium_angle(prb.params, branch, xi1, xi2)
        assert circular.theta(y) == pytest.approx(th, abs=1e-9)
        th_b, th_t = circular.rig.corners(y.hs.u)
        assert th_b == pytest.approx(th_t, abs=1e-9)
        mode = Mode(True, False, xi1, xi2)
        eb, ep = circular.energies(y, mode), prb.energies(prb.rest_state(th), mode)
        for part in eb:
            assert eb[part] == pytest.approx(ep[part], rel=1e-8, abs=1e-10)
    # the PRB's central difference of Q (h = 1e-7 rad) limits the agreement to ~1e-8
    assert circular.damping == pytest.approx(prb.damping, rel=1e-6)
    assert circular.damping_s1 == pytest.approx(prb.damping_s1, rel=1e-6)


def test_free_beam_equilibria_are_static_and_near_the_prb_ones(beam):
    """The free leaf's equilibria: zero residual of the static equations (multipliers
    included); the mean corner rotation within 0.05 deg of the PRB's theta (the leaf is
    nearly circular: measured 0.009 deg at S1, 0.014 deg at S2; top and bottom corners
    differ by up to 0.8 deg, gravity and the foot break the PRB's symmetry)."""
    prb = PrbModel(D, 'with')
    for branch in ('s1', 's2'):
        y = beam.equilibrium(branch)
        beam.rig.set_mode(Mode(True, False, 0.0, 0.0))
        F, _, g, _, _ = beam.sys.assemble(y.hs.u, y.hs.lam, scale=beam.rig.scale, want_k=False)
        F0 = beam.sys.assemble(y.hs.u, None, want_k=False)[0]
        # Newton stops on |du| < 1e-11 of the leaf length; with the leaf's axial stiffness
        # that leaves nN of residual: 1e-7 of the largest applied force (the weight)
        assert np.max(np.abs(F)) <= 1e-7 * np.max(np.abs(F0))
        assert np.max(np.abs(g)) <= 1e-12
        th = equilibrium_angle(prb.params, branch)
        assert 0.5 * sum(beam.rig.corners(y.hs.u)) == pytest.approx(th, abs=math.radians(0.05))
    # continuation: a small change of fraction moves the equilibrium a little
    y = beam.equilibrium('s2')
    mode = Mode(True, False, 0.01, 0.0)
    near = beam.equilibrium_near(y, mode, 2e-3)
    assert near is not None and near.hs.v.max() == 0.0
    assert near.w_damp == y.w_damp
    assert beam.theta(near) > beam.theta(y)                 # F1 pulls theta up
    assert beam.equilibrium_near(y, Mode(True, False, 1.0, 0.0), 1e-6) is None


def _flight_state(model, vz, rates=(-3.0, 5.0)):
    """The cold S2 equilibrium lifted off with velocity v: rigid vertical vz plus end
    rotation rates, projected on the bilateral constraints."""
    y = model.lift_off(model.equilibrium('s2'))
    model.rig.set_mode(Mode(False, False, 0.0, 0.0))
    v = np.zeros(model.sys.ndof)
    v[1::3] = vz
    v[model.rig.rb], v[model.rig.rt] = rates
    nc = model.sys.pattern()['nc']
    y.hs.v = impulse(model.sys, y.hs.u, v, np.zeros(nc))[0]
    return y


def _vertical_momentum(model, v):
    return model.st.copies * float(model.sys.node_mass @ v[1::3])


@pytest.mark.parametrize('e', [0.0, 0.5])
def test_impact_law_momentum_and_energy_loss(beam, e):
    """Touchdown: the feet's vertical velocity becomes -e times the one before, the
    bilateral constraints stay satisfied, and the kinetic energy lost equals the work of the
    foot impulse Lambda (the vertical momentum change): T- - T+ = -Lambda (w- + w+) / 2 with
    w the foot velocity (the identity for an impulse on one constraint)."""
    y = _flight_state(beam, -1.0)
    foot = beam.st.points['foot']
    w0 = float(beam.sys.point_kinematics(y.hs.u, y.hs.v, y.hs.a, foot)[1][1])
    after, loss, rebounds = beam.impact(y, e)
    w1 = float(beam.sys.point_kinematics(after.hs.u, after.hs.v, after.hs.a, foot)[1][1])
    assert w1 == pytest.approx(-e * w0, abs=1e-9 * abs(w0))
    assert rebounds == (e > 0.0) and after.contact == (e == 0.0)
    lam = _vertical_momentum(beam, after.hs.v) - _vertical_momentum(beam, y.hs.v)
    assert lam > 0.0
    # the impulse solve regularises massless directions by 1e-9 of the corner mass
    assert loss == pytest.approx(-lam * (w0 + w1) / 2.0, rel=1e-7)
    if e == 0.0:
        assert loss > 0.0
    for name in ('mid_bottom', 'mid_top'):
        vx = beam.sys.point_kinematics(after.hs.u, after.hs.v, after.hs.a,
                                       beam.st.points[name])[1][0]
        assert abs(vx) <= 1e-9
    # no rotation rates: the corners' rotary inertia would carry them into the foot's velocity
    slow = _flight_state(beam, -0.5 * V_STICK, rates=(0.0, 0.0))
    w_slow = float(beam.sys.point_kinematics(slow.hs.u, slow.hs.v, slow.hs.a, foot)[1][1])
    assert abs(w_slow) < V_STICK
    s_after, _, s_reb = beam.impact(slow, 0.5)
    assert not s_reb and s_after.contact


def test_free_flight_centre_of_mass_is_the_ballistic_parabola(beam):
    """In flight only gravity acts on the structure as a whole (damping acts on the corner
    rotations, not on translation): z_com(t) = z0 + v0 t - g t^2 / 2 while the structure
    vibrates inside; HHT integrates a constant acceleration exactly, so the agreement is
    the Newton tolerance's (1e-9 m, over a 0.12 m rise) plus the leaf's regularising mass
    (beam.model.LEAF_MASS_RATIO, 2.7e-5 of the half), which follows the corners
    quasi-statically without momentum of its own: at most that share of the rise
    (measured 8.6e-7 m against a bound of 3.2e-6 m)."""
    y = _flight_state(beam, 1.5)
    mode = Mode(False, False, 0.0, 0.0)
    g = D.environment.gravity
    z0 = beam.sample_values(y, mode, False)[0][SAMPLE_VALUES.index('z_com')]
    v0 = beam.sample_values(y, mode, False)[0][SAMPLE_VALUES.index('v_com')]
    assert v0 == pytest.approx(1.5, rel=1e-9)
    t, h, worst = 0.0, 1e-5, 0.0
    while t < 0.1:
        step = beam.step(t, y, h, 0.1, mode, 1e-10)
        for tt in (0.5 * (step.t_old + step.t), step.t):
            vals = beam.sample_values(step(tt), mode, False)[0]
            zc = vals[SAMPLE_VALUES.index('z_com')]
            worst = max(worst, abs(zc - (z0 + v0 * tt - 0.5 * g * tt * tt)))
        t, y, h = step.t, step.y, step.h_next
    share = beam.leaf_mass / beam.rig.m_half
    assert worst <= 1e-9 + share * v0 ** 2 / (2.0 * g)
    assert beam.dissipation(y)['damping'] > 0.0          # the inner vibration is damped


def _paper_snap(model, tol=None):
    eng = CycleEngine(model, D, start='paper')
    eng.advance(1e-3, 0.0, 0.0)
    eng.release()
    t = 1e-3
    while eng.liftoff is None:
        t += 1e-3
        eng.advance(t, 0.0, 0.0)
    return eng


def test_snap_through_the_engine_circular_beam_equals_prb(circular):
    """Paper mode (released at rest at 5.075 deg, gravity on) through the cycle engine: a
    circular leaf gives the PRB model's liftoff time and vertical KE to 0.5 % (the beam's
    HHT steps at tol 1e-6 are good to ~0.1 % in t; its liftoff is the foot multiplier's
    zero, which HHT's alpha-shifted balance delays by O(h)); the ledger closes."""
    eb = _paper_snap(circular)
    ep = _paper_snap(PrbModel(D, 'with'))
    t_b, t_p = eb.liftoff.t - 1e-3, ep.liftoff.t - 1e-3
    assert t_b == pytest.approx(t_p, rel=5e-3)
    assert eb.liftoff.ke_vertical == pytest.approx(ep.liftoff.ke_vertical, rel=5e-3)
    assert eb.ledger['relative_residual'] <= 1e-6


def test_hht_numerical_dissipation_over_the_snap_is_bounded(beam):
    """HHT-alpha's algorithmic damping over the snap (release to liftoff): positive, and
    third order in the step (its damping ratio ~ alpha (omega h)^3 for resolved motion), so
    with the step error control (h ~ tol^(1/3)) it falls in proportion to tol. The leaf's
    regularising mass adds modes far above any step, which HHT damps whatever the step
    (a share of the loss that does not fall with tol): 8 x lower tol gives 3 to 16 x less
    (measured 3.5 x), and at the default tol the loss is below 0.2 % of the liftoff KE
    (measured 0.14 %; issue 14 measured 0.07 % for the paper's snap without gravity)."""
    loss = {}
    for tol in (1e-6, 1.25e-7):
        model = BeamModel(D, 'with', tol=tol) if tol != 1e-6 else beam
        eng = _paper_snap(model)
        loss[tol] = eng.ledger['numerical_dissipated'] / eng.liftoff.ke_vertical
    assert 0.0 < loss[1e-6] <= 2e-3
    assert 3.0 <= loss[1e-6] / loss[1.25e-7] <= 16.0
