"""Pinned figures of one full cycle (run_full_cycle, default description, both cases): the
numbers of the README's full-cycle table, each with the source of its value and tolerance.

Source of the pinned values: ``run_full_cycle(load_description(), case=...)`` at the
default DOP853 tolerance (rtol 1e-10), measured 2026-12-16 after the deterministic coupling
change (87bb4e8: cycle_runner, the real Sequencer operating the schedule); the values before
it (engine refactor, fixed 5 ms chunks) differ by less than 7e-12 relative. Source of the
tolerances: the same run with rtol tightened 100x (1e-12, the cycle engine's ``rtol``),
which moves each figure by the amount in ``RTOL_CHANGE`` below (the larger of the two
code versions' changes: that is the integration error of the pinned value); a figure must
stay within 10 x that change. So a change of the physics, the schedule, the event location
or the ledger fails here, while the integration error cannot.

Measured change rtol 1e-10 -> 1e-12 ('with' / 'without'): snap onset 1.4e-10 / 5.1e-11 s;
transition time 1.3e-11 / 1.9e-12 s; vertical KE 3.2e-12 / 1.1e-11 J; Eq. 17 height
4.7e-12 / 1.6e-11 m; COM rise 5.6e-12 / 4.5e-11 m; touchdowns of the landing (before the
reset) 7 / 10 both times; xi1 at onset identical (a closed form of the chunk's time,
derived below); max |ledger residual| over the run 1.9e-10 / 2.1e-10 J at 1e-10 and
1.3e-11 / 1.4e-11 J at 1e-12 (so it is integration error). Not pinned: the total
touchdown count, because the hops after the reset's reverse snap are not converged in the
integration ('with': 28 touchdowns at rtol 1e-10, 37 at 1e-12; 'without': 55 both).
"""
from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from jumper_description.description import load_description
from jumper_sim_node.cycle_runner import run_full_cycle
from jumper_sim_node.prb_dynamics import PrbParameters, generalized_force
from jumper_sim_node.prb_kinematics import kinematics

D = load_description()

#: Pinned values (see the module doc for their source).
PINNED = {
    'with': {'snap_onset_time': 0.4223274801898895, 'transition_time': 0.007918047817050355,
             'ke_vertical': 0.13861044786637455, 'eq17_height': 0.20185007698612864,
             'com_rise': 0.19409515993978815, 'landing_touchdowns': 7},
    'without': {'snap_onset_time': 0.3319196392061833,
                'transition_time': 0.007017498190133309,
                'ke_vertical': 0.21673070348247386, 'eq17_height': 0.3156119171144224,
                'com_rise': 0.3046339988733989, 'landing_touchdowns': 10},
}

#: |change| when rtol is tightened 1e-10 -> 1e-12 (measured, see the module doc).
RTOL_CHANGE = {
    'with': {'snap_onset_time': 1.38e-10, 'transition_time': 1.29e-11, 'ke_vertical': 3.21e-12,
             'eq17_height': 4.68e-12, 'com_rise': 5.63e-12},
    'without': {'snap_onset_time': 5.12e-11, 'transition_time': 1.95e-12,
                'ke_vertical': 1.09e-11, 'eq17_height': 1.59e-11, 'com_rise': 4.52e-11},
}
SAFETY = 10.0

#: Largest |ledger residual| over the run at rtol 1e-10: 9.1e-11 J ('with'), 2.1e-10 J
#: ('without'); the bound is 10 x the larger one.
RESIDUAL_BOUND_J = SAFETY * 2.09e-10


@pytest.fixture(scope='module', params=['with', 'without'])
def cycle(request):
    result = run_full_cycle(D, case=request.param)
    assert result.completed, result.failure
    return result


@pytest.mark.parametrize('key', ['snap_onset_time', 'transition_time', 'ke_vertical',
                                 'eq17_height', 'com_rise'])
def test_jump_figures_pinned(cycle, key):
    want = PINNED[cycle.case][key]
    tol = SAFETY * RTOL_CHANGE[cycle.case][key]
    assert abs(cycle.jump[key] - want) <= tol, (cycle.case, key, cycle.jump[key], want, tol)


def test_eq17_height_is_ke_over_4mg(cycle):
    """Eq. 17 from the pinned KE: s = KE / (4 m g), m the lumped corner mass."""
    m, g = D.masses.lumped, D.environment.gravity
    assert cycle.jump['eq17_height'] == pytest.approx(
        cycle.jump['ke_vertical'] / (4.0 * m * g), rel=1e-14)


def test_landing_touchdown_count_pinned(cycle):
    """The touchdowns of the landing, before the reset starts: unchanged when rtol is
    tightened 100x, so exact. (The reset's hops are not converged: not pinned.)"""
    t_reset = cycle.schedule['heat_f2']
    landing = [e for e in cycle.events if e['name'] == 'touchdown' and e['t'] < t_reset]
    assert len(landing) == PINNED[cycle.case]['landing_touchdowns']
    assert landing[0]['t'] == cycle.jump['touchdown_time']


def test_ledger_residual_bounded(cycle):
    assert abs(cycle.ledger['residual']) <= RESIDUAL_BOUND_J
    assert max(abs(r) for r in cycle.ledger_history['residual']) <= RESIDUAL_BOUND_J


def _onset_chunk(t_onset, chunk=5e-3):
    """(start, end) of the 5 ms advance chunk of run_full_cycle holding t_onset."""
    k = math.ceil(t_onset / chunk - 1e-9)
    return (k - 1) * chunk, k * chunk


def test_xi1_at_onset_is_the_chunk_midpoint_fraction(cycle):
    """Derived, not measured: F1 heats from t = 0.1 s by the first-order law (tau = the
    heating time constant), and run_full_cycle holds each 5 ms chunk at the fraction of its
    midpoint, so xi1 at the onset = 1 - exp(-(t_mid - 0.1) / tau)."""
    t_on = cycle.jump['snap_onset_time']
    a, b = _onset_chunk(t_on)
    tau = D.actuation.niti.heating_time_constant
    expected = 1.0 - math.exp(-(0.5 * (a + b) - cycle.schedule['heat_f1']) / tau)
    h = cycle.history
    i = int(h['t'].searchsorted(t_on))
    assert h['xi1'][i] == pytest.approx(expected, rel=1e-12)
    assert h['xi1'][i - 1] == h['xi1'][i]            # the sample before is in the chunk
    pinned = {'with': 0.47533745789340875, 'without': 0.3718648948103608}[cycle.case]
    assert h['xi1'][i] == pytest.approx(pinned, rel=1e-12)


def test_onset_within_one_chunk_of_the_static_limit(cycle):
    """Independent of the cycle engine: the S1 equilibrium exists up to the fraction xi1*
    at which the generalised force at the tape's peak rotation (at rest, F2 cold) is zero.
    So no chunk before the onset may hold a fraction above xi1* (the structure would have
    had no equilibrium to rest on). The held fraction steps up every 5 ms, and each step
    excites a lightly damped oscillation about the new equilibrium whose overshoot can
    carry theta over the peak slightly before xi1*: the onset may precede the static limit,
    but by less than one chunk's step (measured: 'with' snaps at xi1 = 0.47534 for
    xi1* = 0.47646, step 0.00527; 'without' at 0.37186, the first chunk past xi1* = 0.37079)."""
    p = PrbParameters.from_description(D, case=cycle.case)
    k = kinematics(p.geometry, D.tape_law.lock_rotation)

    def q_at_peak(xi1):
        return float(generalized_force(p, k, 0.0, xi1, 0.0))

    xi_star = brentq(q_at_peak, 0.0, 1.0, xtol=1e-14)
    t_on = cycle.jump['snap_onset_time']
    a, _ = _onset_chunk(t_on)
    h = cycle.history
    i = int(h['t'].searchsorted(t_on))
    before = h['xi1'][h['t'] <= a][-1]                # the chunk before the onset
    on = h['xi1'][i]
    assert before < xi_star, (before, xi_star)
    assert on + (on - before) > xi_star, (before, on, xi_star)
