"""Invariants of the pure snap/reset state machine (jumper_actuation.sequencing.sequencer)."""
from __future__ import annotations

import copy

import pytest

from jumper_actuation.sequencing.sequencer import (
    COOLING_F1,
    COOLING_F2,
    DRIVERS,
    FAULT,
    READY_S1,
    READY_S2,
    RESETTING,
    SNAPPING,
    WAITING,
    Command,
    Sequencer,
    SequencerConfig,
)


def alive(seq: Sequencer, wall: float, fractions=None):
    for d in DRIVERS:
        seq.heartbeat(d, wall, None if fractions is None else fractions.get(d, 0.0))


def ready(mode='s1', phase='S1') -> Sequencer:
    seq = Sequencer(SequencerConfig(mode=mode))
    alive(seq, 0.0, dict.fromkeys(DRIVERS, 0.0))
    seq.set_phase(phase)
    seq.tick(0.0, 0.0)
    return seq


def snapped() -> Sequencer:
    """READY_S2 after a snap: snapped to S2 and F1 cooled, the reset's starting point."""
    seq = ready()
    seq.request_snap()
    seq.set_phase('S2')
    seq.fraction('f1', 0.0)
    assert seq.state == READY_S2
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
                  seq.request_snap, seq.request_reset,
                  lambda: alive(seq, 100.0, dict.fromkeys(DRIVERS, 0.0))):
        event()
        assert seq.state == FAULT
    answer = seq.clear_fault()
    assert answer.accepted
    assert set(answer.commands) == {Command('set_heating', d, False) for d in DRIVERS}
    assert seq.state == WAITING
    alive(seq, 100.1, dict.fromkeys(DRIVERS, 0.0))
    seq.set_phase('S1')
    seq.tick(100.0, 100.1)
    assert seq.state == READY_S1


def test_missing_driver_faults_on_wall_time_not_sim_time():
    seq = snapped()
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
    # detected within driver_timeout + two ticks of the last heartbeat (the missed-count
    # rule: silent past the timeout at two successive ticks)
    assert seq.config.driver_timeout_s < 0.1 * k - 1.9 <= seq.config.driver_timeout_s + 0.2 \
        + 1e-9


@pytest.mark.parametrize('who', ['f1', 'sim'])
def test_heartbeats_served_after_a_late_tick_prevent_a_false_fault(who):
    """A node descheduled past the timeout: its first tick finds everybody silent, but the
    heartbeats that waited in its queue are served before the next tick (timers go first in
    an executor round): no FAULT. Silence at two successive ticks is one."""
    seq = ready()
    seq.simulator(0.0)
    seq.request_snap()
    assert seq.tick(0.0, 5.0) == ()              # the late tick: silence > timeout, once
    assert seq.state == SNAPPING and seq.silent == {*DRIVERS, 'sim'}
    alive(seq, 4.9)                              # the queued heartbeats, served after it
    seq.simulator(4.9)
    seq.tick(0.0, 5.2)
    assert seq.state == SNAPPING and not seq.silent
    # one of them really gone: FAULT at the second tick past its timeout, naming it
    others = [d for d in DRIVERS if d != who]
    for k, wall in enumerate((5.5, 6.5, 6.7)):
        for d in others:
            seq.heartbeat(d, wall)
        if who != 'sim':
            seq.simulator(wall)
        seq.tick(0.0, wall)
        assert (seq.state == FAULT) == (k == 2), (k, seq.state, seq.reason)
    assert ('simulator' if who == 'sim' else who) in seq.reason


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
    alive(seq, 0.1, dict.fromkeys(DRIVERS, 0.0))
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
    seq = snapped()
    heat = seq.request_reset().commands[0]
    epoch = seq.epoch
    seq.tick(0.0, 10.0)                     # the drivers vanish: silent at two ticks
    seq.tick(0.0, 10.2)
    assert seq.state == FAULT
    seq.clear_fault()
    alive(seq, 10.1, dict.fromkeys(DRIVERS, 0.0))
    seq.tick(0.0, 10.1)
    assert seq.state == READY_S2
    assert seq.call_result(heat, False, 'timed out', issued_in=RESETTING, epoch=epoch) == ()
    assert seq.state == READY_S2


# ---------------------------------------------------------------------------------------
# Motion timeouts: sim time since the state was entered, heaters off on the fault
# ---------------------------------------------------------------------------------------
def _at(seq: Sequencer, t: float) -> tuple:
    """Tick at sim time ``t`` with every driver alive at wall time ``t`` (liveness is not
    what these tests are about)."""
    alive(seq, t)
    return seq.tick(t, t)


def _in_state(state: str, t0: float) -> Sequencer:
    """A sequencer that entered ``state`` at sim time ``t0`` (>= 2 s) by the ordinary
    cycle."""
    assert t0 >= 2.0
    seq = ready()
    _at(seq, t0 if state == SNAPPING else 0.0)
    seq.request_snap()
    if state == SNAPPING:
        return seq
    _at(seq, t0 if state == COOLING_F1 else 1.0)
    seq.fraction('f1', 0.9)                   # F1 hot at the snap
    seq.set_phase('S2')
    if state == COOLING_F1:
        return seq
    seq.fraction('f1', 0.0)
    _at(seq, t0 if state == RESETTING else 2.0)
    seq.request_reset()
    if state == RESETTING:
        return seq
    for d in ('f2_left', 'f2_right'):
        seq.fraction(d, 0.9)
    _at(seq, t0)
    seq.set_phase('S1')
    return seq


TIMEOUTS = [(SNAPPING, 'snap_timeout_s', 'snap timed out: no S2'),
            (RESETTING, 'reset_timeout_s', 'reset timed out: no S1'),
            (COOLING_F1, 'cool_timeout_s', 'cooling F1 timed out: still warm'),
            (COOLING_F2, 'cool_timeout_s', 'cooling F2 timed out: still warm')]


@pytest.mark.parametrize('state,limit_name,reason', TIMEOUTS)
def test_motion_timeout_counts_sim_time_from_entering_the_state(state, limit_name, reason):
    t0 = 5.0                                   # entered late: the limit counts from here
    seq = _in_state(state, t0)
    assert seq.state == state and seq.entered_at == t0
    limit = getattr(seq.config, limit_name)
    assert _at(seq, t0 + limit) == ()          # exactly at the limit: still waiting
    assert seq.state == state
    cmds = _at(seq, t0 + limit * 1.001)
    assert seq.state == FAULT and seq.reason.startswith(reason), seq.reason
    assert f'{limit:g} s sim time' in seq.reason
    assert set(cmds) == {Command('set_heating', d, False) for d in DRIVERS}


@pytest.mark.parametrize('state,limit_name,reason', TIMEOUTS)
def test_paused_sim_never_times_out(state, limit_name, reason):
    """Sim time stands still (paused), wall time runs 10 limits on: no FAULT."""
    seq = _in_state(state, 3.0)
    limit = getattr(seq.config, limit_name)
    for k in range(1, 101):
        wall = 3.0 + 0.1 * limit * k
        alive(seq, wall)
        assert seq.tick(3.0, wall) == ()
    assert seq.state == state


@pytest.mark.parametrize('limit_name', ['reset_timeout_s', 'cool_timeout_s'])
def test_configured_timeouts_are_the_ones_used(limit_name):
    seq = _in_state(RESETTING if limit_name == 'reset_timeout_s' else COOLING_F1, 2.0)
    setattr(seq.config, limit_name, 0.25)
    _at(seq, 2.25)
    assert seq.state != FAULT
    _at(seq, 2.2501)
    assert seq.state == FAULT and '0.25 s sim time' in seq.reason


def test_cooling_f2_waits_for_the_slower_spring_then_times_out():
    seq = _in_state(COOLING_F2, 10.0)
    seq.fraction('f2_left', 0.0)               # one spring cold, the other still warm
    limit = seq.config.cool_timeout_s
    _at(seq, 10.0 + 0.5 * limit)
    assert seq.state == COOLING_F2
    _at(seq, 10.0 + 1.01 * limit)
    assert seq.state == FAULT and 'cooling F2' in seq.reason


def test_each_stage_gets_its_own_full_timeout():
    """A slow snap (90 % of its limit) does not eat into the cooling timeout after it."""
    seq = ready()
    seq.request_snap()
    snap = seq.config.snap_timeout_s
    _at(seq, 0.9 * snap)
    seq.fraction('f1', 0.9)
    seq.set_phase('S2')
    assert seq.state == COOLING_F1 and seq.entered_at == pytest.approx(0.9 * snap)
    _at(seq, 0.9 * snap + 0.99 * seq.config.cool_timeout_s)
    assert seq.state == COOLING_F1
    seq.fraction('f1', 0.01)
    assert seq.state == READY_S2
    _at(seq, 1e6)                               # READY states have no timeout
    assert seq.state == READY_S2


#: How to bring a fresh machine to each state: the events after ``ready()``, each with the
#: phase and fractions the structure would show there.
_ROUTE = {
    WAITING: [],
    READY_S1: [],
    SNAPPING: [('snap',), ('phase', 'SNAPPING')],
    COOLING_F1: [('snap',), ('fraction', 'f1', 0.9), ('phase', 'S2')],
    READY_S2: [('snap',), ('fraction', 'f1', 0.9), ('phase', 'S2'), ('fraction', 'f1', 0.0)],
    RESETTING: [('snap',), ('phase', 'S2'), ('fraction', 'f1', 0.0), ('reset',),
                ('fraction', 'f2_left', 0.5), ('phase', 'RESETTING')],
    COOLING_F2: [('snap',), ('phase', 'S2'), ('fraction', 'f1', 0.0), ('reset',),
                 ('fraction', 'f2_left', 0.9), ('phase', 'S1')],
}


def _drive(seq: Sequencer, route) -> None:
    for event, *args in route:
        {'snap': seq.request_snap, 'reset': seq.request_reset,
         'phase': seq.set_phase, 'fraction': seq.fraction}[event](*args)


def _full_cycle(seq: Sequencer) -> list:
    """Snap, S2, F1 cold, reset, S1, F2 cold; the states entered on the way."""
    start = len(seq.history)
    _drive(seq, [('snap',), ('fraction', 'f1', 0.9), ('phase', 'SNAPPING'),
                 ('phase', 'AIRBORNE'), ('phase', 'LANDED'), ('phase', 'S2'),
                 ('fraction', 'f1', 0.0), ('reset',), ('fraction', 'f2_left', 0.9),
                 ('fraction', 'f2_right', 0.9), ('phase', 'RESETTING'), ('phase', 'S1'),
                 ('fraction', 'f2_left', 0.0), ('fraction', 'f2_right', 0.0)])
    return [s for s, _ in seq.history[start:]]


@pytest.mark.parametrize('state', list(_ROUTE))
def test_fault_in_any_state_clears_to_a_clean_full_cycle(state):
    """FAULT in any state -> clear_fault + reset_simulation (the structure may be anywhere,
    heaters warm) -> READY_S1 once every heater is cold -> a clean full cycle."""
    seq = ready() if state != WAITING else Sequencer()
    _drive(seq, _ROUTE[state])
    assert seq.state == state
    off = {Command('set_heating', d, False) for d in DRIVERS}
    cmds = seq.call_result(Command('release'), False, 'injected')
    assert seq.state == FAULT and set(cmds) == off
    assert seq.clear_fault().accepted and seq.state == WAITING
    alive(seq, 1.0)                               # the drivers still beat
    assert set(seq.sim_reset('S1')) == off        # the simulator's reset: heaters off
    warm = [d for d in DRIVERS if seq.fractions[d] > seq.config.cool_fraction]
    if warm:
        assert seq.state == WAITING, f'READY with {warm} warm'
    for d in DRIVERS:
        seq.fraction(d, 0.0)
    seq.tick(0.0, 1.0)
    assert seq.state == READY_S1, seq.reason
    assert _full_cycle(seq) == [SNAPPING, COOLING_F1, READY_S2, RESETTING, COOLING_F2,
                                READY_S1]
