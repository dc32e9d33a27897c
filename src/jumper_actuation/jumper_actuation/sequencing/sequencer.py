"""The snap/reset sequencer as a pure state machine: events in, commands out (no rclpy).

Typical cycle (``start='s1'``)::

    READY_S1 -snap-> SNAPPING (heat F1; wait for phase S2)
             -> COOLING_F1 (F1 off; wait until its fraction <= cool_fraction)
             -> READY_S2 -reset-> RESETTING (heat F2 left+right; wait for phase S1)
             -> COOLING_F2 (F2 off; wait until both fractions <= cool_fraction) -> READY_S1

In paper mode (``start='paper'``) the structure is held at the snap start angle; snap asks
the simulator to release it instead of heating F1 (the paper's snap starts at rest with F1
exerting no force), and SNAPPING is left as before when phase S2 is reached.

``WAITING`` (start-up, or after clear_fault) lasts until every driver is alive and the
simulator's phase is a rest state (S1 -> READY_S1, S2 -> READY_S2).

Refusals change nothing. ``FAULT`` (a driver missing, a command failed or timed out, the
structure did not reach the expected state in time, or did something unexpected) is
absorbing: only :meth:`Sequencer.clear_fault` leaves it, and the machine then switches every
heater off and goes back to WAITING.

Times: ``now`` is sim time (s) for the motion timeouts (thermal and structural time scales
live on sim time, and a paused simulation must not fault); driver liveness is judged on a
separate wall/steady clock (``wall``), because a paused sim clock is not a dead driver.
The simulator's liveness likewise (:meth:`Sequencer.simulator`, watched once it has been
seen); a simulator that reports it stopped stepping is a FAULT with its reason. A silence is
a FAULT only when it is past its timeout at two successive ticks (a missed-count rule): a
node's executor serves its timer before the messages of the same round, so heartbeats that
had already arrived when one tick found a silence are counted before the next tick judges.

Direct simulator calls are followed, not faulted: a release in paper mode while READY_S1 is
the snap (SNAPPING); a ``reset_simulation`` (:meth:`Sequencer.sim_reset`) switches every
heater off and waits for the rest phase (WAITING -> READY_S1); pause/unpause only stop sim
time. :meth:`Sequencer.abort` switches every heater off and goes to WAITING from any state
but FAULT. WAITING becomes READY only with every heater known cold.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from jumper_actuation.protocol import phases
from jumper_actuation.protocol.sync import DRIVERS

F2 = ('f2_left', 'f2_right')

WAITING = 'WAITING'
READY_S1 = 'READY_S1'
SNAPPING = 'SNAPPING'
COOLING_F1 = 'COOLING_F1'
READY_S2 = 'READY_S2'
RESETTING = 'RESETTING'
COOLING_F2 = 'COOLING_F2'
FAULT = 'FAULT'
STATES = (WAITING, READY_S1, SNAPPING, COOLING_F1, READY_S2, RESETTING, COOLING_F2, FAULT)

#: Phases (jumper_actuation.protocol.phases) the structure may pass through in each
#: sequencer state (anything else = FAULT).
_ALLOWED_PHASES = {
    READY_S1: (phases.S1,),
    SNAPPING: (phases.S1, *phases.SNAP_PHASES, phases.S2),
    COOLING_F1: (phases.S2,),
    READY_S2: (phases.S2,),
    RESETTING: (phases.S2, phases.RESETTING, phases.S1),
    COOLING_F2: (phases.S1,),
}


@dataclass(frozen=True)
class Command:
    """What the node must do: ``('set_heating', driver, on)`` or ``('release', '', True)``."""
    kind: str
    target: str = ''
    value: bool = True


@dataclass(frozen=True)
class Answer:
    accepted: bool
    reason: str
    commands: tuple = ()


@dataclass
class SequencerConfig:
    mode: str = 's1'                 # 's1' (heat F1 to snap) | 'paper' (release the hold)
    snap_timeout_s: float = 10.0     # sim s from snap to phase S2
    reset_timeout_s: float = 30.0    # sim s from reset to phase S1
    cool_timeout_s: float = 60.0     # sim s to cool below cool_fraction
    cool_fraction: float = 0.05      # fraction below which a spring counts as cold
    driver_timeout_s: float = 1.5    # wall s without a heartbeat = driver missing
    sim_timeout_s: float = 1.5       # wall s without a simulator heartbeat = sim missing
    stall_warning_s: float = 0.6     # wall s without a heartbeat = stalled (a warning)
    require_sim: bool = False        # READY only with a live simulator (heartbeat seen)


@dataclass
class Sequencer:
    config: SequencerConfig = field(default_factory=SequencerConfig)
    state: str = WAITING
    reason: str = 'waiting for the drivers and the simulator phase'
    phase: str = ''
    fractions: dict = field(default_factory=lambda: {d: float('nan') for d in DRIVERS})
    last_seen: dict = field(default_factory=dict)      # driver -> wall time of heartbeat
    entered_at: float = 0.0                            # sim time the state was entered
    now: float = 0.0                                   # latest sim time seen
    wall: float = 0.0                                  # latest wall time seen
    history: list = field(default_factory=list)        # (state, reason) transitions
    epoch: int = 0                                     # clear_fault count
    silent: frozenset = frozenset()                    # past the timeout at the last tick
    f1_heated: bool = False                            # the snap under way heated F1

    # ------------------------------------------------------------------ helpers
    def _go(self, state: str, reason: str) -> None:
        self.state = state
        self.reason = reason
        self.entered_at = self.now
        self.history.append((state, reason))

    def _fault(self, reason: str) -> tuple:
        """Enter FAULT and switch every heater off."""
        if self.state == FAULT:
            return ()
        self._go(FAULT, reason)
        return tuple(Command('set_heating', d, False) for d in DRIVERS)

    def missing_drivers(self, wall: float) -> list:
        return [d for d in DRIVERS
                if d not in self.last_seen
                or wall - self.last_seen[d] > self.config.driver_timeout_s]

    def sim_missing(self, wall: float) -> bool:
        seen = self.last_seen.get('sim')
        return seen is not None and wall - seen > self.config.sim_timeout_s

    def stalled(self, wall: float) -> list:
        """Drivers/simulator silent for stall_warning_s but not yet missing (a warning)."""
        return [d for d, seen in self.last_seen.items()
                if self.config.stall_warning_s < wall - seen <= (
                    self.config.sim_timeout_s if d == 'sim' else self.config.driver_timeout_s)]

    def _known_cold(self) -> bool:
        return all(not (self.fractions.get(d, float('nan')) > self.config.cool_fraction)
                   for d in DRIVERS)

    def _cold(self, names) -> bool:
        return all(self.fractions.get(n, float('nan')) <= self.config.cool_fraction
                   for n in names)

    # ------------------------------------------------------------------ events
    def heartbeat(self, driver: str, wall: float, fraction: float | None = None) -> tuple:
        self.wall = max(self.wall, wall)
        if driver in DRIVERS:
            self.last_seen[driver] = wall
            if fraction is not None:
                self.fractions[driver] = float(fraction)
        return ()

    def simulator(self, wall: float, stopped: str = '') -> tuple:
        """A simulator heartbeat; ``stopped``: why it refuses to step ('' = it steps)."""
        self.wall = max(self.wall, wall)
        self.last_seen['sim'] = wall
        if stopped and self.state not in (WAITING, FAULT):
            return self._fault(f'simulator stopped: {stopped}')
        return ()

    def sim_reset(self, phase: str) -> tuple:
        """The simulation was reset (``reset_simulation``): heaters off, wait for rest."""
        self.phase = phase
        if self.state == FAULT:
            return ()
        self._go(WAITING, f'simulation reset (phase {phase}); waiting for a rest phase')
        return tuple(Command('set_heating', d, False) for d in DRIVERS) + self._progress()

    def abort(self) -> Answer:
        """Operator abort: every heater off, WAITING until the structure is at rest."""
        if self.state == FAULT:
            return Answer(False, f'abort refused: in FAULT ({self.reason}); heaters are off, '
                                 'call clear_fault')
        was = self.state
        self._go(WAITING, f'aborted in {was}; heaters off, waiting for a rest phase')
        return Answer(True, f'aborted in {was}: heaters off', tuple(
            Command('set_heating', d, False) for d in DRIVERS))

    def fraction(self, driver: str, value: float) -> tuple:
        if driver in DRIVERS:
            self.fractions[driver] = float(value)
        return self._progress()

    def set_phase(self, phase: str) -> tuple:
        self.phase = phase
        if self.state == READY_S1 and phase == phases.SNAPPING and self.config.mode == 'paper':
            self._go(SNAPPING, 'released directly (sim release service)')
            self.f1_heated = False
            return ()
        if self.state in _ALLOWED_PHASES and phase not in _ALLOWED_PHASES[self.state]:
            return self._fault(f'unexpected phase {phase} in state {self.state}')
        return self._progress()

    def tick(self, now: float, wall: float) -> tuple:
        """Periodic check: sim time ``now``, wall/steady time ``wall`` (both s)."""
        self.now = max(self.now, now)
        self.wall = max(self.wall, wall)
        if self.state == FAULT:
            return ()
        silent = set(self.missing_drivers(wall)) | ({'sim'} if self.sim_missing(wall) else set())
        confirmed, self.silent = silent & self.silent, frozenset(silent)
        missing = [d for d in DRIVERS if d in confirmed]
        if missing and self.state != WAITING:
            return self._fault(f'driver(s) {", ".join(missing)} missing '
                               f'(no heartbeat for {self.config.driver_timeout_s:g} s)')
        if 'sim' in confirmed and self.state != WAITING:
            return self._fault(f'simulator missing (no heartbeat for '
                               f'{self.config.sim_timeout_s:g} s)')
        elapsed = self.now - self.entered_at
        limits = {SNAPPING: ('snap', self.config.snap_timeout_s, 'no S2'),
                  RESETTING: ('reset', self.config.reset_timeout_s, 'no S1'),
                  COOLING_F1: ('cooling F1', self.config.cool_timeout_s, 'still warm'),
                  COOLING_F2: ('cooling F2', self.config.cool_timeout_s, 'still warm')}
        if self.state in limits:
            what, limit, result = limits[self.state]
            if elapsed > limit:
                return self._fault(f'{what} timed out: {result} after {limit:g} s sim time')
        return self._progress()

    def call_result(self, command: Command, ok: bool, reason: str = '',
                    issued_in: str | None = None, epoch: int | None = None) -> tuple:
        """Outcome of a command the node executed (a timeout is ok=False); ``issued_in``:
        the state the command was issued in (default: the current one); ``epoch``: the
        :attr:`epoch` at issue (a command issued before the last clear_fault is stale: its
        failure belongs to the fault already cleared)."""
        if ok or self.state == FAULT:
            return ()
        if epoch is not None and epoch != self.epoch:
            return ()
        if command.kind == 'set_heating' and not command.value \
                and (issued_in or self.state) in (WAITING, FAULT):
            return ()   # heaters off at start-up, on a fault, after clear_fault: best effort
        return self._fault(f'{command.kind} {command.target} failed: {reason}'.replace(
            '  ', ' '))

    # ------------------------------------------------------------------ requests
    def request_snap(self) -> Answer:
        if self.state != READY_S1:
            return Answer(False, self._refusal('snap', READY_S1))
        self._go(SNAPPING, 'snap requested')
        # the snap's own way, whatever the mode says later (/jumper/sim/info may change it)
        self.f1_heated = self.config.mode != 'paper'
        if not self.f1_heated:
            return Answer(True, 'snap accepted: releasing the held structure',
                          (Command('release'),))
        return Answer(True, 'snap accepted: heating F1', (Command('set_heating', 'f1', True),))

    def request_reset(self) -> Answer:
        if self.state != READY_S2:
            return Answer(False, self._refusal('reset', READY_S2))
        self._go(RESETTING, 'reset requested')
        return Answer(True, 'reset accepted: heating F2 left and right',
                      tuple(Command('set_heating', d, True) for d in F2))

    def clear_fault(self) -> Answer:
        if self.state != FAULT:
            return Answer(False, f'not in FAULT (state {self.state})')
        self.epoch += 1
        self._go(WAITING, f'fault cleared; waiting for the drivers and a rest phase '
                          f'(phase {self.phase or "unknown"})')
        return Answer(True, 'fault cleared', tuple(Command('set_heating', d, False)
                                                   for d in DRIVERS))

    def _refusal(self, what: str, needed: str) -> str:
        if self.state == FAULT:
            return f'{what} refused: in FAULT ({self.reason}); call clear_fault'
        if self.state == WAITING:
            missing = self.missing_drivers(self.wall)
            why = (f'driver(s) {", ".join(missing)} not alive' if missing else
                   f'structure not at rest in S1 or S2 (phase {self.phase or "unknown"})')
            return f'{what} refused: not ready, {why}'
        if self.state in (READY_S1, READY_S2):
            return f'{what} refused: structure is in {self.state[-2:]}, {what} needs ' \
                   f'{needed[-2:]}'
        return f'{what} refused: busy in {self.state}'

    # ------------------------------------------------------------------ progress
    def _progress(self) -> tuple:
        s = self.state
        if s == WAITING:
            sim_ok = not self.config.require_sim or (
                'sim' in self.last_seen and not self.sim_missing(self.wall))
            if not self.missing_drivers(self.wall) and self._known_cold() and sim_ok:
                if self.phase == phases.S1:
                    self._go(READY_S1, 'structure in S1')
                elif self.phase == phases.S2:
                    self._go(READY_S2, 'structure in S2')
            return ()
        if s == SNAPPING and self.phase == phases.S2:
            self._go(COOLING_F1, 'snapped to S2; cooling F1')
            if not self.f1_heated:      # a paper-mode release: F1 was never heated
                return ()
            # off whatever the mode is now: a snap that heated F1 switches it off (with the
            # mode changed to 'paper' under way, F1 stayed on into the reset's F2 heating)
            self.f1_heated = False
            return (Command('set_heating', 'f1', False),)
        if s == COOLING_F1 and self._cold(('f1',)):
            self._go(READY_S2, 'structure in S2, F1 cold')
            return ()
        if s == RESETTING and self.phase == phases.S1:
            self._go(COOLING_F2, 'reset to S1; cooling F2')
            return tuple(Command('set_heating', d, False) for d in F2)
        if s == COOLING_F2 and self._cold(F2):
            self._go(READY_S1, 'structure in S1, F2 cold')
            return ()
        return ()
