"""Sequencer node (/jumper/sequencer): runs the snap/reset cycle through the SMA drivers.

The logic is the pure state machine :class:`jumper_actuation.sequencing.sequencer.Sequencer`; the
coupling is the sync protocol of :mod:`jumper_actuation.protocol.sync` (docs/coupling.md): the
sequencer decides at the sim time of the events it reacts to.

* ``/jumper/sim/sync`` (from the simulator, which holds sim time until answered): the phases
  entered, resets, a stop; every command decided there is stamped with the sync's sim time
  and sent on ``/jumper/<driver>/command``; ``/jumper/sequencer/ack`` answers it (and lists
  the heater states the simulator must see before it goes on);
* services ``/jumper/snap``, ``/jumper/reset``, ``/jumper/sequencer/clear_fault``,
  ``/jumper/sequencer/abort`` (std_srvs/Trigger) answer at once; an accepted snap/reset
  asks the simulator for a hold (``hold`` in the ack) and its commands take effect at that
  hold's sim time; abort and FAULT switch the heaters off at once;
* publishes ``/jumper/sequencer/state`` (std_msgs/String) and ``/jumper/sequencer/status``
  (diagnostic_msgs/DiagnosticStatus: name = state, message = reason), transient local,
  depth 1: a late joiner (``ros2 topic echo --once``) reads the current state; every
  transition in order also goes to ``/jumper/sequencer/history`` (DiagnosticStatus: name =
  state, message = reason, values ``seq`` and ``from``; transient local, the last 50);
* liveness: the drivers' ``/jumper/<driver>/heartbeat`` and ``/jumper/sim/heartbeat``
  (steady clock): silent for ``stall_warning_s`` is a logged stall, for
  ``driver_timeout_s``/``sim_timeout_s`` a FAULT; fractions from the drivers' stamped
  ``/jumper/<driver>/state`` by the exact law;
* in paper mode the snap calls ``/jumper/sim/release`` (Trigger) with ``call_async`` and a
  timeout (``call_timeout_s``); a failure or a timeout is a FAULT.
"""
from __future__ import annotations

import math
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from jumper_actuation.laws.heater import ThermalState, thermal_of
from jumper_actuation.protocol.info import info_of
from jumper_actuation.protocol.sync import (
    DRIVERS,
    Ack,
    HeaterCommand,
    Sync,
    key_values,
    parsed,
)
from jumper_actuation.sequencing.sequencer import (
    FAULT,
    Command,
    Sequencer,
    SequencerConfig,
)
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import (
    Param,
    declare_params,
    default_use_sim_time,
    qos_latched,
    qos_liveness,
    run_node,
)
from jumper_description.ros.refusals import Refusals
from jumper_description.ros.shutdown import QuietShutdown

PARAMS = (
    Param('mode', 'auto', "snap by heating F1 ('s1') or by releasing the held structure "
          "('paper'); 'auto' follows /jumper/sim/info start", choices=('auto', 's1', 'paper')),
    Param('snap_timeout_s', 10.0, 'sim s from snap to phase S2 before FAULT', low=0.01,
          high=3600.0),
    Param('reset_timeout_s', 60.0, 'sim s from reset to phase S1 before FAULT', low=0.01,
          high=3600.0),
    Param('cool_timeout_s', 120.0, 'sim s for a spring to cool below cool_fraction',
          low=0.01, high=3600.0),
    Param('cool_fraction', 0.05, 'fraction below which a spring counts as cold', low=0.0,
          high=1.0),
    Param('driver_timeout_s', 1.5, 'wall s without a driver heartbeat before FAULT',
          low=0.05, high=60.0),
    Param('sim_timeout_s', 1.5, 'wall s without a simulator heartbeat before FAULT',
          low=0.05, high=60.0),
    Param('stall_warning_s', 0.6, 'wall s without a heartbeat before a stall warning',
          low=0.01, high=60.0),
    Param('call_timeout_s', 2.0, 'wall s for a service call to the sim', low=0.01,
          high=60.0),
    Param('tick_rate_hz', 5.0, 'steady-clock rate of the timeout checks', low=1.0,
          high=1000.0, read_only=True),
)

SUMMARY = ('Snap/reset sequencer of the jumper (node /jumper/sequencer): /jumper/snap, '
           '/jumper/reset, /jumper/sequencer/clear_fault, /jumper/sequencer/abort; state on '
           '/jumper/sequencer/state.')

NAME = '/jumper/sequencer'
HISTORY_DEPTH = 50            # transitions kept for late joiners of /jumper/sequencer/history


class SequencerNode(QuietShutdown, LeanEvents, Node):
    def __init__(self):
        super().__init__('sequencer', namespace='jumper')
        default_use_sim_time(self)
        p = declare_params(self, PARAMS, self._on_param)
        self.mode_param = p['mode']
        self.call_timeout = p['call_timeout_s']
        self.seq = Sequencer(SequencerConfig(
            mode='s1' if p['mode'] == 'auto' else p['mode'],
            snap_timeout_s=p['snap_timeout_s'], reset_timeout_s=p['reset_timeout_s'],
            cool_timeout_s=p['cool_timeout_s'], cool_fraction=p['cool_fraction'],
            driver_timeout_s=p['driver_timeout_s'], sim_timeout_s=p['sim_timeout_s'],
            stall_warning_s=p['stall_warning_s'], require_sim=True))
        self.info_known = p['mode'] != 'auto'
        self.session = ''
        self.synced = 0                         # last sync seq processed (this session)
        self.sync_t = 0.0
        self.hold_id = ''                       # latest hold request ('' = none)
        self.holds = 0
        self.deferred: list = []                # commands awaiting the next hold
        self.expect: dict = {}
        self.pending = []                       # [future, deadline, sync, epoch]
        self.thermal: dict = {}                 # driver -> (ThermalState, TimeConstants)
        self.refuse = Refusals(self.get_logger())
        self.warned_stall = set()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        latched = qos_latched()
        self.pub_state = self.create_publisher(String, '/jumper/sequencer/state', latched)
        self.pub_status = self.create_publisher(DiagnosticStatus, '/jumper/sequencer/status',
                                                latched)
        self.pub_history = self.create_publisher(DiagnosticStatus, '/jumper/sequencer/history',
                                                 qos_latched(HISTORY_DEPTH))
        self.pub_ack = self.create_publisher(DiagnosticStatus, '/jumper/sequencer/ack',
                                             latched)
        self.pub_cmd = {d: self.create_publisher(DiagnosticStatus, f'/jumper/{d}/command', 10)
                        for d in DRIVERS}
        self.release = self.create_client(Trigger, '/jumper/sim/release')
        for d in DRIVERS:
            self.create_subscription(DiagnosticStatus, f'/jumper/{d}/heartbeat',
                                     lambda m, d=d: self.seq.heartbeat(d, self._wall()),
                                     qos_liveness())
            self.create_subscription(JointState, f'/jumper/{d}/state',
                                     lambda m, d=d: self._on_driver_state(d, m), latched)
        self.create_subscription(DiagnosticStatus, '/jumper/sim/sync', self._on_sync,
                                 qos_latched(10))
        self.create_subscription(DiagnosticStatus, '/jumper/sim/heartbeat',
                                 self._on_sim_heartbeat, qos_liveness())
        self.create_subscription(String, '/jumper/sim/info', self._on_info, latched)
        self.create_service(Trigger, '/jumper/snap', self._srv(self.seq.request_snap, True))
        self.create_service(Trigger, '/jumper/reset', self._srv(self.seq.request_reset, True))
        self.create_service(Trigger, '/jumper/sequencer/clear_fault',
                            self._srv(self.seq.clear_fault, False))
        self.create_service(Trigger, '/jumper/sequencer/abort', self._srv(self.seq.abort,
                                                                          False))
        self.tick_period = 1.0 / p['tick_rate_hz']
        self.last_tick = self._wall()
        self.create_timer(self.tick_period, self._on_tick, clock=self.steady)
        self._published = -1
        self._transitions = 0                   # transitions published on the history
        self._last_state = ''
        self._publish_state()

    # -------------------------------------------------------------- helpers
    def _wall(self) -> float:
        return time.monotonic()

    def _sim(self) -> float:
        return max(self.get_clock().now().nanoseconds * 1e-9, self.sync_t)

    def _fraction(self, d: str, t: float) -> float | None:
        got = self.thermal.get(d)
        if got is None or got[0].t0 > t:
            return None
        return got[0].at(t, got[1])

    def _command(self, cmd: Command, t: float) -> None:
        """A heater command stamped t (never before the driver's last switch)."""
        got = self.thermal.get(cmd.target)
        if got is not None:
            t = max(t, got[0].t0)
        hc = HeaterCommand(bool(cmd.value), float(t), NAME)
        self.pub_cmd[cmd.target].publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=cmd.target, message='set_heating',
            hardware_id=cmd.target,
            values=[KeyValue(key=k, value=v) for k, v in hc.values()]))
        self.expect[cmd.target] = bool(cmd.value)

    def _run(self, commands, t: float | None = None, sync: Sync | None = None) -> None:
        """Execute commands at sim time t (default: now); a release is acked when done."""
        t = self._sim() if t is None else t
        for cmd in commands:
            if cmd.kind == 'set_heating':
                self._command(cmd, t)
            else:
                self._call_release(sync)
        if self.seq.state == FAULT:
            self.deferred = []
        self._publish_state()

    def _call_release(self, sync: Sync | None) -> None:
        epoch = self.seq.epoch
        if not self.release.service_is_ready():
            self._run(self.seq.call_result(Command('release'), False,
                                           'service /jumper/sim/release not available',
                                           None, epoch))
            return
        future = self.release.call_async(Trigger.Request())
        entry = [future, self._wall() + self.call_timeout, sync, epoch]
        self.pending.append(entry)
        future.add_done_callback(self._quiet(lambda f, e=entry: self._on_release_done(e)))

    def _on_release_done(self, entry):
        if entry not in self.pending:
            return                                   # timed out already
        self.pending.remove(entry)
        future, _, sync, epoch = entry
        try:
            res = future.result()
            ok, why = bool(res.success), res.message
        except Exception as exc:  # noqa: BLE001 - reported as a failed call
            ok, why = False, str(exc)
        self._run(self.seq.call_result(Command('release'), ok, why, None, epoch))
        self._ack(sync)

    def _ack(self, sync: Sync | None) -> None:
        if sync is None or self.pending:
            return
        ack = Ack(self.session, self.synced, self.hold_id, dict(self.expect))
        self.pub_ack.publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name='ack', message=f'sync {self.synced}',
            hardware_id='sequencer',
            values=[KeyValue(key=k, value=v) for k, v in ack.values()]))

    def _request_hold(self) -> None:
        self.holds += 1
        self.hold_id = f'{os.getpid()}-{self.holds}'
        self._ack(Sync(self.session or '-', self.synced, self.sync_t, 'hold', (), ''))

    def _publish_state(self):
        """Publish every transition since the last call, in order."""
        history = self.seq.history
        entries = history[self._published:]
        if self._published < 0:                  # start-up: the initial state
            entries = [(self.seq.state, self.seq.reason)] + list(history)
        for state, reason in entries:
            level = DiagnosticStatus.ERROR if state == FAULT else DiagnosticStatus.OK
            self.pub_state.publish(String(data=state))
            self.pub_status.publish(DiagnosticStatus(level=level, name=state, message=reason,
                                                     hardware_id='sequencer'))
            self._transitions += 1
            self.pub_history.publish(DiagnosticStatus(
                level=level, name=state, message=reason, hardware_id='sequencer',
                values=[KeyValue(key='seq', value=str(self._transitions)),
                        KeyValue(key='from', value=self._last_state)]))
            self._last_state = state
            if state == FAULT:
                self.get_logger().error(f'{state}: {reason}')
            else:
                self.get_logger().info(f'{state}: {reason}')
        self._published = len(history)

    def _srv(self, request_fn, deferred: bool):
        def handler(_request, response):
            self.seq.now = max(self.seq.now, self._sim())
            answer = request_fn()
            response.success = bool(answer.accepted)
            response.message = answer.reason
            if answer.accepted and deferred:
                self.deferred = list(answer.commands)
                self._request_hold()
                self._publish_state()
            else:
                if answer.accepted:
                    self.deferred = []
                self._run(answer.commands)
            return response
        return handler

    # -------------------------------------------------------------- callbacks
    def _on_param(self, name, value):
        cfg = self.seq.config
        if name == 'call_timeout_s':
            self.call_timeout = value
        elif name == 'mode':
            self.mode_param = value
            if value != 'auto':
                cfg.mode = value
        elif name in ('snap_timeout_s', 'reset_timeout_s', 'cool_timeout_s', 'cool_fraction',
                      'driver_timeout_s', 'sim_timeout_s', 'stall_warning_s'):
            setattr(cfg, name, value)

    def _on_driver_state(self, driver, msg):
        try:
            state, tc = thermal_of(msg, driver)
        except ValueError as exc:
            self.refuse(f'bad {driver} state', str(exc))
            return
        if state.t0 > self._sim() + 1e-6:
            self.refuse(f'future {driver} state', f'stamp {state.t0:.6f} s is ahead of '
                         f'sim time {self._sim():.6f} s')
            return
        self.thermal[driver] = (state, tc)
        self.seq.heartbeat(driver, self._wall(), state.at(max(state.t0, self._sim()), tc))

    def _on_sim_heartbeat(self, msg):
        v = key_values(msg)
        stopped = v.get('stopped', '')
        self._run(self.seq.simulator(self._wall(), str(stopped)[:300]))

    def _on_info(self, msg):
        info = info_of(msg, self.refuse)
        if info is None:
            return
        self.info_known = True
        if self.mode_param == 'auto':
            self.seq.config.mode = info.start

    def _on_sync(self, msg):
        sync = parsed(Sync, msg, self.refuse, 'bad sync')
        if sync is None:
            return
        if sync.session != self.session:
            self.session, self.synced, self.sync_t = sync.session, 0, sync.t
            # a restarted simulator: its time may lie before the heaters' last switches
            self.thermal = {d: (ThermalState(min(s.t0, sync.t), s.xi0, s.heating), tc)
                            for d, (s, tc) in self.thermal.items()}
        if sync.seq <= self.synced:
            return
        self.synced, self.sync_t = sync.seq, sync.t
        self.seq.now = max(self.seq.now, sync.t)
        self.expect = {}
        cmds = list(self._sync_events(sync))
        for d in DRIVERS:
            xi = self._fraction(d, sync.t)
            if xi is not None:
                cmds += self.seq.fraction(d, xi)
        if sync.hold and self.deferred and self.seq.state != FAULT:
            cmds += self.deferred
            self.deferred = []
        self._run(cmds, sync.t, sync)
        self._ack(sync)

    def _sync_events(self, sync: Sync):
        if sync.reason == 'reset':
            return self.seq.sim_reset(sync.phase)
        if sync.reason == 'stopped':
            return self.seq.simulator(self._wall(), sync.detail or 'refuses to step')
        cmds = []
        for ph in sync.phases or (sync.phase,):
            cmds += self.seq.set_phase(ph)
        return cmds

    def _on_tick(self):
        wall = self._wall()
        for entry in list(self.pending):
            future, deadline, sync, epoch = entry
            if wall > deadline and not future.done():
                self.pending.remove(entry)
                future.cancel()
                self._run(self.seq.call_result(Command('release'), False,
                                               f'timed out after {self.call_timeout:g} s',
                                               None, epoch))
                self._ack(sync)
        now = self._sim()
        gap, self.last_tick = wall - self.last_tick, wall
        if gap > 3.0 * self.tick_period:
            # this node itself was not scheduled: the heartbeats may still sit in its queue
            # (timers are served first), so silence is judged from the next tick on
            self.get_logger().warning(f'sequencer itself stalled {gap:.2f} s wall')
            wall = self.seq.wall
        cmds = list(self.seq.tick(now, wall))
        for d in DRIVERS:
            xi = self._fraction(d, now)
            if xi is not None and math.isfinite(xi):
                cmds += self.seq.fraction(d, xi)
        self._run(cmds, now)
        stalled = set(self.seq.stalled(wall))
        for who in stalled - self.warned_stall:
            self.get_logger().warning(f'{who} silent for over {self.seq.config.stall_warning_s:g}'
                                      ' s (stalled?)')
        self.warned_stall = stalled


def main(argv=None) -> int:
    return run_node('sequencer', SUMMARY, PARAMS, SequencerNode, argv)


if __name__ == '__main__':
    sys.exit(main())
