"""The cycle's phase machine (a mixin of :class:`jumper_sim_node.cycle.engine.CycleEngine`):
the events' effects on phase, mode and ledger, the impact, and the settle test.

Cycle and phases (``CycleEngine.phase``)::

    S1 --snap onset--> SNAPPING --liftoff--> AIRBORNE --touchdown--> LANDED --settled--> S2
    S2 --theta moves back--> RESETTING --settled near S1--> S1

* ``S1``: start at rest on the cold S1 equilibrium (``start='s1'``), or, with
  ``start='paper'``, held at ``desc.snap.start_angle`` until :meth:`CycleEngine.release`.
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
  one definition the analysis shares); its liftoff sample is :attr:`CycleEngine.liftoff`.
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

from jumper_sim_node.cycle import flights

TIME_EPS = 1e-12                   # s, the cycle's time comparisons
CALM_INERTIA = 1e-3                # |inertial force| / M_lock below this: calm
CALM_RATE = 0.02                   # rad/s
SETTLE_WINDOW_S = 0.1              # s of uninterrupted calm = settled
RESET_DEPARTURE = math.radians(0.5)   # theta below cold S2 by this: RESETTING
BREAKPOINTS = ('x1_zero', 'x2_zero')    # actuator slack points: segment ends, no event logged
SNAP_PHASES = ('SNAPPING', 'AIRBORNE', 'LANDED')   # the phases whose flights the snap logs


class CyclePhases:
    """Phase transitions, F1 slack/taut, tape events and the impact of a CycleEngine (its
    model, state, phase and ledger)."""

    def _set_slack(self, slack: bool):
        if slack == self._f1_slack:
            return
        e = float(self.model.f1_energy(self._y, self._xi[0]))
        self._w['f1_slack_exchange'] += -e if slack else e
        self._f1_slack = slack
        self._event('f1_slack' if slack else 'f1_taut', f1_energy=e)

    def _classify(self, t, th, contact, inertia, thd):
        """Settle / reset transitions at grid time t (no change of physics)."""
        calm = (contact and abs(inertia) < CALM_INERTIA * self._m_ref
                and abs(thd) < CALM_RATE)
        if not calm:
            self._calm_since = None
        elif self._calm_since is None:
            self._calm_since = t
        settled = calm and t - self._calm_since >= SETTLE_WINDOW_S - TIME_EPS
        ph = self._phase
        if ph == 'LANDED' and settled and not self._f1_slack:
            self._set_phase('S2', t)
        elif ph == 'SNAPPING' and settled and not self._f1_slack and self._buckled:
            self._set_phase('S2', t)
        elif ph == 'S2' and th < self.theta_s2 - RESET_DEPARTURE:
            self._set_phase('RESETTING', t)
        elif ph == 'RESETTING' and settled and th < self.lock_rotation:
            self._set_phase('S1', t)
        return settled

    def _apply(self, name, rising=True):
        """The event at self._t (state self._y): change mode, phase, ledger. ``rising``:
        the event function was negative before the crossing."""
        if isinstance(name, tuple):
            self._tape_event(self.kinks[name[1]], rising)
        elif name == 'first_unlock':
            if self._phase == 'S1':
                self._start_snap()
        elif name == 'liftoff':
            self._lift()
        elif name in BREAKPOINTS:               # the step restarts on the breakpoint
            return
        elif name == 'turnaround':
            self._set_slack(False)
            self._event('snap_turnaround')
        elif name == 'touchdown':
            self._impact()
        else:
            raise AssertionError(name)

    def _tape_event(self, r, up):
        kind = 'tape_breakpoint'
        if r == self.lock_rotation:
            kind = 'tape_unlock' if up else 'tape_lock'
        self._event(kind, rotation=r, up=bool(up))
        if kind == 'tape_unlock' and self._phase == 'S1':
            self._start_snap()
        if (up and r == self.buckled_rotation and self._phase == 'SNAPPING'
                and not self._buckled):
            self._buckled = True
            self.buckled_time = self._t
            self._set_slack(True)
        self._calm_since = None

    def _start_snap(self):
        """The snap's onset: the first tape unlocks (theta's own unlock when the corners
        move together; the leading corner's, 'first_unlock', when they can differ)."""
        self._set_phase('SNAPPING')
        self.snap_onset_time = self._t
        self.flights = flights.FlightLog(self._t, self.gravity)
        self._event('snap_onset')

    def _event_row(self, sample):
        """A sample at a contact event, off the grid: the stream carries the exact liftoff
        and touchdown (flights.FlightLog is fed the same states the engine has); one per
        instant (a touchdown that lifts off again at once gives the touchdown's)."""
        rows = self._rows
        if not rows or rows[-1].t < sample.t:
            rows.append(sample)

    def _lift(self, rebound: bool = False):
        """The feet leave the ground at self._t (``rebound``: the impact already sent them
        up): a flight of the snap's FlightLog (a jump candidate once the tapes are buckled:
        AIRBORNE) or a hop outside the snap."""
        if not rebound:
            self._contact = False
            self._y = self.model.lift_off(self._y)
        self._calm_since = None
        log = self.flights if self._phase in SNAP_PHASES else None
        s = self.state
        if not rebound:                        # the last instant of contact: force zero
            self._event_row(replace(s, contact=True))
        if log is None:                        # not in a snap: a hop in S1, S2, RESETTING
            self._event('hop')
            return
        log.liftoff(self._t, s.z_com, s.v_com, s.ke_vertical, buckled=self._buckled,
                    payload=s)
        if self._phase in ('SNAPPING', 'AIRBORNE') and self._buckled:
            self._set_phase('AIRBORNE')
            self.liftoff = log.jump.payload
            self._event('liftoff', ke_vertical=s.ke_vertical, v_com=s.v_com)
        else:
            self._event('hop')

    def _impact(self):
        z_dot = float(self.state.z_dot)
        y, loss, rebounds = self.model.impact(self._y, self.restitution)
        self._y = y
        self._w['impact_loss'] += loss
        log = self.flights
        kind = log.touchdown(self._t) if log is not None and log.airborne else None
        landing = kind == flights.LANDING
        self._contact = not rebounds
        lifts = not self._contact or self.model.ground_force(self._y, self.mode) < 0.0
        if landing:
            self._set_phase('LANDED')
            self.liftoff = log.jump.payload
            self.touchdown = self.state
        elif self._phase == 'AIRBORNE' and not lifts:
            self._set_phase('SNAPPING')        # the ground pushes again: the snap goes on
        self._event('touchdown', z_dot=z_dot, impact_loss=loss, landing=landing)
        self._event_row(self.state)
        if landing:
            self._set_slack(False)
        if lifts:                              # back in the air at once (a bounce)
            self._lift(rebound=not self._contact)
        self._calm_since = None
