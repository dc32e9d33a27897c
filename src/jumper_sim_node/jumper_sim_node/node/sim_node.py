"""Simulator node (/jumper/sim): the structure on sim time, the clock source of the graph.

The physics and the coupling are pure: ``jumper_sim_node.cycle.engine.make_cycle`` (the
structure model) driven by ``jumper_sim_node.cycle.runner.CycleRunner`` (deterministic
chunks, heaters' fractions by the exact law from the drivers' stamped states, taken by
``node.drivers``), and the sync protocol ``jumper_actuation.protocol.sync``
(docs/coupling.md). This node maps time, topics and services onto them.

* Chunks are computed in sim time; their ends never depend on wall time. With
  ``realtime_factor`` r > 0 a computed chunk's samples (and /clock) are revealed as wall
  time reaches them; r = 0 runs as fast as possible while something moves, and waits at
  rest with every heater off and cold (sim time stands still until a request or a heater
  switch; at rest with a heater on it runs at ``pacing.RESTING_PACE`` times real time, so
  the sequencer's timeouts run); the pacing is ``pacing.Pacing``, the samples' way out
  ``stream.Revealed``.
* At the end of a chunk in which the structure entered a new phase, after a reset, and when
  the sequencer asks for a hold, the node publishes ``/jumper/sim/sync`` and, while a
  sequencer is there (a publisher on ``/jumper/sequencer/ack``), holds sim time until the
  ack and the driver states it announces have arrived (``sync_timeout_s`` of wall time at
  most, then it goes on with a warning).
* The revealed samples go out through ``outputs.SimOutputs``: every sample on
  ``/jumper/kinematics``; joint states, extensions, ``/jumper/samples`` and markers on a
  sim-time grid taken from the samples (dense in the dynamic phases, sparse at rest),
  stamped with each sample's sim time.
* Driver states (``/jumper/<driver>/state``) are validated (frame, fields, range, the time
  constants of this node's description, a stamp not in the future of the simulation);
  what is refused is logged once per cause and never used.
* ``/jumper/sim/info`` (``announce.sim_info``: a ``SimInfo``, the protocol's one schema)
  at start-up and whenever a field changes: the snap's release and buckling, pause, stop.
* ``/clock`` is published after the data of each revealed step (every 0.5 s wall at rest),
  and at 5 Hz of wall time while paused, held, stopped or waiting (r = 0, idle).
  ``/jumper/sim/heartbeat`` (steady clock) carries liveness, paused and a stop reason (a
  model that fails to step stops the simulation: published, and the sequencer FAULTs with
  the reason).
"""
from __future__ import annotations

import math
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from jumper_actuation.laws.heater import TimeConstants
from jumper_actuation.protocol.phases import S1
from jumper_actuation.protocol.sync import DRIVERS, Ack, SyncGate, parsed
from jumper_description.design.description import design_label
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import (
    DESCRIPTION_FILE,
    Param,
    ParameterError,
    declare_params,
    load_node_description,
    qos_latched,
    qos_liveness,
    run_node,
    set_timer_period,
)
from jumper_description.ros.refusals import Refusals
from jumper_description.ros.shutdown import QuietShutdown, interruptible, stop_requested
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.runner import CycleRunner
from jumper_sim_node.models.prb.kinematics import Geometry
from jumper_sim_node.node.announce import SnapLog, sim_info
from jumper_sim_node.node.drivers import Refused, take_driver_state
from jumper_sim_node.node.outputs import SimOutputs, contact_msg, stamp_of
from jumper_sim_node.node.pacing import IDLE_FRACTION, IDLE_TICK_S, TICK_S, Pacing, Rest
from jumper_sim_node.node.stream import Revealed

BUDGET_S = 0.02                # wall s of stepping per tick before serving callbacks
HISTORY_DEPTH = 50             # phases kept for late joiners of /jumper/phase/history
#: The engine's events published on /jumper/contact (cycle_phases: 'liftoff' starts a flight
#: of the snap once the tapes are buckled, 'hop' any other, 'touchdown' ends one)
CONTACT_EVENTS = ('liftoff', 'hop', 'touchdown')
KEEPALIVE_S = 0.2              # wall period of /clock while paused, held or stopped
ACK_TOPIC = '/jumper/sequencer/ack'

PARAMS = (
    DESCRIPTION_FILE,
    Param('model', 'prb', "structure model: 'prb' (pseudo-rigid) or 'beam' (nonlinear beam), "
          'either start', choices=('prb', 'beam'), read_only=True),
    Param('start', 's1', "'s1': rest in S1, snap by heating F1; 'paper': held at the "
          'snap start angle until /jumper/sim/release', choices=('s1', 'paper'),
          read_only=True),
    Param('case', 'with', "F2 cold force during the snap: 'with' (Eq. 2) or 'without'",
          choices=('with', 'without'), read_only=True),
    Param('realtime_factor', 1.0, 'sim s per wall s (0 = as fast as possible)', low=0.0,
          high=1000.0),
    Param('publish_rate_hz', 20000.0, 'sim-time sample rate of /jumper/kinematics in the '
          'dynamic phases', low=10000.0, high=1.0e6, read_only=True),
    Param('quasistatic_rate_hz', 200.0, 'sim-time sample rate in the quasistatic phases',
          low=1.0, high=1.0e5, read_only=True),
    Param('publish_clock', True, 'publish /clock (this node is the clock source)',
          read_only=True),
    Param('viz_period_s', 0.25e-3, 'sim s between samples on the visualisation grid '
          '(joint_states, extensions, samples, markers) in SNAPPING',
          low=1.0e-6, high=1.0, read_only=True),
    Param('viz_flight_period_s', 2.0e-3, 'sim s between samples on the visualisation grid '
          'in AIRBORNE and LANDED', low=1.0e-6, high=1.0, read_only=True),
    Param('viz_rest_period_s', 0.1, 'sim s between samples on the visualisation grid at '
          'rest (only on change; unchanged again after 1 s)', low=1.0e-3, high=10.0,
          read_only=True),
    Param('marker_rate_hz', 4000.0, 'sim-time rate cap of /jumper/markers on the '
          'visualisation grid (0 = off)', low=0.0, high=1.0e6),
    Param('extension_rate_hz', 100.0, 'sim-time rate cap of /jumper/<actuator>/extension '
          'on the visualisation grid (the drivers\' input)', low=1.0, high=1.0e6),
    Param('sync_timeout_s', 5.0, 'wall s a sync point waits for the sequencer at most',
          low=0.1, high=600.0),
    Param('heartbeat_rate_hz', 2.0, 'steady-clock rate of /jumper/sim/heartbeat', low=0.5,
          high=100.0, read_only=True),
)

SUMMARY = ('Simulator of the bistable jumper (node /jumper/sim): /clock, /jumper/kinematics, '
           '/jumper/joint_states, /jumper/samples, /jumper/phase, '
           '/jumper/<actuator>/extension, /jumper/markers, /jumper/sim/info, '
           '/jumper/sim/sync, /jumper/sim/heartbeat; '
           'services reset_simulation, pause, unpause, release.')


def start_model(desc, p: dict) -> CycleRunner:
    """The cycle engine of either structure model (``make_cycle``), either start, in its
    runner; a model that cannot start: :class:`ParameterError` (one line)."""
    try:
        cycle = make_cycle(desc, model=p['model'], start=p['start'], case=p['case'],
                           sample_rate_hz=p['publish_rate_hz'],
                           quasistatic_rate_hz=p['quasistatic_rate_hz'])
    except ParameterError:
        raise
    except Exception as exc:  # noqa: BLE001 - a model that cannot start: one line
        raise ParameterError(f'cannot start model {p["model"]} for {design_label(desc)}: '
                             f'{exc}') from None
    if p['model'] == 'beam':         # the beam's deformed outline for the markers
        cycle.shape_ratio = max(1, round(p['viz_period_s'] * p['publish_rate_hz']))
    return CycleRunner(cycle, TimeConstants.of(desc.actuation.niti))


def release_refusal(start: str, cycle, stopped: str) -> str:
    """Why /jumper/sim/release is refused now ('' = it is not): only in paper mode, once,
    while the simulation steps."""
    if start != 'paper':
        return ("release refused: only in paper mode (start 'paper'); in start 's1' the "
                'snap is driven by heating F1 (/jumper/snap)')
    if cycle.phase != S1 or math.isfinite(cycle.snap_onset_time):
        return f'release refused: already released (phase {cycle.phase})'
    if stopped:
        return f'release refused: simulation stopped ({stopped})'
    return ''


def heartbeat_msg(t_pub: float, paused: bool, stopped: str, holding) -> DiagnosticStatus:
    """/jumper/sim/heartbeat: liveness (steady clock), paused, what a hold waits for, and
    why the simulation stopped ('' = it steps)."""
    st = DiagnosticStatus(level=DiagnosticStatus.ERROR if stopped else DiagnosticStatus.OK,
                          name='sim', hardware_id='sim',
                          message=stopped or ('paused' if paused else 'running'))
    st.values = [KeyValue(key='t_s', value=repr(t_pub)),
                 KeyValue(key='paused', value=str(paused).lower()),
                 KeyValue(key='holding', value='; '.join(holding)),
                 KeyValue(key='stopped', value=stopped),
                 KeyValue(key='sent_steady_s', value=repr(time.monotonic()))]
    return st


class SimNode(QuietShutdown, LeanEvents, Node):
    def __init__(self):
        super().__init__('sim', namespace='jumper')
        p = declare_params(self, PARAMS, self._on_param)
        if self.get_parameter('use_sim_time').value:
            raise ParameterError('use_sim_time must be false: the sim node is the clock source')
        self.p = p
        self.desc = load_node_description(p['description_file'])
        self.geometry = Geometry.from_description(self.desc)
        self.runner = start_model(self.desc, p)
        cycle = self.runner.cycle
        self.gate = SyncGate(f'{os.getpid()}-{time.monotonic_ns()}', p['sync_timeout_s'])
        self.pacing = Pacing(p['realtime_factor'])
        self.paused = False
        self.stopped = ''
        self.stream = Revealed(cycle.state)  # computed, revealed, published samples
        self.pending_phases = None        # phases entered in the computed chunk
        self.phase = cycle.phase
        self.snap = SnapLog()             # the snap announced in /jumper/sim/info
        self.events_seen = 0              # engine events published on /jumper/contact
        self.refuse = Refusals(self.get_logger())
        self.clock_wall = -math.inf
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._make_interfaces(p)
        self._publish_info()
        self._publish_phase()
        self._sync('start', [])
        self._publish_clock()
        self.get_logger().info(
            f'model {p["model"]}, start {p["start"]}, case {p["case"]}, realtime factor '
            f'{self.pacing.rtf:g}, {p["publish_rate_hz"]:g} Hz; description {self.desc.source}')

    def _make_interfaces(self, p):
        latched = qos_latched()
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', 10) \
            if p['publish_clock'] else None
        self.out = SimOutputs(self, self.desc, self.geometry, p['viz_period_s'],
                              p['viz_rest_period_s'], p['marker_rate_hz'],
                              p['viz_flight_period_s'],
                              shaped=self.runner.cycle.shape_ratio > 0,
                              extension_rate_hz=p['extension_rate_hz'])
        self.pub_phase = self.create_publisher(String, '/jumper/phase', latched)
        self.pub_phase_history = self.create_publisher(String, '/jumper/phase/history',
                                                       qos_latched(HISTORY_DEPTH))
        self.pub_contact = self.create_publisher(DiagnosticStatus, '/jumper/contact', 100)
        self.pub_info = self.create_publisher(String, '/jumper/sim/info', latched)
        self.pub_sync = self.create_publisher(DiagnosticStatus, '/jumper/sim/sync',
                                              qos_latched(10))
        self.pub_hb = self.create_publisher(DiagnosticStatus, '/jumper/sim/heartbeat',
                                            qos_liveness())
        for d in DRIVERS:
            self.create_subscription(JointState, f'/jumper/{d}/state',
                                     lambda m, d=d: self._on_driver_state(d, m), latched)
        self.create_subscription(DiagnosticStatus, ACK_TOPIC, self._on_ack, latched)
        self.create_service(Trigger, '/jumper/sim/reset_simulation', self._on_reset)
        self.create_service(Trigger, '/jumper/sim/pause', self._on_pause)
        self.create_service(Trigger, '/jumper/sim/unpause', self._on_unpause)
        self.create_service(Trigger, '/jumper/sim/release', self._on_release)
        self.timer = self.create_timer(TICK_S, self._on_tick, clock=self.steady)
        # liveness in its own thread: a long stepping callback cannot hold it back
        self.create_beat(1.0 / p['heartbeat_rate_hz'], self._on_heartbeat, 'sim heartbeat')

    # -------------------------------------------------------------- helpers
    def now(self) -> float:
        return self.stream.t_pub

    @property
    def offset(self) -> float:
        return self.runner.j0 / self.runner.rate

    def _publish_clock(self):
        self.clock_wall = time.monotonic()
        if self.pub_clock is not None:
            msg = ClockMsg()
            msg.clock = stamp_of(self.stream.t_pub)
            self.pub_clock.publish(msg)

    def _publish_phase(self):
        self.pub_phase.publish(String(data=self.phase))
        self.pub_phase_history.publish(String(data=self.phase))

    def _publish_contacts(self, t_until: float):
        """The engine's raw contact events (every liftoff and touchdown, the jump's and the
        hops') up to sim time ``t_until`` on /jumper/contact, in order."""
        events = self.runner.cycle.events
        while self.events_seen < len(events) and \
                events[self.events_seen]['t'] + self.offset <= t_until + 1e-12:
            e = events[self.events_seen]
            self.events_seen += 1
            if e['name'] in CONTACT_EVENTS:
                self.pub_contact.publish(contact_msg(e, self.offset))

    def _publish_info(self):
        info = sim_info(self.p, self.desc, self.pacing.rtf, self.snap, paused=self.paused,
                        stopped=self.stopped)
        self.pub_info.publish(String(data=info.to_json()))

    def _sync(self, reason: str, phases, detail: str = ''):
        self._flush()
        follower = self.count_publishers(ACK_TOPIC) > 0 and reason != 'stopped'
        s = self.gate.open(self.runner.t, reason, phases, self.runner.cycle.phase,
                           time.monotonic(), follower, detail)
        self.pub_sync.publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name='sync', message=reason, hardware_id='sim',
            values=[KeyValue(key=k, value=v) for k, v in s.values()]))

    def _stop(self, reason: str):
        self.stopped = reason
        self.get_logger().error(f'simulation stopped at t = {self.runner.t:.6f} s: {reason} '
                                '(reset_simulation to recover)')
        self._publish_info()
        self._sync('stopped', [], reason)

    # -------------------------------------------------------------- stepping
    def _resting(self) -> bool:
        """Quasistatic, no fraction moving enough to shorten a chunk, and no cooling
        threshold ahead: at r = 0 a cooling tail ran at RESTING_PACE before (the default
        design's F2 from 0.024, where its chunks reach 0.25 s, to the sequencer's 0.01:
        2.6 s of sim, 0.26 s of wall spent waiting for nothing)."""
        r = self.runner
        return (r.cycle.quasistatic and r.next_chunk_end() - r.j_abs >= r.n_max
                and not r.crossing_ahead())

    def _rest(self) -> Rest:
        """At r = 0 (pacing.Rest): idle (at rest, every heater off and cold) waits, rest
        with a heater on is paced, everything else (a cooling tail too) runs free."""
        r = self.runner
        if not self._resting():
            return Rest.MOVING
        if any(s.heating for s in r.thermal.values()):
            return Rest.PACED
        cold = all(r.fraction(d, r.t) < IDLE_FRACTION for d in r.thermal)
        return Rest.IDLE if cold else Rest.MOVING

    def _on_tick(self):
        wall = time.monotonic()
        held = self.gate.held
        if self.stopped or self.paused or not self.gate.release(wall):
            self._idle(wall)
            return
        if held is not None and wall - self.gate.since > 0.5:
            self.get_logger().warning(f'held {wall - self.gate.since:.2f} s wall at sync '
                                      f'{held.seq} ({held.reason}, t = {held.t:.6f} s)')
        if self.gate.timed_out:
            self.gate.timed_out = False
            self.get_logger().warning(f'sync point not answered within '
                                      f'{self.gate.timeout_s:g} s: going on')
        moved = False
        deadline = wall + BUDGET_S
        while time.monotonic() < deadline and self._advance(time.monotonic()):
            moved = True
            self.let_beats_run()          # the heartbeat's thread needs the GIL too
        self.pacing.keep_up(time.monotonic(), self.stream.t_pub)
        self._flush()
        self.let_beats_run()
        if moved or self.stream.t_pub > self._clock_sent or \
                time.monotonic() - self.clock_wall >= KEEPALIVE_S:   # waiting: keepalive
            self._publish_clock()
            self._clock_sent = self.stream.t_pub
        self._set_tick(self._tick_period())

    _clock_sent = -math.inf

    def _tick_period(self) -> float:
        # r = 0: a cooling tail at rest runs free (ticks at TICK_S), the rest ticks slowly
        resting = self._resting() if self.pacing.rtf > 0.0 else self._rest() is not Rest.MOVING
        return self.pacing.tick_period(
            held=self.gate.held is not None, resting=resting,
            sync_ahead=self.gate.hold_requested or self.pending_phases is not None,
            quasistatic=self.runner.cycle.quasistatic, t_model=self.runner.t,
            t_pub=self.stream.t_pub)

    def _set_tick(self, period: float):
        set_timer_period(self.timer, period, restart=False)

    def _idle(self, wall: float):
        self._set_tick(IDLE_TICK_S)
        if wall - self.clock_wall >= KEEPALIVE_S:
            self._publish_clock()

    def _advance(self, wall: float) -> bool:
        """One step of revealing or computing; False when it must wait (wall, a hold)."""
        r = self.runner
        target = self.pacing.target(wall, self.stream.t_pub, r.t, self._rest)
        out = self.stream
        if out.queue:
            out.reveal(target, self.offset)
            if out.queue:
                return False
        if out.t_pub < r.t:
            out.t_pub = min(target, r.t)
            if out.t_pub < r.t:
                return False
        if self.pending_phases is not None:
            phases, self.pending_phases = self.pending_phases, None
            self._sync('phase', phases)
            return self.gate.held is None
        if self.gate.hold_requested:
            self._sync('hold', [])
            return self.gate.held is None
        if r.t >= target:
            return False
        try:
            with interruptible():         # Ctrl-C stops a long chunk at once
                samples, phases = r.step()
        except Exception as exc:  # noqa: BLE001 - the model refuses to step: say why
            if stop_requested():          # an interrupt that surfaced as another error
                raise KeyboardInterrupt('stopped while stepping') from None
            self._stop(f'model step failed: {type(exc).__name__}: {str(exc)[:200]}')
            return False
        out.queue = samples
        self.pending_phases = phases or None
        return True

    def _flush(self):
        """Publish the outbox: one message per run of equal phase, each phase change
        between them (before /clock and before a sync: data first)."""
        for run in self.stream.take_runs():
            if run[0].phase != self.phase:
                self.phase = run[0].phase
                self._publish_phase()
            self._publish_samples(run)

    def _publish_samples(self, samples):
        cyc = self.runner.cycle
        self.snap.see(samples[0].phase, samples[-1].t, self.offset, cyc.snap_onset_time,
                      cyc.buckled_time, self._announce)
        self.out.publish(samples, self.offset, self.runner.fractions)
        self._publish_contacts(samples[-1].t + self.offset)

    def _announce(self, news: str):
        if news == 'release':
            xi1, xi2 = self.runner.fractions(self.runner.t)
            self.get_logger().info(f'snap onset at t = {self.snap.release_time:.6f} s '
                                   f'(xi_f1 {xi1:.4f}, xi_f2 {xi2:.4f})')
        self._publish_info()

    # -------------------------------------------------------------- callbacks
    def _on_param(self, name, value):
        if name == 'realtime_factor':
            self.pacing.restart(float(value))
            self._publish_info()
        elif name == 'marker_rate_hz':
            self.out.grid.marker_rate_hz = float(value)
        elif name == 'extension_rate_hz':
            self.out.grid.extension_rate_hz = float(value)

    def _on_driver_state(self, driver, msg):
        try:
            state = take_driver_state(self.runner, driver, msg)
        except Refused as exc:
            self.refuse(exc.cause, exc.detail)
            return
        self.gate.driver_state(driver, state.t0, state.heating)
        if self.gate.held is not None:
            self._on_tick()

    def _on_ack(self, msg):
        ack = parsed(Ack, msg, self.refuse, 'bad ack')
        if ack is not None:
            self.gate.on_ack(ack)
            self._on_tick()

    def _on_reset(self, _req, res):
        self._flush()
        self.runner.reset()
        self.events_seen = 0
        self.stream.restart(self.runner.cycle.state, self.runner.t)
        self.pending_phases = None
        self.stopped = ''
        self.snap.forget()
        self.pacing.restart()
        self.phase = self.runner.cycle.phase
        self._publish_phase()
        self._publish_info()
        self._sync('reset', [self.phase])
        res.success = True
        res.message = f'simulation reset at t = {self.runner.t:.6f} s (phase {self.phase})'
        return res

    def _on_pause(self, _req, res):
        res.success = not self.paused
        res.message = 'already paused' if self.paused else f'paused at {self.now():.6f} s'
        self.paused = True
        self._publish_info()
        return res

    def _on_unpause(self, _req, res):
        res.success = self.paused
        res.message = f'running from {self.now():.6f} s' if self.paused else 'not paused'
        self.paused = False
        self.pacing.restart()
        self._publish_info()
        return res

    def _on_release(self, _req, res):
        cyc = self.runner.cycle
        refusal = release_refusal(self.p['start'], cyc, self.stopped)
        if not refusal:
            cyc.release()                 # at the computed time: on the sample grid
        res.success = not refusal
        res.message = refusal or f'released at t = {self.runner.t:.6f} s'
        return res

    def _on_heartbeat(self):
        self.pub_hb.publish(heartbeat_msg(self.stream.t_pub, self.paused, self.stopped,
                                          self.gate.missing()))


def main(argv=None) -> int:
    return run_node('sim_node', SUMMARY, PARAMS, SimNode, argv)


if __name__ == '__main__':
    sys.exit(main())
