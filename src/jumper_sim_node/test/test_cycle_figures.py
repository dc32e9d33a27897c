"""Pinned figures of one full cycle (run_full_cycle, default description, both cases): the
numbers of the README's full-cycle table, each with the source of its value and tolerance.

Source of the pinned values: ``run_full_cycle(load_description(), case=...)`` at the
default DOP853 tolerance (rtol 1e-10), measured 2026-12-21 after two changes of the physics:
(1) the quasistatic phases follow a moving fraction (cycle.engine.QS_MAX_SHIFT 1e-2 rad with
the search along the force, prb.equilibria.root_along_force: F1's heating in S1 and F2's in
the reset are projected chunk by chunk up to the tape's breakpoints, instead of integrating
the small oscillation each 5 ms step of the held fraction excited), (2) the structural
damping has a coefficient per side (S1's below the tape's peak rotation, so that S1's mode
rings down with the description's ratio too, prb.model). Against the values before both
('with' / 'without'): onset +3.0 / +0.6 ms, transition time +1.6 % / -1.6 %, KE +9e-5 /
+3e-6 relative.
Source of the tolerances: the same run with rtol tightened 100x (1e-12, the cycle engine's
``rtol``), which moves each figure by the amount in ``RTOL_CHANGE`` below (the integration
error of the pinned value); a figure must stay within 10 x that change. So a change of the
physics, the schedule, the event location or the ledger fails here, while the integration
error cannot.

Measured change rtol 1e-10 -> 1e-12 ('with' / 'without'): snap onset 5.2e-11 / 5.6e-10 s;
transition time 1.5e-11 / 9.9e-10 s; vertical KE 1.8e-12 / 6.4e-11 J; Eq. 17 height
2.7e-12 / 9.3e-11 m; COM rise 1.6e-11 / 1.1e-10 m; touchdowns of the landing (before the
reset) 7 / 10 both times, and of the whole run 24 / 32 both times (pinned too); xi1 at onset
identical (a closed form of the chunk's time, derived below); max |ledger residual| over the
run 6.1e-10 / 3.1e-10 J at 1e-10 and 5.6e-12 / 7.2e-12 J at 1e-12 (so it is integration
error).
"""
from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from jumper_description.design.description import load_description
from jumper_sim_node.models.prb.dynamics import PrbParameters, generalized_force
from jumper_sim_node.models.prb.kinematics import kinematics

D = load_description()

#: Pinned values (see the module doc for their source).
PINNED = {
    'with': {'snap_onset_time': 0.4253127830134054, 'transition_time': 0.008043817243552576,
             'ke_vertical': 0.1386233810980169, 'eq17_height': 0.2018689108752248,
             'com_rise': 0.19411302822538634, 'landing_touchdowns': 7, 'touchdowns': 24},
    'without': {'snap_onset_time': 0.3324909789360704,
                'transition_time': 0.0069033027036004,
                'ke_vertical': 0.21673133363333907, 'eq17_height': 0.315612834765311,
                'com_rise': 0.3046348695908271, 'landing_touchdowns': 10, 'touchdowns': 32},
}

#: |change| when rtol is tightened 1e-10 -> 1e-12 (measured, see the module doc).
RTOL_CHANGE = {
    'with': {'snap_onset_time': 5.15e-11, 'transition_time': 1.54e-11, 'ke_vertical': 1.84e-12,
             'eq17_height': 2.68e-12, 'com_rise': 1.58e-11},
    'without': {'snap_onset_time': 5.59e-10, 'transition_time': 9.85e-10,
                'ke_vertical': 6.37e-11, 'eq17_height': 9.28e-11, 'com_rise': 1.10e-10},
}
SAFETY = 10.0

#: Largest |ledger residual| over the run at rtol 1e-10: 6.1e-10 J ('with'), 3.1e-10 J
#: ('without'); the bound is 10 x the larger one.
RESIDUAL_BOUND_J = SAFETY * 6.05e-10


@pytest.fixture(scope='module', params=['with', 'without'])
def cycle(request, prb_default_cycle):
    result = prb_default_cycle(request.param)      # run_full_cycle(D, case=...), shared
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


def test_touchdown_counts_pinned(cycle):
    """The touchdowns of the landing (before the reset starts) and of the whole run:
    unchanged when rtol is tightened 100x, so exact."""
    t_reset = cycle.schedule['heat_f2']
    touchdowns = [e for e in cycle.events if e['name'] == 'touchdown']
    landing = [e for e in touchdowns if e['t'] < t_reset]
    assert len(landing) == PINNED[cycle.case]['landing_touchdowns']
    assert landing[0]['t'] == cycle.jump['touchdown_time']
    assert len(touchdowns) == PINNED[cycle.case]['touchdowns']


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
    pinned = {'with': 0.48055793741295183, 'without': 0.3718648948103592}[cycle.case]
    assert h['xi1'][i] == pytest.approx(pinned, rel=1e-12)


def test_onset_in_the_first_chunk_past_the_static_limit(cycle):
    """Independent of the cycle engine: the S1 equilibrium exists up to the fraction xi1*
    at which the generalised force at the tape's peak rotation (at rest, F2 cold) is zero.
    The structure follows its equilibrium quasistatically while F1 heats (projected chunk
    by chunk up to KINK_MARGIN below the peak, then integrated), so it snaps in the first
    chunk whose held fraction exceeds xi1*: the chunk before holds less (measured: 'with'
    snaps at xi1 = 0.48056 for xi1* = 0.47646, step 0.00527; 'without' at 0.37186 for
    0.37079)."""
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
    assert before < xi_star < on, (before, on, xi_star)
