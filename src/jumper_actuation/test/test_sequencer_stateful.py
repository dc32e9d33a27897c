"""The pure Sequencer under random sequences of requests and events
(hypothesis.stateful): snap, reset, clear_fault and abort requests, driver fractions and
heartbeats, lost heartbeats, simulator heartbeats (stepping or stopped), phases, simulation
resets, sim info updates (the start mode the node follows), failed commands and time.

The heaters are modelled by the commands the machine gives (a driver heats from its last
'on' to its next 'off'); fractions are arbitrary, as a late or wrong driver may report.
Invariants, after every step:

* F1 and the F2 pair are never heated at once;
* a refused request changes no state (and gives no command);
* FAULT is left only by an accepted clear_fault;
* no state outlives its timeout in sim time (SNAPPING, RESETTING, the coolings): every
  accepted snap ends in READY_S2 or FAULT, every accepted reset in READY_S1 or FAULT,
  within its timeouts, unless an abort or a simulation reset ends it first (then WAITING,
  or a READY state the rest phase gives at once).
"""
from __future__ import annotations

import copy
import math

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)

from jumper_actuation.protocol import phases
from jumper_actuation.sequencing import sequencer as sq
from jumper_actuation.sequencing.sequencer import Sequencer, SequencerConfig

SNAP_STATES = (sq.SNAPPING, sq.COOLING_F1)
RESET_STATES = (sq.RESETTING, sq.COOLING_F2)
#: states an aborted or reset simulation may end a snap or a reset in
ENDED_BY_OPERATOR = (sq.WAITING, sq.READY_S1, sq.READY_S2)
PHASES = tuple(phases.PHASES)
#: a driver's fraction: cold, just below and above the cool threshold, warm, hot, unknown
fractions = st.sampled_from([0.0, 0.04, 0.06, 0.5, 1.0, float('nan')])
#: the rest phases come more often: they move the machine on
PHASE_DRAWS = st.sampled_from(PHASES + (phases.S1, phases.S2) * 3)


def _limits(cfg: SequencerConfig) -> dict:
    return {sq.SNAPPING: cfg.snap_timeout_s, sq.RESETTING: cfg.reset_timeout_s,
            sq.COOLING_F1: cfg.cool_timeout_s, sq.COOLING_F2: cfg.cool_timeout_s}


class SequencerMachine(RuleBasedStateMachine):
    """A Sequencer, the heaters its commands switch, sim and wall time."""

    @initialize(mode=st.sampled_from(['s1', 'paper']), require_sim=st.booleans(),
                at=st.sampled_from([sq.WAITING, sq.READY_S1, sq.READY_S2]))
    def start(self, mode, require_sim, at=sq.WAITING):
        """A fresh sequencer, left WAITING or brought to rest in S1 or S2 (so that short
        runs of rules reach the snaps and resets)."""
        self.seq = Sequencer(SequencerConfig(mode=mode, require_sim=require_sim))
        self.heating = dict.fromkeys(sq.DRIVERS, False)
        self.now = 0.0
        self.wall = 0.0
        self.issued: list = []            # (command, state, epoch) of every 'on' command
        self.last = None                   # the rule that ran last
        if at != sq.WAITING:
            for d in sq.DRIVERS:
                self.seq.heartbeat(d, 0.0, 0.0)
            self.seq.simulator(0.0)
            self.seq.set_phase(phases.S1 if at == sq.READY_S1 else phases.S2)
            self.seq.tick(0.0, 0.0)
            assert self.seq.state == at
        self.before = self.seq.state

    # ------------------------------------------------------------------ plumbing
    def _apply(self, commands) -> None:
        for c in commands:
            if c.kind == 'set_heating':
                self.heating[c.target] = c.value
                if c.value:
                    self.issued.append((c, self.seq.state, self.seq.epoch))

    def _event(self, name: str, commands) -> None:
        self.last = name
        self._apply(commands)

    def _request(self, name: str, call) -> None:
        snapshot = copy.deepcopy(self.seq.__dict__)
        answer = call()
        assert answer.reason
        if not answer.accepted:
            assert answer.commands == ()
            assert self.seq.__dict__ == snapshot, f'refused {name} changed the state'
        self._event(name if answer.accepted else f'refused {name}', answer.commands)

    def _step(self, method, *args):
        self.before = self.seq.state
        return method(*args)

    # ------------------------------------------------------------------ requests
    @rule()
    def snap(self):
        self.before = self.seq.state
        self._request('snap', self.seq.request_snap)

    @rule()
    def reset(self):
        self.before = self.seq.state
        self._request('reset', self.seq.request_reset)

    @rule()
    def clear_fault(self):
        self.before = self.seq.state
        self._request('clear_fault', self.seq.clear_fault)

    @rule()
    def abort(self):
        self.before = self.seq.state
        self._request('abort', self.seq.abort)

    # ------------------------------------------------------------------ events
    @rule(driver=st.sampled_from(sq.DRIVERS), value=fractions)
    def fraction(self, driver, value):
        self._event('fraction', self._step(self.seq.fraction, driver, value))

    @rule(value=st.one_of(st.none(), fractions))
    def heartbeats(self, value):
        """Every driver beats now (with a fraction or without)."""
        self.before = self.seq.state
        for d in sq.DRIVERS:
            self.seq.heartbeat(d, self.wall, value)
        self._event('heartbeat', ())

    @rule(driver=st.sampled_from(sq.DRIVERS), value=st.one_of(st.none(), fractions))
    def heartbeat(self, driver, value):
        self._event('heartbeat', self._step(self.seq.heartbeat, driver, self.wall, value))

    @rule(stopped=st.sampled_from(['', '', 'the model failed to step']))
    def simulator(self, stopped):
        self._event('simulator', self._step(self.seq.simulator, self.wall, stopped))

    @rule(phase=PHASE_DRAWS)
    def phase(self, phase):
        self._event('phase', self._step(self.seq.set_phase, phase))

    @rule(phase=st.sampled_from(PHASES))
    def sim_reset(self, phase):
        self._event('sim_reset', self._step(self.seq.sim_reset, phase))

    @rule(mode=st.sampled_from(['s1', 'paper']))
    def sim_info(self, mode):
        """/jumper/sim/info names the start mode: the node sets the config's mode."""
        self.before = self.seq.state
        self.seq.config.mode = mode
        self._event('sim_info', ())

    @precondition(lambda self: self.issued)
    @rule(data=st.data())
    def command_failed(self, data):
        c, state, epoch = data.draw(st.sampled_from(self.issued))
        self._event('call_result', self._step(self.seq.call_result, c, False, 'timed out',
                                              state, epoch))

    @rule(dt=st.floats(0.0, 2.0))
    def wall_passes(self, dt):
        """Wall time passes without heartbeats (lost heartbeats), then a tick."""
        self.wall += dt
        self._event('tick', self._step(self.seq.tick, self.now, self.wall))

    @rule(dt=st.sampled_from([0.05, 0.5, 5.0, 9.9, 10.1, 29.0, 31.0, 61.0]))
    def sim_time_passes(self, dt):
        """Sim time passes (heartbeats keep coming on wall time), then a tick."""
        self.now += dt
        self.wall += 0.05
        self.before = self.seq.state
        for d in sq.DRIVERS:
            self.seq.heartbeat(d, self.wall)
        self.seq.simulator(self.wall)
        self._event('tick', self.seq.tick(self.now, self.wall))

    @rule()
    def world_responds(self):
        """What the structure and the drivers do next when nobody interferes: the snap
        reaches S2, the reset S1, a cooling spring gets cold, a WAITING machine sees the
        drivers and the rest phase. (Random rules alone seldom chain the 4-6 steps a cycle
        needs.)"""
        self.before = state = self.seq.state
        if state == sq.SNAPPING:
            out = self.seq.set_phase(phases.S2)
        elif state == sq.RESETTING:
            out = self.seq.set_phase(phases.S1)
        elif state in (sq.COOLING_F1, sq.COOLING_F2):
            out = ()
            for d in ('f1',) if state == sq.COOLING_F1 else sq.F2:
                out += self.seq.fraction(d, 0.0)
        else:
            for d in sq.DRIVERS:
                self.seq.heartbeat(d, self.wall, 0.0)
            self.seq.simulator(self.wall)
            out = self.seq.set_phase(self.seq.phase if self.seq.phase in (phases.S1, phases.S2)
                                     else phases.S1)
        self._event('world', out)

    # ------------------------------------------------------------------ invariants
    @invariant()
    def f1_and_f2_never_heated_at_once(self):
        assert not (self.heating['f1'] and any(self.heating[d] for d in sq.F2)), \
            (self.heating, self.seq.history[-3:])

    @invariant()
    def fault_is_left_only_by_clear_fault(self):
        if self.before == sq.FAULT and self.seq.state != sq.FAULT:
            assert self.last == 'clear_fault', (self.last, self.seq.history[-3:])

    @invariant()
    def fault_switches_every_heater_off(self):
        if self.seq.state == sq.FAULT:
            assert not any(self.heating.values()), self.heating

    @invariant()
    def no_state_outlives_its_timeout(self):
        limit = _limits(self.seq.config).get(self.seq.state)
        if limit is not None:
            assert self.seq.now - self.seq.entered_at <= limit + 1e-9, \
                (self.seq.state, self.seq.now, self.seq.entered_at)

    @invariant()
    def a_snap_ends_in_ready_s2_or_fault(self):
        self._ends(SNAP_STATES, (sq.READY_S2, sq.FAULT))
        self._ends(RESET_STATES, (sq.READY_S1, sq.FAULT))

    def _ends(self, running, ends):
        if self.before in running and self.seq.state not in running:
            if self.last in ('abort', 'sim_reset'):
                assert self.seq.state in ENDED_BY_OPERATOR, (self.last, self.seq.state)
            else:
                assert self.seq.state in ends, (self.before, self.last, self.seq.history[-3:])

    @invariant()
    def times_never_run_backwards(self):
        assert math.isfinite(self.seq.now) and self.seq.now <= self.now + 1e-12


SequencerMachine.TestCase.settings = settings(
    max_examples=150, stateful_step_count=40, deadline=30000, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow])
test_sequencer_under_random_requests_and_events = SequencerMachine.TestCase


def test_every_state_is_reached_by_the_rules():
    """A control for the machine above: the rules do drive the sequencer through a whole
    cycle (a stateful test that never left WAITING would check nothing)."""
    m = SequencerMachine()
    m.start(mode='s1', require_sim=False)
    m.heartbeats(0.0)
    m.phase(phases.S1)
    m.wall_passes(0.1)
    m.snap()
    m.phase(phases.S2)
    m.fraction('f1', 0.0)
    m.reset()
    m.phase(phases.S1)
    m.fraction('f2_left', 0.0)
    m.fraction('f2_right', 0.0)
    assert [s for s, _ in m.seq.history] == [sq.READY_S1, sq.SNAPPING, sq.COOLING_F1, sq.READY_S2,
                                              sq.RESETTING, sq.COOLING_F2, sq.READY_S1]


def test_found_a_mode_change_during_the_snap_keeps_f1_off_for_the_reset():
    """Found by the machine above (5,000 random runs, shrunk): a snap accepted in mode
    's1' heats F1; /jumper/sim/info then says 'paper'; on reaching S2 the sequencer asked
    the mode, not the snap, and left F1 heated; F1's last fraction (cold, from before the
    heating) let READY_S2 come at once, and the reset heated the F2 pair beside it."""
    m = SequencerMachine()
    m.start(mode='s1', require_sim=False, at=sq.READY_S1)
    m.snap()
    m.sim_info('paper')
    m.world_responds()                  # S2: COOLING_F1
    m.phase(phases.S2)                  # F1's stale fraction 0.0: READY_S2
    m.reset()
    m.f1_and_f2_never_heated_at_once()
    assert m.heating == {'f1': False, 'f2_left': True, 'f2_right': True}
