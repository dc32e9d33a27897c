"""SMA driver node: one NiTi spring (F1, F2 left or F2 right), the source of truth for its
heater and transformation fraction.

``ros2 run jumper_actuation sma_driver --ros-args -r __node:=f1`` (node /jumper/f1; also
f2_left, f2_right). The state is a ``heater.ThermalState`` (fraction xi0 at sim time t0,
heater on/off since): between switches xi follows the exact law
``niti.advance_fraction``; the force is ``niti.force`` (Eqs. 1-2).

* commands: ``/jumper/<name>/command`` (diagnostic_msgs/DiagnosticStatus, ``sync``
  protocol: heating on/off, ``t_s`` = the sim time it takes effect, commander) from the
  node named by the ``commander`` parameter (default ``/jumper/sequencer``: one owner of the
  heaters); ``/jumper/<name>/set_heating`` (std_srvs/SetBool) only with
  ``commander:=manual`` (explicit manual operation: takes effect at the driver's clock),
  otherwise refused with the reason;
* publishes ``/jumper/<name>/state`` (sensor_msgs/JointState, transient local, at every
  switch and once sim time is known after start-up, stamped t0: joint ``<name>``: position
  = extension m, velocity = rate m/s, effort = force N; joint ``<name>_fraction``:
  position = xi0, velocity = d xi/dt at t0, effort = 1 heating / 0 not; joints
  ``<name>_tau_heat``/``<name>_tau_cool``: the time constants, s),
  ``/jumper/<name>/fraction`` (std_msgs/Float64, at ``publish_rate_hz`` of sim time, for
  plots), ``/jumper/<name>/heating`` (std_msgs/String, latched) and
  ``/jumper/<name>/heartbeat`` (diagnostic_msgs/DiagnosticStatus, steady clock,
  ``heartbeat_rate_hz``: liveness for the sequencer);
* subscribes ``/jumper/<name>/extension`` (sensor_msgs/JointState from the simulator) and
  ``/jumper/sim/info`` (case 'without' = no cold force), both validated.
"""
from __future__ import annotations

import math
import sys

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool

from jumper_actuation.laws import niti
from jumper_actuation.laws.heater import ThermalState, TimeConstants
from jumper_actuation.protocol.info import info_of
from jumper_actuation.protocol.sync import DRIVERS, HeaterCommand, parsed
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import (
    DESCRIPTION_FILE,
    Param,
    ParameterError,
    declare_params,
    default_use_sim_time,
    load_node_description,
    qos_latched,
    qos_liveness,
    run_node,
    set_timer_period,
)
from jumper_description.ros.refusals import Refusals
from jumper_description.ros.shutdown import QuietShutdown

MANUAL = 'manual'
REST_PERIOD_S = 1.0          # sim s between /fraction messages at rest (the timer slows too)
REST_DXI = 1e-6              # fraction change per REST_PERIOD_S below which it is at rest

PARAMS = (
    DESCRIPTION_FILE,
    Param('publish_rate_hz', 10.0, 'sim-time rate of /jumper/<name>/fraction (plots only: '
          'the coupling uses the stamped state)', low=0.1, high=10000.0),
    Param('heartbeat_rate_hz', 2.0, 'steady-clock rate of the liveness heartbeat',
          low=0.5, high=1000.0),
    Param('initial_fraction', 0.0, 'transformation fraction at start-up', low=0.0,
          high=1.0, read_only=True),
    Param('commander', '/jumper/sequencer', "node whose /jumper/<name>/command the heater "
          "obeys; 'manual' = set_heating service only"),
)

SUMMARY = ('SMA driver of one NiTi spring (node name f1, f2_left or f2_right, namespace '
           '/jumper): command topic from the sequencer (or set_heating in manual mode), '
           'stamped thermal state, fraction, heartbeat.')


class SmaDriver(QuietShutdown, LeanEvents, Node):
    def __init__(self):
        super().__init__('f1', namespace='jumper')
        name = self.get_name()
        if name not in DRIVERS:
            raise ParameterError(f'node name must be one of {", ".join(DRIVERS)} '
                                 f'(-r __node:=NAME), got {name!r}')
        self.label = name
        default_use_sim_time(self)
        p = declare_params(self, PARAMS, self._on_param)
        desc = load_node_description(p['description_file'])
        self.spring = desc.actuation.niti
        self.tc = TimeConstants.of(self.spring)
        self.commander = p['commander']
        self.unilateral = False            # 'without' reset actuation: no cold force
        self.state = ThermalState(0.0, p['initial_fraction'], False)
        self.x = 0.0
        self.x_dot = 0.0
        self.refuse = Refusals(self.get_logger())
        self.pub_fraction = self.create_publisher(Float64, '~/fraction', 10)
        self.pub_state = self.create_publisher(JointState, '~/state', qos_latched())
        self.pub_heartbeat = self.create_publisher(DiagnosticStatus, '~/heartbeat',
                                                   qos_liveness())
        self.pub_heating = self.create_publisher(String, '~/heating', qos_latched())
        self.create_subscription(JointState, '~/extension', self._on_extension, 10)
        self.create_subscription(DiagnosticStatus, '~/command', self._on_command, 10)
        self.create_subscription(String, '/jumper/sim/info', self._on_info, qos_latched())
        self.create_service(SetBool, '~/set_heating', self._on_set_heating)
        self.period = 1.0 / p['publish_rate_hz']
        self.timer = self.create_timer(self.period, self._on_timer)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.hb_timer = self.create_timer(1.0 / p['heartbeat_rate_hz'], self._on_heartbeat,
                                          clock=self.steady)
        self.announced = False             # first state once sim time is known
        self.get_logger().info(
            f'{name}: tau heat {self.tc.heating_time_constant:g} s, cool '
            f'{self.tc.cooling_time_constant:g} s, xi0 {self.state.xi0:g}, commander '
            f'{self.commander}')

    # -------------------------------------------------------------- helpers
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def xi(self, t: float | None = None) -> float:
        t = self._now() if t is None else t
        return self.state.at(max(t, self.state.t0), self.tc)

    def _switch(self, t: float, heating: bool) -> None:
        t = max(t, self.state.t0)
        self.state = self.state.switched(t, heating, self.tc)
        self.announced = True
        self._publish_state()
        self.pub_heating.publish(String(data='on' if heating else 'off'))
        self.pub_fraction.publish(Float64(data=float(self.state.xi0)))
        self._set_timer_period(self.period)

    def _force(self, xi: float) -> float:
        if self.unilateral:
            return xi * niti.hot_force(self.spring, self.x)
        return niti.force(self.spring, self.x, xi)

    def _publish_state(self):
        s = self.state
        js = JointState()
        ns = round(s.t0 * 1e9)
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        js.header.frame_id = self.label
        n = self.label
        js.name = [n, n + '_fraction', n + '_tau_heat', n + '_tau_cool']
        js.position = [float(self.x), float(s.xi0), self.tc.heating_time_constant,
                       self.tc.cooling_time_constant]
        js.velocity = [float(self.x_dot), float(niti.fraction_rate(s.xi0, s.heating,
                                                                   self.tc)), 0.0, 0.0]
        js.effort = [float(self._force(s.xi0)), 1.0 if s.heating else 0.0, 0.0, 0.0]
        self.pub_state.publish(js)

    # -------------------------------------------------------------- callbacks
    def _on_param(self, name, value):
        if name == 'publish_rate_hz':
            self.period = 1.0 / value
            self._set_timer_period(self.period)
        elif name == 'commander':
            self.commander = str(value)
            self.get_logger().info(f'commander now {self.commander}')

    def _on_info(self, msg):
        info = info_of(msg, self.refuse)
        if info is not None:
            self.unilateral = info.case == 'without'

    def _on_extension(self, msg):
        if len(msg.position) < 1 or len(msg.velocity) < 1 or msg.header.frame_id != self.label:
            self.refuse('bad extension', 'needs position and velocity for '
                         f'frame {self.label}')
            return
        x, v = float(msg.position[0]), float(msg.velocity[0])
        if math.isfinite(x) and math.isfinite(v):
            self.x, self.x_dot = x, v

    def _on_command(self, msg):
        cmd = parsed(HeaterCommand, msg, self.refuse, 'bad command')
        if cmd is None:
            return
        if self.commander == MANUAL or cmd.commander != self.commander:
            self.refuse('not the commander', f'command from {cmd.commander!r}; this '
                         f'heater obeys {self.commander!r}')
            return
        if cmd.t < self.state.t0:
            if self._now() >= self.state.t0:
                self.refuse('command in the past', f't = {cmd.t:.9f} s before the last '
                             f'switch at {self.state.t0:.9f} s')
                return
            # sim time went back (a restarted simulator): the state goes on from the
            # command's time with the fraction it had
            self.get_logger().warning(f'sim time went back to {cmd.t:.6f} s (state at '
                                      f'{self.state.t0:.6f} s): re-based')
            self.state = ThermalState(cmd.t, self.state.xi0, self.state.heating)
        self._switch(cmd.t, cmd.heating)

    def _on_set_heating(self, request, response):
        response.success = False
        if self.commander != MANUAL:
            response.message = (f'{self.label}: set_heating refused: the heater is owned by '
                                f'{self.commander} (use its services, or set the parameter '
                                f'commander:=manual for manual operation)')
            return response
        self._switch(self._now(), bool(request.data))
        response.success = True
        response.message = (f'{self.label} heating {"on" if self.state.heating else "off"} '
                            f'(xi {self.state.xi0:.4f})')
        return response

    def _on_timer(self):
        xi, t = self.xi(), self._now()
        if xi != self._sent_xi or t - self._sent_t >= REST_PERIOD_S:
            self._sent_xi, self._sent_t = xi, t
            self.pub_fraction.publish(Float64(data=float(xi)))
        # at rest (heater off, the fraction settled) the timer itself slows to once per sim
        # second; a switch brings it back to publish_rate_hz
        resting = not self.state.heating and self.xi(t + REST_PERIOD_S) - xi > -REST_DXI
        self._set_timer_period(REST_PERIOD_S if resting else self.period)

    def _set_timer_period(self, period: float) -> None:
        set_timer_period(self.timer, period, restart=True)

    _sent_xi = None
    _sent_t = -math.inf

    def _on_heartbeat(self):
        now = self._now()
        if not self.announced and now > 0.0:
            # start-up (or restart): the state begins at the current sim time, so it is
            # never older than what the simulator holds for this heater
            self.state = ThermalState(now, self.state.xi0, False)
            self.announced = True
            self._publish_state()
        st = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.label,
                              message='heating' if self.state.heating else 'idle',
                              hardware_id=self.label)
        s = self.state
        st.values = [KeyValue(key='heating', value=str(s.heating).lower()),
                     KeyValue(key='t0_s', value=repr(s.t0)),
                     KeyValue(key='xi0', value=repr(s.xi0)),
                     KeyValue(key='commander', value=self.commander)]
        self.pub_heartbeat.publish(st)


def main(argv=None) -> int:
    return run_node('sma_driver', SUMMARY, PARAMS, SmaDriver, argv)


if __name__ == '__main__':
    sys.exit(main())
