"""cycle.runner: deterministic chunks, fractions by the exact law, and run_full_cycle
operated by the real Sequencer (docs/coupling.md)."""
from __future__ import annotations

import math

import pytest

from jumper_actuation.laws.heater import ThermalState, TimeConstants
from jumper_actuation.sequencing.sequencer import (
    COOLING_F1,
    COOLING_F2,
    READY_S1,
    READY_S2,
    RESETTING,
    SNAPPING,
)
from jumper_description.design.description import load_description
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.runner import CycleRunner, run_full_cycle

FAST = {'actuators.heating_time_constant_s': 0.2, 'actuators.cooling_time_constant_s': 0.3,
        'full_cycle.structural_damping_ratio': 0.2}
D = load_description(overrides=FAST)
RATE = 5000.0
ORDER = ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING', 'S1']


def runner(**kw) -> CycleRunner:
    cyc = make_cycle(D, model='prb', start='s1', case='with', sample_rate_hz=RATE,
                     quasistatic_rate_hz=200.0)
    return CycleRunner(cyc, TimeConstants.of(D.actuation.niti), **kw)


@pytest.fixture(scope='module')
def cycle():
    return run_full_cycle(D, sample_rate_hz=RATE)


def test_resting_structure_takes_big_chunks_on_the_grid():
    r = runner()
    end = r.next_chunk_end()
    assert end == r.n_max and r.n_max == round(0.25 * RATE)
    samples, phases = r.step(end)
    assert phases == [] and r.t == end / RATE
    assert all(abs(s.t * 200.0 - round(s.t * 200.0)) < 1e-9 for s in samples)


def test_slow_fractions_take_longer_quasistatic_chunks():
    r = runner(max_fraction_step=2e-3)
    r.thermal['f1'] = ThermalState(0.0, 0.01, False)       # rate 0.033 /s
    n = r.next_chunk_end() - r.j_abs
    assert n % r.n_qs == 0 and r.n_qs < n < r.n_max
    assert r.thermal['f1'].rate(0.0, r.tc) * n / RATE <= 2e-3


def test_heating_shortens_chunks_and_the_midpoint_fraction_is_used():
    r = runner()
    r.command('f1', True)
    end = r.next_chunk_end()
    assert end - r.j_abs == r.n_qs            # fraction moving fast: the 5 ms floor
    samples, _ = r.step(end)
    t_mid = 0.5 * end / RATE
    assert samples[-1].xi1 == r.fraction('f1', t_mid)
    assert r.fraction('f1', t_mid) == ThermalState(0.0, 0.0, True).at(t_mid, r.tc)


def test_cooling_threshold_ends_a_chunk():
    r = runner(watch_fractions=(0.05,))
    r.thermal['f1'] = ThermalState(0.0, 0.0502, False)   # 1.2 ms above the threshold
    t_cold = r.thermal['f1'].time_to_reach(0.05, r.tc)
    end = r.next_chunk_end()
    assert end == math.ceil(t_cold * RATE - 1e-6) < r.n_qs


def test_a_crossing_is_ahead_until_the_last_threshold_is_passed():
    """crossing_ahead: a cooling fraction above a watched threshold (however slowly it
    moves: its chunks are the longest) still has a crossing ahead; one below all of them,
    a heating one, or none moving has not."""
    r = runner(watch_fractions=(0.05, 0.01), max_fraction_step=1.0)
    assert not r.crossing_ahead()                           # all cold and off
    r.thermal['f2_left'] = ThermalState(0.0, 0.03, False)   # reaches 0.01 after 0.33 s
    assert r.next_chunk_end() - r.j_abs == r.n_max and r.crossing_ahead()
    t_cold = r.thermal['f2_left'].time_to_reach(0.01, r.tc)
    r.step(r.grid_index(t_cold))
    assert not r.crossing_ahead()                           # past 0.01: nothing left
    r.command('f1', True)
    assert not r.crossing_ahead()                           # heating: no cooling threshold


def test_driver_state_equals_a_command_and_future_states_are_refused():
    a, b = runner(), runner()
    a.step(a.next_chunk_end())
    b.step(b.next_chunk_end())
    state = a.command('f2_left', True)
    b.set_thermal('f2_left', ThermalState(state.t0, state.xi0, True))
    assert a.fractions(a.t + 0.1) == b.fractions(b.t + 0.1)
    with pytest.raises(ValueError, match='future'):
        b.set_thermal('f1', ThermalState(b.t + 1.0, 1.0, True))


def test_reset_keeps_the_time_axis():
    r = runner()
    r.step(r.next_chunk_end())
    t = r.t
    r.reset()
    assert r.t == t and r.cycle.t == 0.0


def test_run_full_cycle_is_operated_by_the_sequencer(cycle):
    assert cycle.completed, cycle.failure
    assert cycle.phase_sequence == ORDER
    states = [s for s, _ in cycle.extra['sequencer']]
    assert states == [READY_S1, SNAPPING, COOLING_F1, READY_S2, RESETTING, COOLING_F2,
                      READY_S1]
    s = cycle.schedule
    assert s['heat_f1'] == 0.1 < s['cool_f1'] < s['heat_f2'] < s['cool_f2'] < s['end']
    assert cycle.jump['jumped'] and 0.0 < cycle.jump['transition_time'] < 0.02
    assert cycle.ledger['relative_residual'] < 1e-6


def test_run_full_cycle_is_deterministic_and_stops_where_asked(cycle):
    again = run_full_cycle(D, sample_rate_hz=RATE, stop_at_phase='LANDED')
    assert not again.completed and again.failure is None
    for k in ('snap_onset_time', 'liftoff_time', 'ke_vertical', 'eq17_height'):
        assert again.jump[k] == cycle.jump[k], k


def test_too_weak_heating_never_snaps_and_says_so():
    weak = load_description(overrides={**FAST, 'actuators.hot_stiffness_N_per_mm': 0.01})
    r = run_full_cycle(weak, sample_rate_hz=RATE)
    assert not r.completed
    assert 'did not snap' in r.failure and '\n' not in r.failure
    assert r.phase_sequence == ['S1'] and not r.jump['jumped']


def test_an_all_but_settled_fraction_takes_the_longest_chunk():
    """Long after a switch the cooling rate underflows towards 1e-323 /s: the chunk is the
    longest one, not an OverflowError (the sim node died at rest this way, ~224 s after a
    heater switched off)."""
    r = runner()
    r.thermal['f1'] = ThermalState(0.0, 0.5, False)
    tau = D.actuation.niti.cooling_time_constant
    # xi = 0.5 exp(-t / tau): the rate xi / tau is ~1e-315 /s (denormal) at this t
    r.j = round(tau * (math.log(0.5 / tau) + 315.0 * math.log(10.0)) * RATE)
    rate = r.thermal['f1'].rate(r.t, r.tc)
    assert 0.0 < abs(rate) < 1e-309
    assert r.next_chunk_end() - r.j_abs == r.n_max
