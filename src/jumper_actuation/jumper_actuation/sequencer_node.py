"""Sequencer node (/jumper/sequencer): runs the snap/reset cycle through the SMA drivers.

The logic is the pure state machine :class:`jumper_actuation.sequencer.Sequencer`; this node
only maps topics, services and timers onto it.

* services ``/jumper/snap``, ``/jumper/reset``, ``/jumper/sequencer/clear_fault``
  (std_srvs/Trigger) answer at once: accepted, or refused with the reason;
* publishes ``/jumper/sequencer/state`` (std_msgs/String, state name, transient local) and
  ``/jumper/sequencer/status`` (diagnostic_msgs/DiagnosticStatus: name = state, message =
  reason, transient local);
* reads ``/jumper/phase`` and ``/jumper/sim/info`` (transient local), the drivers'
  ``/jumper/<name>/heartbeat`` (steady-clock liveness) and ``/jumper/<name>/fraction``;
* commands ``/jumper/<name>/set_heating`` (SetBool) and, in paper mode,
  ``/jumper/sim/release`` (Trigger), always with ``call_async`` and a timeout
  (``call_timeout_s``); a failure or a timeout is a FAULT.
"""
from __future__ import annotations

import json
import sys
import time

from jumper_description.ros_params import (Param, declare_params, default_use_sim_time,
                                           qos_latched, run_node)

from .sequencer import DRIVERS, Command, Sequencer, SequencerConfig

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
    Param('driver_timeout_s', 0.5, 'wall s without a driver heartbeat before FAULT',
          low=0.05, high=60.0),
    Param('call_timeout_s', 2.0, 'wall s for a service call to a driver or the sim',
          low=0.01, high=60.0),
    Param('tick_rate_hz', 20.0, 'steady-clock rate of the timeout checks', low=1.0,
          high=1000.0, read_only=True),
)

SUMMARY = ('Snap/reset sequencer of the jumper (node /jumper/sequencer): /jumper/snap, '
           '/jumper/reset, /jumper/sequencer/clear_fault; state on /jumper/sequencer/state.')


def make_node():
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from std_msgs.msg import Float64, String
    from std_srvs.srv import SetBool, Trigger

    class SequencerNode(Node):
        def __init__(self):
            super().__init__('sequencer', namespace='jumper')
            default_use_sim_time(self)
            p = declare_params(self, PARAMS, self._on_param)
            self.mode_param = p['mode']
            cfg = SequencerConfig(
                mode='s1' if p['mode'] == 'auto' else p['mode'],
                snap_timeout_s=p['snap_timeout_s'], reset_timeout_s=p['reset_timeout_s'],
                cool_timeout_s=p['cool_timeout_s'], cool_fraction=p['cool_fraction'],
                driver_timeout_s=p['driver_timeout_s'])
            self.call_timeout = p['call_timeout_s']
            self.seq = Sequencer(cfg)
            self.info = None if p['mode'] == 'auto' else {}
            self.pending_phase = None
            self.pending = []                      # (future, command, deadline)
            self.steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.msgs = dict(String=String, DiagnosticStatus=DiagnosticStatus,
                             SetBool=SetBool, Trigger=Trigger)
            latched = qos_latched()
            self.pub_state = self.create_publisher(String, '/jumper/sequencer/state',
                                                   qos_latched(20))
            self.pub_status = self.create_publisher(DiagnosticStatus,
                                                    '/jumper/sequencer/status', qos_latched(20))
            self.heat = {d: self.create_client(SetBool, f'/jumper/{d}/set_heating')
                         for d in DRIVERS}
            self.release = self.create_client(Trigger, '/jumper/sim/release')
            for d in DRIVERS:
                self.create_subscription(DiagnosticStatus, f'/jumper/{d}/heartbeat',
                                         lambda m, d=d: self._on_heartbeat(d, m), 10)
                self.create_subscription(Float64, f'/jumper/{d}/fraction',
                                         lambda m, d=d: self._on_fraction(d, m), 10)
            self.create_subscription(String, '/jumper/phase', self._on_phase, latched)
            self.create_subscription(String, '/jumper/sim/info', self._on_info, latched)
            self.create_service(Trigger, '/jumper/snap', self._srv(self.seq.request_snap))
            self.create_service(Trigger, '/jumper/reset', self._srv(self.seq.request_reset))
            self.create_service(Trigger, '/jumper/sequencer/clear_fault',
                                self._srv(self.seq.clear_fault))
            self.create_timer(1.0 / p['tick_rate_hz'], self._on_tick, clock=self.steady)
            self._published = -1
            self._publish_state()

        # -------------------------------------------------------------- helpers
        def _wall(self) -> float:
            return time.monotonic()

        def _sim(self) -> float:
            return self.get_clock().now().nanoseconds * 1e-9

        def _run(self, commands):
            for cmd in commands:
                self._execute(cmd)
            self._publish_state()

        def _execute(self, cmd: Command):
            if cmd.kind == 'set_heating':
                client = self.heat[cmd.target]
                req = self.msgs['SetBool'].Request(data=bool(cmd.value))
            else:
                client = self.release
                req = self.msgs['Trigger'].Request()
            issued_in = (self.seq.state, self.seq.epoch)
            if not client.service_is_ready():
                self._run(self.seq.call_result(cmd, False, f'service {client.srv_name} '
                                                           'not available', *issued_in))
                return
            future = client.call_async(req)
            entry = [future, cmd, self._wall() + self.call_timeout, issued_in]
            self.pending.append(entry)
            future.add_done_callback(lambda f, e=entry: self._on_done(e))

        def _on_done(self, entry):
            if entry not in self.pending:
                return                             # already timed out
            self.pending.remove(entry)
            future, cmd, _, issued_in = entry
            try:
                res = future.result()
            except Exception as exc:  # noqa: BLE001 - reported as a failed call
                self._run(self.seq.call_result(cmd, False, str(exc), *issued_in))
                return
            ok = bool(getattr(res, 'success', False))
            self._run(self.seq.call_result(cmd, ok, getattr(res, 'message', ''), *issued_in))

        def _publish_state(self):
            """Publish every transition since the last call, in order."""
            history = self.seq.history
            entries = history[self._published:]
            if self._published < 0:           # start-up: the initial state
                entries = [(self.seq.state, self.seq.reason)] + list(history)
            for state, reason in entries:
                self.pub_state.publish(self.msgs['String'](data=state))
                st = self.msgs['DiagnosticStatus'](
                    level=(DiagnosticStatus.ERROR if state == 'FAULT'
                           else DiagnosticStatus.OK),
                    name=state, message=reason, hardware_id='sequencer')
                self.pub_status.publish(st)
                if state == 'FAULT':
                    self.get_logger().error(f'{state}: {reason}')
                else:
                    self.get_logger().info(f'{state}: {reason}')
            self._published = len(history)

        def _srv(self, request_fn):
            def handler(_request, response):
                self.seq.now = max(self.seq.now, self._sim())
                answer = request_fn()
                response.success = bool(answer.accepted)
                response.message = answer.reason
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
                elif self.info:
                    cfg.mode = self.info.get('start', 's1')
            elif hasattr(cfg, name):
                setattr(cfg, name, value)

        def _on_heartbeat(self, driver, msg):
            frac = None
            for kv in msg.values:
                if kv.key == 'fraction':
                    try:
                        frac = float(kv.value)
                    except ValueError:
                        pass
            self.seq.heartbeat(driver, self._wall(), frac)

        def _on_fraction(self, driver, msg):
            self._run(self.seq.fraction(driver, msg.data))

        def _on_info(self, msg):
            try:
                self.info = json.loads(msg.data)
            except ValueError:
                self.info = {}
            if self.mode_param == 'auto':
                self.seq.config.mode = 'paper' if self.info.get('start') == 'paper' else 's1'
            if self.pending_phase is not None:
                phase, self.pending_phase = self.pending_phase, None
                self._run(self.seq.set_phase(phase))

        def _on_phase(self, msg):
            if self.info is None:                 # mode not known yet
                self.pending_phase = msg.data
                return
            self.seq.now = max(self.seq.now, self._sim())
            self._run(self.seq.set_phase(msg.data))

        def _on_tick(self):
            wall = self._wall()
            for entry in list(self.pending):
                future, cmd, deadline, issued_in = entry
                if wall > deadline and not future.done():
                    self.pending.remove(entry)
                    future.cancel()
                    self._run(self.seq.call_result(
                        cmd, False, f'timed out after {self.call_timeout:g} s', *issued_in))
            self._run(self.seq.tick(self._sim(), wall))

    return SequencerNode()


def main(argv=None) -> int:
    return run_node('sequencer', SUMMARY, PARAMS, make_node, argv)


if __name__ == '__main__':
    sys.exit(main())
