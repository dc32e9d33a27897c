"""Invariants of the pure snap/reset state machine (jumper_actuation.sequencer)."""
from __future__ import annotations

import copy

import pytest

from jumper_actuation.sequencer import (COOLING_F1, COOLING_F2, DRIVERS, FAULT, READY_S1,
                                        READY_S2, RESETTING, SNAPPING, WAITING, Command,
                                        Sequencer, SequencerConfig)


def alive(seq: Sequencer, wall: float, fractions=None):
    for d in DRIVERS:
        seq.heartbeat(d, wall, None if fractions is None else fractions.get(d, 0.0))


def ready(mode='s1', phase='S1') -> Sequencer:
    seq = Sequencer(SequencerConfig(mode=mode))
    alive(seq, 0.0, {d: 0.0 for d in DRIVERS})
    seq.set_phase(phase)
    seq.tick(0.0, 0.0)
    return seq


def snapshot(seq: Sequencer):
    return copy.deepcopy(seq.__dict__)


def test_waits_for_drivers_and_phase():
    seq = Sequencer()
    seq.set_phase('S1')
    seq.tick(0.0, 0.0)
    assert seq.state == WAITING
    seq.heartbeat('f1', 0.0, 0.0)
    seq.heartbeat('f2_left', 0.0, 0.0)
    seq.tick(0.0, 0.0)
    assert seq.state == WAITING            # f2_right still missing
    seq.heartbeat('f2_right', 0.0, 0.0)
    seq.tick(0.0, 0.0)
    assert seq.state == READY_S1


def test_full_cycle_order_and_commands():
    seq = ready()
    a = seq.request_snap()
    assert a.accepted and a.commands == (Command('set_heating', 'f1', True),)
    assert seq.state == SNAPPING
    for ph in ('SNAPPING', 'AIRBORNE', 'LANDED'):
        assert seq.set_phase(ph) == ()
        assert seq.state == SNAPPING
    assert seq.set_phase('S2') == (Command('set_heating', 'f1', False),)
    assert seq.state == COOLING_F1
    seq.fraction('f1', 0.5)
    assert seq.state == COOLING_F1
    seq.fraction('f1', 0.01)
    assert seq.state == READY_S2
    a = seq.request_reset()
    assert a.accepted
    assert set(a.commands) == {Command('set_heating', 'f2_left', True),
                               Command('set_heating', 'f2_right', True)}
    seq.set_phase('RESETTING')
    cmds = seq.set_phase('S1')
    assert seq.state == COOLING_F2
    assert set(cmds) == {Command('set_heating', 'f2_left', False),
                         Command('set_heating', 'f2_right', False)}
    seq.fraction('f2_left', 0.9)
    seq.fraction('f2_right', 0.01)
    assert seq.state == COOLING_F2         # both must be cold
    seq.fraction('f2_left', 0.01)
    assert seq.state == READY_S1
    states = [s for s, _ in seq.history]
    assert states == [READY_S1, SNAPPING, COOLING_F1, READY_S2, RESETTING, COOLING_F2,
                      READY_S1]


def test_paper_mode_snap_releases_instead_of_heating():
    seq = ready(mode='paper')
    a = seq.request_snap()
    assert a.accepted and a.commands == (Command('release'),)
    assert seq.set_phase('S2') == ()
    seq.tick(0.0, 0.1)                     # F1 never heated: cold at once
    assert seq.state == READY_S2


@pytest.mark.parametrize('state_setup,request_name', [
    ('S1', 'request_reset'), ('S2', 'request_snap'), ('snapping', 'request_snap'),
    ('snapping', 'request_reset'), ('resetting', 'request_snap'),
    ('resetting', 'request_reset'), ('fault', 'request_snap'), ('fault', 'request_reset'),
    ('waiting', 'request_snap'), ('S1', 'clear_fault')])
def test_refusals_change_nothing(state_setup, request_name):
    if state_setup == 'waiting':
        seq = Sequencer()
    elif state_setup == 'S2':
        seq = ready(phase='S2')
    else:
        seq = ready()
        if state_setup in ('snapping', 'resetting'):
            seq.request_snap()
        if state_setup == 'resetting':
            seq.set_phase('S2')
            seq.fraction('f1', 0.0)
            seq.request_reset()
        if state_setup == 'fault':
            seq.call_result(Command('set_heating', 'f1', True), False, 'timeout')
    before = snapshot(seq)
    answer = getattr(seq, request_name)()
    assert not answer.accepted
    assert answer.reason                    # says why
    if state_setup == 'waiting':
        assert 'f1' in answer.reason        # names what is missing
    assert answer.commands == ()
    assert snapshot(seq) == before


def test_fault_is_absorbing_until_clear_fault():
    seq = ready()
    seq.request_snap()
    cmds = seq.call_result(Command('set_heating', 'f1', True), False, 'timed out after 1 s')
    assert seq.state == FAULT and 'timed out' in seq.reason
    assert set(cmds) == {Command('set_heating', d, False) for d in DRIVERS}
    for event in (lambda: seq.set_phase('S2'), lambda: seq.set_phase('S1'),
                  lambda: seq.fraction('f1', 0.0), lambda: seq.tick(100.0, 100.0),
                  lambda: seq.request_snap(), lambda: seq.request_reset(),
                  lambda: alive(seq, 100.0, {d: 0.0 for d in DRIVERS})):
        event()
        assert seq.state == FAULT
    answer = seq.clear_fault()
    assert answer.accepted
    assert set(answer.commands) == {Command('set_heating', d, False) for d in DRIVERS}
    assert seq.state == WAITING
    alive(seq, 100.1, {d: 0.0 for d in DRIVERS})
    seq.set_phase('S1')
    seq.tick(100.0, 100.1)
    assert seq.state == READY_S1


def test_missing_driver_faults_on_wall_time_not_sim_time():
    seq = ready()
    seq.request_snap()
    seq.set_phase('S2')
    seq.fraction('f1', 0.0)
    seq.request_reset()
    # sim clock paused: wall time goes on, heartbeats keep coming -> no fault
    for k in range(1, 20):
        alive(seq, 0.1 * k)
        seq.tick(0.0, 0.1 * k)
    assert seq.state == RESETTING
    # f2_left dies
    for k in range(20, 40):
        seq.heartbeat('f1', 0.1 * k)
        seq.heartbeat('f2_right', 0.1 * k)
        seq.tick(0.0, 0.1 * k)
        if seq.state == FAULT:
            break
    assert seq.state == FAULT and 'f2_left' in seq.reason
    # detected within driver_timeout + one tick of the last heartbeat
    assert 0.1 * k - 1.9 <= seq.config.driver_timeout_s + 0.1 + 1e-9


def test_no_snap_within_timeout_faults():
    seq = ready()
    seq.request_snap()
    seq.tick(seq.config.snap_timeout_s * 0.5, 0.0)
    assert seq.state == SNAPPING
    alive(seq, 0.0)
    seq.tick(seq.config.snap_timeout_s * 1.01, 0.0)
    assert seq.state == FAULT and 'snap timed out' in seq.reason


def test_unexpected_phase_faults():
    seq = ready()
    seq.set_phase('RESETTING')
    assert seq.state == FAULT and 'unexpected phase' in seq.reason


def test_switch_off_failure_while_waiting_is_tolerated():
    seq = Sequencer()
    assert seq.call_result(Command('set_heating', 'f1', False), False, 'no service') == ()
    assert seq.state == WAITING


def test_late_failure_of_a_clear_fault_switch_off_is_tolerated():
    seq = ready()
    seq.call_result(Command('set_heating', 'f1', True), False, 'timeout')
    answer = seq.clear_fault()
    alive(seq, 0.1, {d: 0.0 for d in DRIVERS})
    seq.tick(0.0, 0.1)
    assert seq.state == READY_S1
    seq.request_snap()
    # the switch-off sent on clear_fault times out later (a stale driver endpoint)
    assert seq.call_result(answer.commands[0], False, 'timed out', issued_in=WAITING) == ()
    assert seq.state == SNAPPING
    # ... and so may the heaters-off sent on entering the fault
    assert seq.call_result(answer.commands[1], False, 'timed out', issued_in=FAULT) == ()
    assert seq.state == SNAPPING
    assert seq.call_result(Command('set_heating', 'f1', True), False, 'timed out') != ()
    assert seq.state == FAULT


def test_failure_of_a_command_issued_before_clear_fault_is_stale():
    seq = ready()
    seq.request_snap()
    seq.set_phase('S2')
    seq.fraction('f1', 0.0)
    heat = seq.request_reset().commands[0]
    epoch = seq.epoch
    seq.tick(0.0, 10.0)                     # the drivers vanish: FAULT
    assert seq.state == FAULT
    seq.clear_fault()
    alive(seq, 10.1, {d: 0.0 for d in DRIVERS})
    seq.tick(0.0, 10.1)
    assert seq.state == READY_S2
    assert seq.call_result(heat, False, 'timed out', issued_in=RESETTING, epoch=epoch) == ()
    assert seq.state == READY_S2
