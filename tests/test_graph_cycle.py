"""Full cycle through the node graph (start s1: the sequencer heats F1 to snap and both F2
to reset), refused calls, and a driver killed mid-reset."""
from __future__ import annotations

import graph as G
import pytest

pytestmark = pytest.mark.integration

@pytest.fixture
def jumper(graph, probe, tmp_path):
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    G.start_jumper(graph, desc, start='s1', case='with')       # default liveness thresholds
    G.wait_state(probe, seen, 'READY_S1', 30.0, graph)
    return graph, probe, seen


def _state(seen):
    return seen['state'][-1]


def test_full_cycle_states_and_phases_in_order(jumper):
    graph, probe, seen = jumper
    jump = G.full_cycle(probe, seen, graph, 90.0)
    assert jump['model'] == 'prb' and jump['case'] == 'with'
    assert 0.0 < jump['transition_time_s'] < 0.05
    assert jump['jump_height_com_m'] < jump['jump_height_eq17_m']
    assert jump['snap_samples_received'] == jump['snap_samples_expected']


def test_refused_calls_change_nothing(jumper):
    graph, probe, seen = jumper
    n_states = len(seen['state'])
    ans = probe.trigger('/jumper/reset')                 # reset in S1
    assert not ans.success and 'S1' in ans.message
    assert len(seen['state']) == n_states and _state(seen) == 'READY_S1'
    ans = probe.trigger('/jumper/sim/release')           # release outside paper mode
    assert not ans.success and 'paper' in ans.message
    ans = probe.trigger('/jumper/snap')
    assert ans.success, ans.message
    ans = probe.trigger('/jumper/snap')                  # snap twice
    assert not ans.success and ans.message
    G.wait_state(probe, seen, 'READY_S2', 60.0, graph)
    n_states = len(seen['state'])
    ans = probe.trigger('/jumper/snap')                  # snap in S2
    assert not ans.success and 'S2' in ans.message
    assert len(seen['state']) == n_states
    ans = probe.trigger('/jumper/reset')
    assert ans.success, ans.message
    G.wait_state(probe, seen, 'RESETTING', 10.0, graph)
    n_states = len(seen['state'])
    ans = probe.trigger('/jumper/snap')                  # snap during reset
    assert not ans.success and 'RESETTING' in ans.message
    ans = probe.trigger('/jumper/sequencer/clear_fault')  # no fault to clear
    assert not ans.success
    assert seen['state'][n_states - 1:] == ['RESETTING']


def test_driver_killed_mid_reset_faults_then_recovers(jumper, tmp_path):
    graph, probe, seen = jumper
    assert probe.trigger('/jumper/snap').success
    G.wait_state(probe, seen, 'READY_S2', 60.0, graph)
    assert probe.trigger('/jumper/reset').success
    G.wait_state(probe, seen, 'RESETTING', 10.0, graph)
    graph.procs['f2_left'].popen.kill()                  # SIGKILL: no goodbye
    graph.procs['f2_left'].popen.wait(5.0)
    graph.stop('f2_left')
    # The sequencer declares a driver missing when it is silent past driver_timeout_s (its
    # default, 1.5 s wall) at two successive ticks (tick_rate_hz, 5 Hz): under 2 s on an
    # idle machine. This is a correctness check, not a timing one (the detection latency
    # belongs in bench/), so the bound is generous: on a shared 2-core machine the sequencer and
    # this probe can be descheduled for seconds (a 1 s bound failed there). 20 s is still
    # far below anything else that could FAULT the reset (reset_timeout_s = 60 s of sim
    # time), and the status below must name the killed driver.
    fault_bound_s = 20.0
    G.wait_state(probe, seen, 'FAULT', fault_bound_s)
    status = probe.wait_for(lambda: seen['status'] and seen['status'][-1][0] == 'FAULT'
                            and seen['status'][-1], fault_bound_s, 'FAULT status')
    assert 'f2_left' in status[1]
    ans = probe.trigger('/jumper/snap')
    assert not ans.success and 'FAULT' in ans.message
    # recovery: driver back, clear the fault, reset the simulation
    graph.start('f2_left', {'description_file': str(tmp_path / 'fast.yaml')})
    ans = probe.trigger('/jumper/sequencer/clear_fault')
    assert ans.success, ans.message
    ans = probe.trigger('/jumper/sim/reset_simulation')
    assert ans.success, ans.message
    G.wait_state(probe, seen, 'READY_S1', 30.0, graph)
    probe.wait_for(lambda: seen['phase'] and seen['phase'][-1] == 'S1', 10.0, 'phase S1')
    ans = probe.trigger('/jumper/snap')
    assert ans.success, ans.message
    G.wait_state(probe, seen, 'SNAPPING', 5.0, graph)
