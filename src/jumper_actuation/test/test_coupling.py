"""The pure parts of the deterministic coupling: the heater's thermal state, the sync
protocol (messages, the simulator's gate) and the sequencer's events for direct simulator
calls, liveness and abort (docs/coupling.md)."""
from __future__ import annotations

import math

import pytest

from jumper_actuation.laws import niti
from jumper_actuation.laws.heater import ThermalState, TimeConstants
from jumper_actuation.protocol.sync import Ack, HeaterCommand, ProtocolError, Sync, SyncGate
from jumper_actuation.sequencing.sequencer import (
    DRIVERS,
    FAULT,
    READY_S1,
    READY_S2,
    SNAPPING,
    WAITING,
    Command,
    Sequencer,
    SequencerConfig,
)

TC = TimeConstants(0.5, 3.0)


# -- the thermal state --------------------------------------------------------------------
def test_thermal_state_is_the_exact_law():
    s = ThermalState(1.0, 0.2, True)
    assert s.at(1.0, TC) == pytest.approx(0.2, abs=1e-15)
    assert s.at(1.7, TC) == niti.advance_fraction(0.2, True, 0.7, TC)
    with pytest.raises(ValueError):
        s.at(0.9, TC)
    off = s.switched(2.0, False, TC)
    assert off.t0 == 2.0 and off.xi0 == s.at(2.0, TC) and not off.heating
    # the same switch computed twice gives the same floats (what makes the graph agree)
    assert s.switched(2.0, False, TC) == off


def test_time_to_reach_inverts_the_law():
    cool = ThermalState(0.0, 0.9, False)
    t = cool.time_to_reach(0.05, TC)
    assert cool.at(t, TC) == pytest.approx(0.05, rel=1e-12)
    assert cool.time_to_reach(0.95, TC) == 0.0          # already below
    assert ThermalState(0.0, 0.0, False).time_to_reach(0.05, TC) == 0.0
    heat = ThermalState(0.0, 0.1, True)
    assert heat.at(heat.time_to_reach(0.6, TC), TC) == pytest.approx(0.6, rel=1e-12)
    assert heat.time_to_reach(1.0, TC) == math.inf


@pytest.mark.parametrize('kw', [{'t0': math.nan}, {'xi0': 1.5}, {'xi0': math.nan}])
def test_bad_thermal_state_refused(kw):
    with pytest.raises(ValueError):
        ThermalState(**kw)


# -- messages ----------------------------------------------------------------------------
def test_messages_round_trip_exactly():
    s = Sync('a', 3, 0.1 + 0.2, 'phase', ('SNAPPING', 'AIRBORNE'), 'AIRBORNE', 'h1')
    assert Sync.parse(dict(s.values())) == s
    a = Ack('a', 3, 'h2', {'f1': False, 'f2_left': True})
    assert Ack.parse(dict(a.values())) == a
    c = HeaterCommand(True, 1 / 3, '/jumper/sequencer')
    assert HeaterCommand.parse(dict(c.values())) == c


@pytest.mark.parametrize('values', [
    {}, {'session': 'a', 'seq': '1', 't_s': 'nan', 'reason': 'phase', 'phase': 'S1'},
    {'session': 'a', 'seq': '-1', 't_s': '0', 'reason': 'phase', 'phase': 'S1'},
    {'session': 'a', 'seq': '1', 't_s': '0', 'reason': 'nope', 'phase': 'S1'},
    {'session': 'a', 'seq': '1', 't_s': '0', 'reason': 'phase', 'phase': 'FLYING'},
    {'session': '', 'seq': '1', 't_s': '0', 'reason': 'phase', 'phase': 'S1'}])
def test_bad_sync_refused(values):
    with pytest.raises(ProtocolError):
        Sync.parse(values)


def test_bad_ack_and_command_refused():
    with pytest.raises(ProtocolError):
        Ack.parse({'seq': '1', 'expect': 'f9=on'})
    with pytest.raises(ProtocolError):
        HeaterCommand.parse({'heating': 'maybe', 't_s': '1'})
    with pytest.raises(ProtocolError):
        HeaterCommand.parse({'heating': 'on', 't_s': 'inf'})


# -- the simulator's gate ----------------------------------------------------------------
def test_gate_holds_until_ack_and_announced_driver_states():
    g = SyncGate('me', timeout_s=5.0)
    s = g.open(1.25, 'phase', ['S2'], 'S2', wall=0.0, follower=True)
    assert not g.release(0.1) and g.missing() == ['ack of sync 1']
    g.driver_state('f1', 1.25, False)                 # the state may come first
    g.on_ack(Ack('other', 1, '', {}))                 # another simulator's: not ours
    assert not g.release(0.2)
    g.on_ack(Ack('me', s.seq, '', {'f1': False, 'f2_left': True}))
    assert g.missing() == ['f2_left on at 1.250000 s']
    g.driver_state('f2_left', 1.0, True)              # an older state does not count
    assert not g.release(0.3)
    g.driver_state('f2_left', 1.25, True)
    assert g.release(0.4) and g.held is None and not g.timed_out


def test_gate_without_follower_and_timeout():
    g = SyncGate('me', timeout_s=1.0)
    g.open(0.0, 'start', [], 'S1', wall=0.0, follower=False)
    assert g.release(0.0)
    g.open(0.5, 'phase', ['SNAPPING'], 'SNAPPING', wall=10.0, follower=True)
    assert not g.release(10.5)
    assert g.release(11.5) and g.timed_out


def test_gate_serves_each_hold_request_once():
    g = SyncGate('me')
    assert not g.hold_requested
    g.on_ack(Ack('me', 0, 'h1', {}))
    assert g.hold_requested
    s = g.open(0.25, 'hold', [], 'S1', wall=0.0, follower=True)
    assert s.hold == 'h1' and not g.hold_requested
    g.on_ack(Ack('me', s.seq, 'h1', {'f1': True}))
    assert not g.hold_requested


# -- the sequencer's new events ----------------------------------------------------------
def ready(mode='s1', phase='S1') -> Sequencer:
    seq = Sequencer(SequencerConfig(mode=mode))
    for d in DRIVERS:
        seq.heartbeat(d, 0.0, 0.0)
    seq.set_phase(phase)
    seq.tick(0.0, 0.0)
    return seq


def test_reset_simulation_is_followed_from_s2():
    seq = ready(phase='S2')
    assert seq.state == READY_S2
    cmds = seq.sim_reset('S1')
    assert set(cmds) == {Command('set_heating', d, False) for d in DRIVERS}
    assert seq.state == READY_S1


def test_reset_simulation_in_fault_keeps_fault_then_clear_gives_ready_s1():
    seq = ready(phase='S2')
    seq.call_result(Command('set_heating', 'f1', True), False, 'boom')
    assert seq.state == FAULT
    assert seq.sim_reset('S1') == ()
    assert seq.state == FAULT
    seq.clear_fault()
    seq.tick(0.0, 0.1)
    assert seq.state == READY_S1


def test_direct_release_in_paper_mode_is_the_snap():
    seq = ready(mode='paper')
    assert seq.set_phase('SNAPPING') == ()
    assert seq.state == SNAPPING
    seq2 = ready(mode='s1')
    seq2.set_phase('SNAPPING')            # no heating asked: something else moved it
    assert seq2.state == FAULT


def test_abort_switches_heaters_off_and_waits():
    seq = ready()
    seq.request_snap()
    a = seq.abort()
    assert a.accepted and set(a.commands) == {Command('set_heating', d, False)
                                              for d in DRIVERS}
    assert seq.state == WAITING
    seq.fraction('f1', 0.5)
    seq.tick(0.0, 0.1)
    assert seq.state == WAITING          # F1 still warm: not ready
    seq.fraction('f1', 0.01)
    assert seq.state == READY_S1


def test_simulator_stop_and_silence_fault_with_the_reason():
    seq = ready()
    seq.simulator(0.0)
    seq.request_snap()
    cmds = seq.simulator(0.1, 'model step failed: ValueError: nan')
    assert seq.state == FAULT and 'nan' in seq.reason
    assert set(cmds) == {Command('set_heating', d, False) for d in DRIVERS}
    seq = ready()
    seq.simulator(0.0)
    for d in DRIVERS:
        seq.heartbeat(d, 1.0)
    assert seq.stalled(1.0) == ['sim']    # silent 1 s: a stall, a warning only
    seq.tick(0.0, 1.0)
    assert seq.state == READY_S1
    for d in DRIVERS:
        seq.heartbeat(d, 2.0)
    seq.tick(0.0, 2.0)                    # silent past sim_timeout_s: suspect
    assert seq.state == READY_S1
    for d in DRIVERS:
        seq.heartbeat(d, 2.2)
    seq.tick(0.0, 2.2)                    # ... at two successive ticks: missing
    assert seq.state == FAULT and 'simulator missing' in seq.reason
