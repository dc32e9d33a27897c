"""The full actuation cycle of the PRB model: phases, equilibria, energy ledger, stepping API."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from jumper_description import load_description
from jumper_sim_node.cycle.engine import PHASES, CycleError, make_cycle
from jumper_sim_node.cycle.runner import run_full_cycle
from jumper_sim_node.cycle.samples import CycleSample, samples_to_trajectory
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb.dynamics import PrbParameters, contact_acceleration, kinetic_energy
from jumper_sim_node.models.prb.equilibria import equilibrium_angle
from jumper_sim_node.models.prb.kinematics import generalized_mass, kinematics
from jumper_sim_node.models.prb.model import PrbModel, mode_stiffness_and_mass
from jumper_sim_node.models.trajectory import STREAM_FIELDS

D = load_description()
G = D.environment.gravity
M = D.masses.lumped
ORDER = ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING', 'S1']


RATE = 5000.0      # a lighter grid than the node's 20 kHz: the same physics, fewer samples


@pytest.fixture(scope='module')
def cycle_with():
    return run_full_cycle(D, case='with', sample_rate_hz=RATE)


# -- the whole cycle ---------------------------------------------------------------------
def test_full_cycle_passes_its_phases_in_order(cycle_with):
    r = cycle_with
    assert r.completed, r.failure
    assert r.phase_sequence == ORDER
    times = [t for _, t in r.phases]
    assert times == sorted(times)
    names = [e['name'] for e in r.events]
    for first, then in [('snap_onset', 'f1_slack'), ('f1_slack', 'liftoff'),
                        ('liftoff', 'touchdown'), ('touchdown', 'f1_taut'),
                        ('f1_taut', 'tape_lock')]:
        assert names.index(first) < names.index(then)
    assert set(r.history['phase']) <= set(PHASES)
    for key, arr in r.history.items():
        if arr.dtype == float:
            assert np.all(np.isfinite(arr)), key


def test_full_cycle_ends_on_the_computed_equilibria(cycle_with):
    e = cycle_with.equilibria
    # settled in S2 (F1 still hot): the S2 equilibrium of the fractions of that moment
    assert e['theta_at_s2_entry'] == pytest.approx(e['theta_eq_at_s2_entry'],
                                                   abs=math.radians(0.01))
    # F1 cooled, before F2 heats: the S2 equilibrium of the residual xi1
    assert e['theta_before_reset'] == pytest.approx(e['theta_eq_before_reset'],
                                                    abs=math.radians(0.01))
    assert e['theta_before_reset'] == pytest.approx(e['theta_s2'], abs=math.radians(1.0))
    # back in S1 after F2 cooled: its equilibrium, and the cold S1 up to the residual xi2
    assert e['theta_end'] == pytest.approx(e['theta_eq_end'], abs=1e-9)
    assert e['theta_end'] == pytest.approx(e['theta_s1'], abs=math.radians(0.05))
    assert e['theta_end'] < D.tape_law.lock_rotation


def test_full_cycle_energy_ledger_closes(cycle_with):
    led = cycle_with.ledger
    assert led['relative_residual'] < 1e-6
    assert np.max(np.abs(cycle_with.ledger_history['relative_residual'])) < 1e-6
    assert led['damping_dissipated'] > 0.0
    assert led['impact_loss'] > 0.0
    assert led['quasistatic_relaxation'] >= 0.0
    assert led['actuator_work'] > 0.0        # the actuators pumped the reset energy in
    assert led['kinetic'] < 1e-9             # at rest at the end
    # each booked entry against an independent computation: test_cycle_ledger.py


def test_flight_is_ballistic(cycle_with):
    """While airborne the centre of mass falls freely: a_com = -g, its rise v_com^2/(2g)."""
    h, j = cycle_with.history, cycle_with.jump
    air = h['phase'] == 'AIRBORNE'
    assert np.count_nonzero(air) > 1000
    assert np.max(np.abs(h['a_com'][air] + G)) < 1e-6 * G
    assert np.all(h['ground_force_per_foot'][air] == 0.0)
    assert j['com_rise'] == pytest.approx(j['com_ballistic_height'], rel=1e-5)
    assert j['flight_time'] > 0.0 and j['ke_vertical'] > 0.0
    # quasistatic contact: the feet carry the weight, 2 m g per foot of the half model
    qs = h['quasistatic'] & h['contact']
    assert np.allclose(h['ground_force_per_foot'][qs], 2 * M * G, rtol=1e-12)


def test_quasistatic_samples_are_thinned(cycle_with):
    """Quasistatic samples on k / 200 Hz, dynamic ones on k / RATE, and one more at each
    contact event (off the grid: the located liftoff and touchdown, in time order)."""
    h = cycle_with.history
    t = h['t'][h['quasistatic']]
    k = t * 200.0
    assert np.allclose(k, np.round(k), atol=1e-6)
    k = h['t'] * RATE
    grid = np.abs(k - np.round(k)) < 1e-6
    dyn = h['t'][(h['phase'] == 'SNAPPING') & grid]
    assert np.allclose(np.diff(dyn), 1 / RATE, rtol=1e-6)
    contact = sorted({e['t'] for e in cycle_with.events
                      if e['name'] in ('liftoff', 'hop', 'touchdown')})
    np.testing.assert_allclose(h['t'][~grid], contact, rtol=0, atol=1e-12)
    assert np.all(np.diff(h['t']) > 0.0)


def test_too_weak_heating_never_snaps_and_says_so():
    weak = load_description(overrides={'actuators.hot_stiffness_N_per_mm': 0.01})
    r = run_full_cycle(weak)
    assert not r.completed
    assert 'did not snap' in r.failure and '\n' not in r.failure
    assert r.phase_sequence == ['S1']
    assert not r.jump['jumped']
    for key, arr in r.history.items():
        if arr.dtype == float:
            assert np.all(np.isfinite(arr)), key


# -- paper mode --------------------------------------------------------------------------
def test_paper_mode_is_held_until_release():
    c = make_cycle(D, start='paper', case='with')
    out = []
    for k in range(1, 51):
        out += c.advance(k * 1e-3, 0.0, 0.0)
    assert c.phase == 'S1' and c.quasistatic
    assert [s.t for s in out] == pytest.approx([0.005 * i for i in range(1, 11)])
    assert all(s.theta == D.snap.start_angle and s.theta_dot == 0.0 for s in out)
    assert out[-1].ground_force_per_foot == pytest.approx(2 * M * G)
    c.release()
    assert c.phase == 'SNAPPING'
    with pytest.raises(CycleError, match='already released'):
        c.release()
    with pytest.raises(CycleError, match="start='paper'"):
        make_cycle(D).release()


def _reference_liftoff(case):
    """Independent fine-tolerance solve_ivp of the contact equation from the start angle."""
    p = PrbParameters.from_description(D, case=case)

    def rhs(_t, y):
        return [y[1], contact_acceleration(p, y[0], y[1], 0.0, 0.0, f1_active=False)[0]]

    def lift(_t, y):
        return contact_acceleration(p, y[0], y[1], 0.0, 0.0, f1_active=False)[1]
    lift.terminal, lift.direction = True, -1
    sol = solve_ivp(rhs, (0, 0.03), [D.snap.start_angle, 0.0], method='DOP853', rtol=1e-12,
                    atol=1e-14, events=lift)
    t = float(sol.t_events[0][0])
    th, thd = sol.y_events[0][0]
    k = kinematics(p.geometry, th)
    ke = M * ((k.xb_d * thd) ** 2 + (k.xt_d * thd) ** 2)     # Eq. 16, whole structure
    return t, float(ke)


@pytest.mark.parametrize('case', ['with', 'without'])
def test_paper_mode_liftoff_matches_the_paper_mode_snap(case):
    c = make_cycle(D, start='paper', case=case)
    c.advance(0.01, 0.0, 0.0)
    c.release()
    for k in range(1, 31):
        c.advance(0.01 + k * 1e-3, 0.0, 0.0)
    assert c.phase == 'AIRBORNE'
    t_lift = c.liftoff.t - c.snap_onset_time
    t_ref, ke_ref = _reference_liftoff(case)
    assert t_lift == pytest.approx(t_ref, rel=1e-6)
    assert c.liftoff.ke_vertical == pytest.approx(ke_ref, rel=1e-6)
    try:
        from jumper_sim_node.models.prb.snap import simulate_snap
    except ImportError:
        return
    snap = simulate_snap(D, case, integrator='adaptive', gravity=G)
    assert t_lift == pytest.approx(snap.liftoff.t, rel=1e-6)       # measured ~1e-12
    assert c.liftoff.ke_vertical == pytest.approx(snap.liftoff.ke_vertical, rel=1e-6)


def test_chunked_advance_gives_the_same_samples():
    def run(chunks):
        c = make_cycle(D, start='paper', case='with')
        c.advance(0.002, 0.0, 0.0)
        c.release()
        out, t = [], 0.002
        for dt in chunks:
            t += dt
            out += c.advance(t, 0.0, 0.3)
        return out, c
    one, c1 = run([0.03])
    many, c2 = run([1e-3] * 30)
    odd, c3 = run([0.37e-3] * 82)
    n = len(many)
    assert len(one) == n and n > 500
    for other in (one, odd[:n]):
        # grid samples at the same times; the events' own samples where the event is
        assert [s.t for s in other if s.t * 20000 == round(s.t * 20000)] == \
            [s.t for s in many if s.t * 20000 == round(s.t * 20000)]
        assert np.allclose([s.t for s in other], [s.t for s in many], rtol=0, atol=1e-10)
        assert [s.phase for s in other] == [s.phase for s in many]
        assert np.allclose([s.theta for s in other], [s.theta for s in many], rtol=0,
                           atol=1e-9)
        assert np.allclose([s.z for s in other], [s.z for s in many], rtol=0, atol=1e-10)
    assert c1.liftoff.t == pytest.approx(c2.liftoff.t, abs=1e-10)
    assert c3.liftoff.t == pytest.approx(c2.liftoff.t, abs=1e-10)


# -- the laws the cycle adds -------------------------------------------------------------
@pytest.mark.parametrize('e', [0.0, 0.5])
def test_touchdown_impulse(e):
    """The impulse acts on z only: A thd + D zd is conserved, z_dot+ = -e z_dot-, and
    the loss is 1/2 (2m - D^2/A)(1 - e^2) z_dot-^2."""
    desc = load_description(overrides={'full_cycle.touchdown_restitution': e})
    model = PrbModel(desc, 'with')
    th, thd, zd = math.radians(30.0), -20.0, -1.5
    y, lost, rebounds = model.impact([th, thd, 0.0, zd, 0.0, 0.0], e)
    p = PrbParameters.from_description(desc)
    k = kinematics(p.geometry, th)
    A, _ = generalized_mass(p.geometry, k)
    Dm = M * (k.xb_d + k.xt_d)
    thd2, zd2 = y[1], y[3]
    assert rebounds == (e > 0.0)
    assert zd2 == pytest.approx(-e * zd)
    assert A * thd2 + Dm * (-e * zd) == pytest.approx(A * thd + Dm * zd, rel=1e-12)
    loss = kinetic_energy(p, th, thd, zd) - kinetic_energy(p, th, thd2, -e * zd)
    assert loss == pytest.approx(0.5 * (2 * M - Dm ** 2 / A) * (1 - e * e) * zd ** 2, rel=1e-9)
    assert lost == pytest.approx(2 * loss, rel=1e-12)


@pytest.mark.parametrize('state, amplitude', [('S1', 2e-4), ('S2', 2e-3)])
def test_damping_ratio_of_each_rest_state_mode(state, amplitude):
    """A small free vibration about the cold S1 or S2 decays with the description's ratio
    (each side has its own coefficient, prb.model's module doc). About S1 (120 Hz) an
    amplitude of 2e-3 rad lifts the feet: 2e-4 stays in contact."""
    ref = make_cycle(D)
    th0 = ref.theta_s2 if state == 'S2' else ref.theta_s1
    # held at rest at th0 + amplitude (paper mode) and let go with F1 taut
    c = make_cycle(load_description(overrides={
        'snap.start_angle_deg': math.degrees(th0 + amplitude)}), start='paper')
    assert c.theta == pytest.approx(th0 + amplitude, abs=1e-15)
    c.release()
    c.set_f1_slack(False)                 # F1 taut: damping acts
    c.machine.set_phase('S2')             # no snap onset, no reset: a free vibration
    out = c.advance(0.3, 0.0, 0.0)
    assert not any(e['name'] == 'hop' for e in c.events)
    th = np.array([s.theta for s in out]) - th0
    peaks = [i for i in range(1, len(th) - 1) if th[i] > th[i - 1] and th[i] >= th[i + 1]]
    assert len(peaks) >= 5
    delta = math.log(th[peaks[0]] / th[peaks[4]]) / 4
    zeta = delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)
    assert zeta == pytest.approx(D.full_cycle.structural_damping_ratio, rel=0.03)
    p = PrbParameters.from_description(D)
    K, A = mode_stiffness_and_mass(p, th0)
    period = np.mean(np.diff([out[i].t for i in peaks]))
    assert period == pytest.approx(2 * math.pi / math.sqrt(K / A) / math.sqrt(1 - zeta ** 2),
                                   rel=0.01)


def test_equilibria_are_roots_on_their_branches():
    p = PrbParameters.from_description(D)
    s1, s2 = equilibrium_angle(p, 's1'), equilibrium_angle(p, 's2')
    assert 0.0 < s1 < D.tape_law.lock_rotation
    assert s2 > D.snap.start_angle
    for th in (s1, s2):
        thdd, lam, _ = contact_acceleration(p, th, 0.0)
        assert abs(thdd) < 1e-6 and lam == pytest.approx(2 * M * G)
    hot = equilibrium_angle(p, 's2', 1.0, 0.0)
    assert hot > s2                      # a hot F1 pulls further into S2


def test_stepping_api_refuses_bad_input():
    c = make_cycle(D)
    c.advance(0.01, 0.0, 0.0)
    with pytest.raises(ValueError, match='xi_f1'):
        c.advance(0.02, 1.5, 0.0)
    with pytest.raises(ValueError, match='before the current time'):
        c.advance(0.005, 0.0, 0.0)
    with pytest.raises(ValueError, match='integer multiple'):
        make_cycle(D, sample_rate_hz=1000.0, quasistatic_rate_hz=300.0)
    with pytest.raises(ValueError, match='start'):
        make_cycle(D, start='s3')
    assert c.advance(0.01, 0.0, 0.0) == []
    c.reset()
    assert c.t == 0.0 and c.phase == 'S1'
    assert c.state.theta == pytest.approx(c.theta_s1)


def test_samples_to_trajectory():
    c = make_cycle(D, start='paper', case='without')
    c.release()
    out = []
    for k in range(1, 21):
        out += c.advance(k * 1e-3, 0.0, 0.0)
    assert all(isinstance(s, CycleSample) for s in out)
    tr = samples_to_trajectory(out, D, case='without', event_liftoff_time=c.liftoff.t)
    assert len(tr) == len(out)
    assert tr.corner_mass == M and tr.total_mass == pytest.approx(4 * M)
    assert tr.gravity == G
    assert tr.eq15_factor == pytest.approx(D.tape.length / (D.tape.length + 2 * D.corner.l2))
    assert tr.stream_rows().shape == (len(out), len(STREAM_FIELDS))
    assert tr.event_liftoff_time == c.liftoff.t
    assert np.allclose(tr.z_com, 0.5 * (tr.z_bottom + tr.z_top))
    ke = M * (tr.v_bottom ** 2 + tr.v_top ** 2)
    assert np.allclose(tr.ke_vertical, ke, rtol=1e-12)


def test_node_style_stepping_snaps_from_the_quasistatic_approach():
    """1 ms chunks with the thermal law (the simulator node's use): the approach to the
    peak is projected quasistatically, then integrated; the tape unlocks going up."""
    from jumper_actuation.laws import niti
    c = make_cycle(D, case='with')
    xi1, sp = 0.0, D.actuation.niti
    seen_qs_heating = False
    for i in range(1, 501):
        t = i * 1e-3
        xi1 = niti.advance_fraction(xi1, t > 0.1, 1e-3, sp)
        c.advance(t, xi1, 0.0)
        seen_qs_heating |= (c.quasistatic and xi1 > 0.2)
        if c.phase == 'AIRBORNE':
            break
    assert seen_qs_heating
    assert [p for p, _ in c.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE']
    names = [e['name'] for e in c.events]
    assert names[:4] == ['tape_unlock', 'snap_onset', 'tape_breakpoint', 'f1_slack']
    assert 'tape_lock' not in names
    assert c.ledger['relative_residual'] < 1e-6


def test_samples_are_cycle_samples():
    import dataclasses
    c = make_cycle(D, start='paper', case='with')
    c.release()
    s = c.advance(2e-3, 0.0, 0.0)[-1]
    assert s == CycleSample(*dataclasses.astuple(s))
    assert dataclasses.replace(s, t=1.0).t == 1.0 and s.t == pytest.approx(2e-3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.t = 3.0
    # the sample's accelerations and forces are prb.dynamics' (vectorised) at its state
    p = PrbParameters.from_description(D, case='with')
    thdd, lam, k = contact_acceleration(p, s.theta, s.theta_dot, 0.0, 0.0, f1_active=False)
    assert s.contact and s.f1_slack and s.f1_force == 0.0
    assert s.theta_ddot == pytest.approx(float(thdd), rel=1e-12)
    assert s.ground_force_per_foot == pytest.approx(float(lam), rel=1e-12)
    assert (s.x1, s.x2, s.m_leaf) == pytest.approx((float(k.x1), float(k.x2),
                                                    float(k.m_leaf)), rel=1e-12)
    assert s.m_tape == pytest.approx(tape_spring(D.tape_law).moment(s.theta), rel=1e-12)
    assert s.kinetic_energy == pytest.approx(2 * kinetic_energy(p, s.theta, s.theta_dot),
                                             rel=1e-12)
