"""Every booked entry of the full cycle's energy ledger against an independent computation.

The ledger (CycleResult.ledger) books impacts, F1 slack exchanges, quasistatic relaxation
and actuator work as before-minus-after differences inside the engine, so its closure alone
would only test the integrated segments. Here each entry is recomputed from the public
results (events, history samples) with other code:

* impact loss: the closed-form plastic impact from the event's pre-impact foot velocity and
  the mass matrix of prb.kinematics (vectorised, not the engine's ScalarPrb);
* F1 slack exchange: the F1 elastic energy at the event's configuration, by quadrature of
  the NiTi force law (scipy.integrate.quad of niti.force), not niti's closed-form energy;
* actuator work: at every chunk's change of the held fractions, the change of the
  actuators' energy at the sampled state where it happens (history extensions x1, x2;
  quadrature energies), chunk by chunk against ledger_history;
* quasistatic relaxation: between consecutive projected samples, the actuator work put in
  minus the potential-energy change (prb.dynamics.potential_energy, vectorised);
* damping: the integral of c theta_dot^2 over the 20 kHz samples while F1 is taut, with
  its a-posteriori error estimate |T(h) - T(2h)| as the tolerance;
* initial and final mechanical energy: potential (+ kinetic) energy at the first and last
  sample.

With every other entry recomputed, the closure then gives the damping implied by energy
conservation, which must equal the booked damping to the ledger-residual bound.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import quad

from jumper_actuation.laws import niti
from jumper_description.design.description import load_description
from jumper_sim_node.models.prb.dynamics import PrbParameters, kinetic_energy, potential_energy
from jumper_sim_node.models.prb.kinematics import generalized_mass, kinematics

D = load_description()
SPRING = D.actuation.niti
N_F1 = 2.0 * D.actuation.f1_share_per_half           # F1 springs in the whole structure
N_F2 = 2.0 * D.actuation.f2_springs_per_half         # F2 springs in the whole structure

#: Recomputed entries are sums of energies of O(1 J) differenced in floating point (and
#: quadratures at epsrel 1e-13): agreement to 1e-12 J is rounding, measured 5e-15 J.
ROUNDING_J = 1e-12
#: 10 x the largest |ledger residual| measured over the run (test_cycle_figures).
RESIDUAL_BOUND_J = 2.09e-9


@pytest.fixture(scope='module', params=['with', 'without'])
def cycle(request, prb_default_cycle):
    result = prb_default_cycle(request.param)      # run_full_cycle(D, case=...), shared
    assert result.completed, result.failure
    return result


#: case -> {entry: independently recomputed total}, filled by the tests below (in order)
RECOMPUTED: dict = {}


def _keep(cycle, entry, value):
    RECOMPUTED.setdefault(cycle.case, {})[entry] = value


def _force(case):
    """Force of one NiTi spring (x, xi) -> N: Eq. 1-2 mixed; 'without' has no cold force."""
    if case == 'without':
        return lambda x, xi: xi * niti.hot_force_scalar(SPRING, x)
    return lambda x, xi: niti.force_scalar(SPRING, x, xi)


def _energy(case, x, xi):
    """Elastic energy of one spring at extension x (m): the work of its force from the slack
    length, by quadrature."""
    if x <= 0.0:
        return 0.0
    f = _force(case)
    return quad(lambda u: f(u, xi), 0.0, float(x), epsabs=0.0, epsrel=1e-13, limit=200)[0]


PARAMS = {case: PrbParameters.from_description(D, case=case) for case in ('with', 'without')}


def _potential(case, theta, xi1, xi2, f1_taut=True):
    """Whole-structure potential energy in contact (two half models); arrays allowed."""
    return 2.0 * np.asarray(potential_energy(PARAMS[case], theta, 0.0, xi1, xi2,
                                             f1_active=f1_taut), dtype=float)


def _chunk_index(h, t_event):
    """Index of the first sample at or after t_event: it carries the fractions held over
    the advance call in which the event happened."""
    return int(np.searchsorted(h['t'], t_event - 1e-12))


# --------------------------------------------------------------------------- impacts
def test_each_impact_loss_is_the_closed_form_plastic_impact(cycle):
    """Impulse on the feet, vertical only, mass matrix [[A, D], [D, 2m]] per half: with
    restitution e the foot's vertical velocity goes zd -> -e zd and the loss of the whole
    structure is (2m - D^2/A)(1 - e^2) zd^2 (two halves of 1/2 (...) zd^2)."""
    g = PARAMS[cycle.case].geometry
    e = D.full_cycle.touchdown_restitution
    touchdowns = [ev for ev in cycle.events if ev['name'] == 'touchdown']
    assert touchdowns
    total = 0.0
    for ev in touchdowns:
        k = kinematics(g, ev['theta'])
        a_mass, _ = generalized_mass(g, k)
        d_mass = g.m * (k.xb_d + k.xt_d)
        rest = e if abs(ev['z_dot']) >= 1e-4 else 0.0      # below 0.1 mm/s: plastic
        loss = float((2.0 * g.m - d_mass ** 2 / a_mass) * (1.0 - rest ** 2) * ev['z_dot'] ** 2)
        assert ev['impact_loss'] == pytest.approx(loss, rel=1e-12, abs=ROUNDING_J), ev
        total += loss
    assert cycle.ledger['impact_loss'] == pytest.approx(total, abs=ROUNDING_J)
    _keep(cycle, 'impact_loss', total)
    # the first landing: pre-impact velocity downwards, a loss of a sizeable part of the KE
    first = next(ev for ev in touchdowns if ev['t'] > cycle.jump['liftoff_time'])
    assert first['t'] == cycle.jump['touchdown_time']
    assert first['z_dot'] < 0.0 and first['impact_loss'] > 0.01


# --------------------------------------------------------------------------- F1 slack
def test_each_slack_exchange_is_the_f1_elastic_energy_there(cycle):
    h = cycle.history
    g = PARAMS[cycle.case].geometry
    events = [ev for ev in cycle.events if ev['name'] in ('f1_slack', 'f1_taut')]
    assert [ev['name'] for ev in events][:2] == ['f1_slack', 'f1_taut']
    total = 0.0
    for ev in events:
        xi1 = h['xi1'][_chunk_index(h, ev['t'])]
        x1 = float(kinematics(g, ev['theta']).x1)
        energy = N_F1 * _energy(cycle.case, x1, xi1)
        assert ev['f1_energy'] == pytest.approx(energy, rel=1e-12, abs=ROUNDING_J), ev
        total += -energy if ev['name'] == 'f1_slack' else energy
    assert cycle.ledger['f1_slack_exchange'] == pytest.approx(total, abs=ROUNDING_J)
    _keep(cycle, 'f1_slack_exchange', total)


# --------------------------------------------------------------------------- actuators
def _chunks(cycle):
    """Per advance chunk c (ends at ledger_history['t'][c]): the index of a history sample
    holding the state at its start (the state at which its fractions were set: the sample
    at that time, or the previous chunk's last sample if it was projected, since a
    projected state does not change until the next chunk; None if not sampled), the index
    of its first sample (None if it has none) and its booked actuator work. Dynamic chunks
    sample every grid point; quasistatic ones only at k / quasistatic rate."""
    h = cycle.history
    t, qs = h['t'], h['quasistatic']
    ends = np.asarray(cycle.ledger_history['t'])
    starts = np.concatenate([[0.0], ends[:-1]])
    cum = np.concatenate([[0.0], np.asarray(cycle.ledger_history['actuator_work'])])
    out = []
    for c, (a, b) in enumerate(zip(starts, ends)):
        i = int(np.searchsorted(t, a + 1e-9)) - 1        # last sample at or before a
        at_start = None
        if i >= 0 and (abs(t[i] - a) < 1e-9
                       or (qs[i] and c > 0 and t[i] > starts[c - 1] + 1e-9)):
            at_start = i
        j = int(np.searchsorted(t, a + 1e-9))
        first = j if j < len(t) and t[j] <= b + 1e-9 else None
        out.append((at_start, first, cum[c + 1] - cum[c]))
    return out


def _work_at(case, h, k, xi1_new, xi2_new):
    """Actuator energy change when the fractions change from sample k's to the new ones
    at sample k's configuration (F1 only while taut)."""
    w = N_F2 * (_energy(case, h['x2'][k], xi2_new) - _energy(case, h['x2'][k], h['xi2'][k]))
    if not h['f1_slack'][k]:
        w += N_F1 * (_energy(case, h['x1'][k], xi1_new) - _energy(case, h['x1'][k],
                                                                 h['xi1'][k]))
    return w


def test_actuator_work_is_the_energy_change_at_each_fraction_step(cycle):
    """The fractions are held over each advance chunk; when a chunk sets new ones the
    actuators' energy at that configuration jumps by E(x, xi_new) - E(x, xi_old). Checked
    chunk by chunk against the booked work (ledger_history) wherever the state at the
    chunk's start and the chunk's fractions were sampled; the unsampled rest (short
    quasistatic chunks) is checked with the relaxation, where its energy goes."""
    h = cycle.history
    work = 0.0
    checked = unchecked = 0.0
    n = 0
    for at_start, first, booked in _chunks(cycle):
        if at_start is not None and first is not None:
            w = _work_at(cycle.case, h, at_start, h['xi1'][first], h['xi2'][first])
            assert booked == pytest.approx(w, abs=ROUNDING_J), (h['t'][at_start], booked, w)
            checked += abs(w)
            work += w
            n += 1
        else:
            unchecked += abs(booked)
            work += booked
    assert n > 100
    # the unsampled chunks are a small share of the work (measured: 2 of 2986 chunks,
    # 3.5e-3 of 4.03 J of |work| 'with'; none 'without')
    assert unchecked <= 0.01 * checked, (unchecked, checked)
    assert cycle.ledger['actuator_work'] == pytest.approx(work, abs=ROUNDING_J)
    _keep(cycle, 'actuator_work', work)
    assert work > 0.5                       # heating F1 and F2 pumped energy in


# --------------------------------------------------------------------------- relaxation
def test_quasistatic_relaxation_is_the_potential_difference_of_projections(cycle):
    """Between two projected samples k, k+1 the structure only moved from equilibrium to
    equilibrium as the chunks in between set their fractions: the actuator work of those
    fraction steps minus the potential-energy change, W - (V(k+1) - V(k)), was released
    (V at each sample's own fractions; W recomputed per chunk as in the actuator test, the
    booked value for unsampled chunks). Entering quasistatic from integrated motion
    releases the last integrated sample's mechanical energy (kinetic included) minus that
    of the projected state (the projection happens at that sample, same fractions)."""
    h = cycle.history
    p = PARAMS[cycle.case]
    th, thd, qs = h['theta'], h['theta_dot'], h['quasistatic']
    xi1, xi2 = h['xi1'], h['xi2']
    ends = np.asarray(cycle.ledger_history['t'])
    steps = []
    for at_start, first, booked in _chunks(cycle):
        if at_start is not None and first is not None:
            steps.append(_work_at(cycle.case, h, at_start, xi1[first], xi2[first]))
        else:
            steps.append(booked)
    w_cum = np.cumsum(steps)                          # after each chunk's fraction step
    chunk_of = np.searchsorted(ends, h['t'] - 1e-9)   # chunk that emitted each sample
    after = np.nonzero(qs[1:])[0]                     # k with sample k+1 projected
    pair = after[qs[after]]
    entry = after[~qs[after]]
    v = _potential(cycle.case, th, xi1, xi2)
    work = w_cum[chunk_of[pair + 1]] - w_cum[chunk_of[pair]]
    total = float(np.sum(work - (v[pair + 1] - v[pair])))
    assert np.all(chunk_of[entry] == chunk_of[entry + 1])
    ke = 2.0 * np.asarray(kinetic_energy(p, th[entry], thd[entry], h['z_dot'][entry]))
    total += float(np.sum(v[entry] + ke - v[entry + 1]))
    assert len(pair) > 100
    assert cycle.ledger['quasistatic_relaxation'] == pytest.approx(total, abs=ROUNDING_J)
    _keep(cycle, 'quasistatic_relaxation', total)
    assert total >= 0.0                     # a projection onto a minimum releases energy


# --------------------------------------------------------------------------- damping
#: Events at which theta_dot jumps (impacts) or damping switches on/off (F1 slack/taut).
_JUMPS = ('touchdown', 'f1_slack', 'f1_taut')


def _segment_integral(t, f, cuts, stride=1):
    """Integral of f (sampled at t) over [t[0], t[-1]] when f is smooth between the ``cuts``
    times but jumps there: the trapezoid rule on each segment's own samples (every
    ``stride``-th), plus the pieces from a cut to the segment's first and last sample by
    linear extrapolation of that segment's samples. O(h^2) on every segment."""
    edges = [t[0], *sorted(cuts), t[-1]]
    total = 0.0
    for k, (a, b) in enumerate(itertools.pairwise(edges)):
        lo = 0 if k == 0 else int(np.searchsorted(t, a, 'right'))
        hi = int(np.searchsorted(t, b, 'left'))
        ts, fs = t[lo:hi:stride], f[lo:hi:stride]
        if len(ts) == 0:
            continue
        if len(ts) == 1:
            total += fs[0] * (b - a)
            continue
        total += float(np.sum(0.5 * (fs[1:] + fs[:-1]) * np.diff(ts)))
        slope_a = (fs[1] - fs[0]) / (ts[1] - ts[0])
        slope_b = (fs[-1] - fs[-2]) / (ts[-1] - ts[-2])
        fa = fs[0] + slope_a * (a - ts[0])
        fb = fs[-1] + slope_b * (b - ts[-1])
        total += 0.5 * (fa + fs[0]) * (ts[0] - a) + 0.5 * (fb + fs[-1]) * (b - ts[-1])
    return total


def test_damping_is_the_integral_of_c_theta_dot_squared(cycle):
    """Damping c theta_dot per half acts while F1 is taut, c of theta's side (S1's below
    the tape's peak rotation): the booked damping equals the integral of 2 c theta_dot^2
    over the 50 us samples, split at the events where the integrand jumps. Tolerance: the
    quadrature's own error estimate |T(h) - T(2h)| (for an O(h^2) rule this is 3x the error
    of T(h)). Measured (2026-12-21): error of T(h) 9.4e-6 J ('with', booked 0.3558 J) and
    1.5e-5 J ('without', 0.0879 J); estimate 2.0e-5 and 2.8e-5 J."""
    h = cycle.history
    c2, c1 = cycle.extra['damping'], cycle.extra['damping_s1']
    assert c1 > c2 > 0.0
    c = np.where(h['theta'] < D.tape_law.lock_rotation, c1, c2)
    f = 2.0 * c * h['theta_dot'] ** 2 * ~h['f1_slack']
    cuts = [ev['t'] for ev in cycle.events
            if ev['name'] in _JUMPS or ev['name'] in ('tape_unlock', 'tape_lock')]
    t1 = _segment_integral(h['t'], f, cuts)
    t2 = _segment_integral(h['t'], f, cuts, stride=2)
    booked = cycle.ledger['damping_dissipated']
    assert abs(booked - t1) <= abs(t1 - t2), (booked, t1, t2)
    assert abs(t1 - t2) < 2e-3 * booked     # the estimate itself is a 0.2 % check at worst


# --------------------------------------------------------------------------- closure
def test_initial_and_final_energy_and_the_independent_closure(cycle):
    h = cycle.history
    p = PARAMS[cycle.case]
    led = cycle.ledger
    initial = _potential(cycle.case, h['theta'][0], h['xi1'][0], h['xi2'][0])
    assert led['initial_mechanical'] == pytest.approx(initial, abs=ROUNDING_J)
    final = (_potential(cycle.case, h['theta'][-1], h['xi1'][-1], h['xi2'][-1])
             + 2.0 * float(kinetic_energy(p, h['theta'][-1], h['theta_dot'][-1], 0.0)))
    assert led['mechanical'] == pytest.approx(final, abs=ROUNDING_J)
    # energy conservation with every entry recomputed above implies the damping: it must
    # equal the integrated (booked) damping to the ledger-residual bound
    got = RECOMPUTED.get(cycle.case, {})
    entries = ('impact_loss', 'f1_slack_exchange', 'actuator_work', 'quasistatic_relaxation')
    missing = [e for e in entries if e not in got]
    assert not missing, f'run the whole module: {missing} not recomputed'
    implied = (initial + got['actuator_work'] + got['f1_slack_exchange']
               - got['quasistatic_relaxation'] - got['impact_loss'] - final)
    assert abs(implied - led['damping_dissipated']) <= RESIDUAL_BOUND_J


# --------------------------------------------------------------------------- loss lines
def test_every_loss_has_its_own_line_and_the_closure_sums_them(cycle):
    """The ledger books each key of the model's dissipation() as ``<key>_dissipated``
    (LOSS_PARTS at least) and closes on their sum; lossless defaults: no friction."""
    from jumper_sim_node.models.structure import LOSS_PARTS
    led = cycle.ledger
    lines = [k for k in led if k.endswith('_dissipated')]
    assert {f'{k}_dissipated' for k in LOSS_PARTS} <= set(lines)
    assert led['dissipated'] == pytest.approx(sum(led[k] for k in lines), abs=ROUNDING_J)
    assert led['friction_dissipated'] == 0.0
    assert led['damping_dissipated'] > 0.0
    assert abs(led['residual']) <= RESIDUAL_BOUND_J
