"""The cycle's phase machine (no rclpy): the phase, its log and the events, the events'
effects on phase and mode (through the engine's public API), the impact, the snap's
flights, and the settle test. :class:`PhaseMachine` is one object of a
:class:`jumper_sim_node.cycle.engine.CycleEngine`.

Cycle and phases (``CycleEngine.phase``)::

    S1 --snap onset--> SNAPPING --liftoff--> AIRBORNE --touchdown--> LANDED --settled--> S2
    S2 --theta moves back--> RESETTING --settled near S1--> S1

* ``S1``: start at rest on the cold S1 equilibrium (``start='s1'``), or, with
  ``start='paper'``, held at ``desc.snap.start_angle`` until ``CycleEngine.release``.
* ``S1 -> SNAPPING``: the first tape unlocks: theta crosses the tape's peak (lock)
  rotation upwards (the tape buckles, equilibrium is lost), or, for a model whose corners
  can differ, the leading corner does first (its ``first_unlock`` event; theta is the
  trailing corner's); paper mode: at ``release()``.
* F1 slack: during the dynamic snap F1 exerts no force (the folds outrun the contracting
  actuator, paper Sec. 3.3). Modelled choice: F1 goes slack when theta passes the foot of the
  tape's drop (slackening at the peak itself would let the unbuckled tape throw the
  structure back to S1) and is taut again at the landing (below), or, while the feet are
  down in SNAPPING, at the snap's first turning point theta_dot = 0 (a snap without a
  jump); a touchdown within the snap's window leaves it slack. Paper mode: slack from
  release.
* ``SNAPPING -> AIRBORNE``: a liftoff (the ground force per foot crosses zero downwards)
  once the tapes are buckled (theta past the drop). Before that the feet can only hop (the
  first tape's release shakes an asymmetric snap): a hop, the phase stays.
* ``AIRBORNE -> LANDED``: the landing of :mod:`jumper_sim_node.cycle.flights`: the touchdown
  that ends a flight in which the centre of mass turned over in the air. A touchdown that
  ends a flight which did not turn over (the feet back on the ground while the structure
  still rises: the ground pushes again) returns to SNAPPING; the next liftoff is AIRBORNE
  again. The jump is the snap's flight with the highest apex (flights.FlightLog.jump, the
  one definition the analysis shares); its liftoff sample is ``CycleEngine.liftoff``.
  Later liftoffs and touchdowns (the vibrating structure's bouts) keep LANDED.
* ``LANDED -> S2``: settled (below). Without a jump SNAPPING goes straight to S2.
* ``S2 -> RESETTING``: theta falls RESET_DEPARTURE below the cold S2 equilibrium (only F2
  can push it there: every F1 state pushes theta up).
* ``RESETTING -> S1``: settled with theta below the tape's peak rotation (rising branch).

Settled: for SETTLE_WINDOW_S without interruption the feet are down, the inertial
generalised force is below CALM_INERTIA * M_lock and |theta_dot| is below CALM_RATE (the
window spans several periods of the slowest mode, so a turning point of a vibration does
not count).
"""
from __future__ import annotations

import math
from dataclasses import replace

from jumper_actuation.protocol.phases import SNAP_PHASES  # the snap logs their flights
from jumper_sim_node.cycle import flights

TIME_EPS = 1e-12                   # s, the cycle's time comparisons
CALM_INERTIA = 1e-3                # |inertial force| / M_lock below this: calm
CALM_RATE = 0.02                   # rad/s
SETTLE_WINDOW_S = 0.1              # s of uninterrupted calm = settled
RESET_DEPARTURE = math.radians(0.5)   # theta below cold S2 by this: RESETTING
BREAKPOINTS = ('x1_zero', 'x2_zero')    # actuator slack points: segment ends, no event logged


class PhaseMachine:
    """The phases of the cycle ``cycle`` (a CycleEngine: its time, state, mode and public
    actions ``set_f1_slack``, ``lift_off``, ``touch_down``, ``ground_force``): the phase,
    its log [(phase, t)], the events, the snap's flights (flights.FlightLog), the jump's
    liftoff and landing samples, the snap's onset and the tapes' buckling times."""

    def __init__(self, cycle):
        self.cycle = cycle
        self.phase = 'S1'
        self.phase_log: list = [('S1', 0.0)]
        self.events: list = []
        self.calm_since = 0.0 if cycle.start == 's1' else None
        self.buckled = False
        self.liftoff = None         # the jump's liftoff (flights.FlightLog)
        self.touchdown = None       # the landing (after the impulse)
        self.flights: flights.FlightLog | None = None      # the snap's, from its onset
        self.snap_onset_time = float('nan')
        self.buckled_time = float('nan')            # the tapes buckled (paper mode: release)
        self._rows: list = []                       # samples at contact events (off the grid)

    # -- bookkeeping ---------------------------------------------------------------------
    def event(self, name, **info):
        """Log the event ``name`` at the cycle's time, phase and theta."""
        cyc = self.cycle
        self.events.append({'name': name, 't': float(cyc.t), 'phase': self.phase,
                            'theta': float(cyc.theta), **info})

    def set_phase(self, phase, t=None):
        """Enter ``phase`` at t (default: the cycle's time)."""
        if phase != self.phase:
            if phase == 'S1':              # back in S1: the next snap buckles and jumps anew
                self.buckled = False
            self.phase = phase
            self.phase_log.append((phase, float(self.cycle.t if t is None else t)))

    def interrupt_calm(self):
        """The structure moves: the settle window starts anew."""
        self.calm_since = None

    def take_rows(self) -> list:
        """The samples at contact events since the last call (off the grid)."""
        rows, self._rows = self._rows, []
        return rows

    def release(self):
        """Paper mode: the structure is let go at the cycle's time (F1 already slack)."""
        t = self.cycle.t
        self.set_phase('SNAPPING')
        self.snap_onset_time = self.buckled_time = t
        self.flights = flights.FlightLog(t, self.cycle.gravity)
        self.buckled = True
        self.calm_since = None
        self.event('release')

    def classify(self, t, th, contact, inertia, thd):
        """Settle / reset transitions at grid time t (no change of physics)."""
        cyc = self.cycle
        calm = (contact and abs(inertia) < CALM_INERTIA * cyc.reference_moment
                and abs(thd) < CALM_RATE)
        if not calm:
            self.calm_since = None
        elif self.calm_since is None:
            self.calm_since = t
        settled = calm and t - self.calm_since >= SETTLE_WINDOW_S - TIME_EPS
        ph = self.phase
        if settled and not cyc.f1_slack and (ph == 'LANDED' or (ph == 'SNAPPING' and self.buckled)):
            self.set_phase('S2', t)
        elif ph == 'S2' and th < cyc.theta_s2 - RESET_DEPARTURE:
            self.set_phase('RESETTING', t)
        elif ph == 'RESETTING' and settled and th < cyc.lock_rotation:
            self.set_phase('S1', t)
        return settled

    def apply(self, name, rising=True):
        """The event ``name`` at the cycle's time and state: change mode, phase, ledger.
        ``rising``: the event function was negative before the crossing."""
        if isinstance(name, tuple):
            self._tape_event(self.cycle.kinks[name[1]], rising)
        elif name == 'first_unlock':
            if self.phase == 'S1':
                self._start_snap()
        elif name == 'liftoff':
            self._lift()
        elif name in BREAKPOINTS:               # the step restarts on the breakpoint
            return
        elif name == 'turnaround':
            self.cycle.set_f1_slack(False)
            self.event('snap_turnaround')
        elif name == 'touchdown':
            self._impact()
        else:
            raise AssertionError(name)

    def _tape_event(self, r, up):
        cyc = self.cycle
        kind = 'tape_breakpoint'
        if r == cyc.lock_rotation:
            kind = 'tape_unlock' if up else 'tape_lock'
        self.event(kind, rotation=r, up=bool(up))
        if kind == 'tape_unlock' and self.phase == 'S1':
            self._start_snap()
        if (up and r == cyc.buckled_rotation and self.phase == 'SNAPPING'
                and not self.buckled):
            self.buckled = True
            self.buckled_time = cyc.t
            cyc.set_f1_slack(True)
        self.calm_since = None

    def _start_snap(self):
        """The snap's onset: the first tape unlocks (theta's own unlock when the corners
        move together; the leading corner's, 'first_unlock', when they can differ)."""
        t = self.cycle.t
        self.set_phase('SNAPPING')
        self.snap_onset_time = t
        self.flights = flights.FlightLog(t, self.cycle.gravity)
        self.event('snap_onset')

    def _event_row(self, sample):
        """A sample at a contact event, off the grid: the stream carries the exact liftoff
        and touchdown (flights.FlightLog is fed the same states the engine has); one per
        instant (a touchdown that lifts off again at once gives the touchdown's)."""
        rows = self._rows
        if not rows or rows[-1].t < sample.t:
            rows.append(sample)

    def _lift(self, rebound: bool = False):
        """The feet leave the ground at the cycle's time (``rebound``: the impact already
        sent them up): a flight of the snap's FlightLog (a jump candidate once the tapes
        are buckled: AIRBORNE) or a hop outside the snap."""
        cyc = self.cycle
        if not rebound:
            cyc.lift_off()
        self.calm_since = None
        log = self.flights if self.phase in SNAP_PHASES else None
        s = cyc.state
        if not rebound:                        # the last instant of contact: force zero
            self._event_row(replace(s, contact=True))
        if log is None:                        # not in a snap: a hop in S1, S2, RESETTING
            self.event('hop')
            return
        log.liftoff(cyc.t, s.z_com, s.v_com, s.ke_vertical, buckled=self.buckled,
                    payload=s)
        if self.phase in ('SNAPPING', 'AIRBORNE') and self.buckled:
            self.set_phase('AIRBORNE')
            self.liftoff = log.jump.payload
            self.event('liftoff', ke_vertical=s.ke_vertical, v_com=s.v_com)
        else:
            self.event('hop')

    def _impact(self):
        cyc = self.cycle
        z_dot = float(cyc.state.z_dot)
        loss, rebounds = cyc.touch_down()
        log = self.flights
        kind = log.touchdown(cyc.t) if log is not None and log.airborne else None
        landing = kind == flights.LANDING
        lifts = rebounds or cyc.ground_force() < 0.0
        if landing:
            self.set_phase('LANDED')
            self.liftoff = log.jump.payload
            self.touchdown = cyc.state
        elif self.phase == 'AIRBORNE' and not lifts:
            self.set_phase('SNAPPING')        # the ground pushes again: the snap goes on
        self.event('touchdown', z_dot=z_dot, impact_loss=loss, landing=landing)
        self._event_row(cyc.state)
        if landing:
            cyc.set_f1_slack(False)
        if lifts:                              # back in the air at once (a bounce)
            self._lift(rebound=rebounds)
        self.calm_since = None
