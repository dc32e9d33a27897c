"""SMA driver node: one NiTi spring (F1, F2 left or F2 right) heated on command.

``ros2 run jumper_actuation sma_driver --ros-args -r __node:=f1`` (node /jumper/f1; also
f2_left, f2_right). The transformation fraction xi evolves on sim time by the exact
first-order law ``jumper_actuation.niti.advance_fraction`` (time constants from the
description); the force is ``niti.force`` (Eqs. 1-2).

* service ``/jumper/<name>/set_heating`` (std_srvs/SetBool)
* subscribes ``/jumper/<name>/extension`` (sensor_msgs/JointState: position = x from L0 in
  m, velocity = dx/dt in m/s), published by the simulator
* publishes ``/jumper/<name>/fraction`` (std_msgs/Float64) and ``/jumper/<name>/state``
  (sensor_msgs/JointState, stamped with the sim time of the values: joint ``<name>``:
  position = extension m, velocity = rate m/s, effort = force N; joint
  ``<name>_fraction``: position = xi, velocity = d xi/dt 1/s, effort = 1 heating / 0 not)
  at ``publish_rate_hz`` of sim time and at every heating switch, and ``/jumper/<name>/heartbeat``
  (diagnostic_msgs/DiagnosticStatus) on a steady-clock timer, so a paused sim clock is not
  mistaken for a dead driver.
"""
from __future__ import annotations

import sys

from jumper_description.ros_params import (Param, ParameterError, declare_params,
                                           default_use_sim_time, load_node_description,
                                           qos_latched, run_node)

from . import niti

NAMES = ('f1', 'f2_left', 'f2_right')

PARAMS = (
    Param('description_file', '', 'partial or full description YAML (\'\' = default)',
          read_only=True),
    Param('publish_rate_hz', 400.0, 'sim-time rate of fraction and state', low=1.0,
          high=10000.0),
    Param('heartbeat_rate_hz', 10.0, 'steady-clock rate of the liveness heartbeat',
          low=1.0, high=1000.0),
    Param('initial_fraction', 0.0, 'transformation fraction at start-up', low=0.0,
          high=1.0),
)

SUMMARY = ('SMA driver of one NiTi spring (node name f1, f2_left or f2_right, namespace '
           '/jumper): set_heating service, fraction/state/heartbeat topics.')


def make_node():
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, String
    from std_srvs.srv import SetBool

    class SmaDriver(Node):
        def __init__(self):
            super().__init__('f1', namespace='jumper')
            name = self.get_name()
            if name not in NAMES:
                raise ParameterError(f'node name must be one of {", ".join(NAMES)} '
                                     f'(-r __node:=NAME), got {name!r}')
            self.label = name
            default_use_sim_time(self)
            p = declare_params(self, PARAMS, self._on_param)
            desc = load_node_description(p['description_file'])
            self.spring = desc.actuation.niti
            self.unilateral = False       # 'without' reset actuation: no cold force
            self.xi = p['initial_fraction']
            self.heating = False
            self.x = 0.0
            self.x_dot = 0.0
            self.last_t = None
            self.pub_fraction = self.create_publisher(Float64, '~/fraction', 10)
            self.pub_state = self.create_publisher(JointState, '~/state', 10)
            self.pub_heartbeat = self.create_publisher(DiagnosticStatus, '~/heartbeat', 10)
            self.pub_heating = self.create_publisher(String, '~/heating', qos_latched())
            self.create_subscription(JointState, '~/extension', self._on_extension, 10)
            self.create_subscription(String, '/jumper/sim/info', self._on_info, qos_latched())
            self.create_service(SetBool, '~/set_heating', self._on_set_heating)
            self.timer = self.create_timer(1.0 / p['publish_rate_hz'], self._on_timer)
            self.steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.hb_timer = self.create_timer(1.0 / p['heartbeat_rate_hz'], self._on_heartbeat,
                                              clock=self.steady)
            self.msgs = dict(DiagnosticStatus=DiagnosticStatus, KeyValue=KeyValue,
                             JointState=JointState, Float64=Float64, String=String)
            self._publish_heating()
            self.get_logger().info(
                f'{name}: tau heat {self.spring.heating_time_constant:g} s, cool '
                f'{self.spring.cooling_time_constant:g} s, xi0 {self.xi:g}')

        # -------------------------------------------------------------- time
        def _now(self) -> float:
            return self.get_clock().now().nanoseconds * 1e-9

        def _advance(self) -> float:
            t = self._now()
            if self.last_t is None or t < self.last_t:     # first call or clock reset
                self.last_t = t
            dt = t - self.last_t
            if dt > 0.0:
                self.xi = niti.advance_fraction(self.xi, self.heating, dt, self.spring)
                self.last_t = t
            return t

        # -------------------------------------------------------------- callbacks
        def _on_param(self, name, value):
            if name == 'publish_rate_hz':
                self.timer.cancel()
                self.timer = self.create_timer(1.0 / value, self._on_timer)

        def _on_info(self, msg):
            import json
            try:
                self.unilateral = json.loads(msg.data).get('case') == 'without'
            except (ValueError, AttributeError):
                pass

        def _on_extension(self, msg):
            if msg.position:
                self.x = float(msg.position[0])
            if msg.velocity:
                self.x_dot = float(msg.velocity[0])

        def _on_set_heating(self, request, response):
            self._advance()
            self.heating = bool(request.data)
            self._publish_heating()
            self._publish()
            response.success = True
            response.message = (f'{self.label} heating {"on" if self.heating else "off"} '
                                f'(xi {self.xi:.4f})')
            return response

        def _force(self) -> float:
            if self.unilateral:
                return self.xi * niti.hot_force(self.spring, self.x)
            return niti.force(self.spring, self.x, self.xi)

        def _publish(self):
            stamp = self.get_clock().now().to_msg()
            self.pub_fraction.publish(self.msgs['Float64'](data=float(self.xi)))
            js = self.msgs['JointState']()
            js.header.stamp = stamp
            js.header.frame_id = self.label
            js.name = [self.label, self.label + '_fraction']
            js.position = [float(self.x), float(self.xi)]
            js.velocity = [float(self.x_dot),
                           float(niti.fraction_rate(self.xi, self.heating, self.spring))]
            js.effort = [float(self._force()), 1.0 if self.heating else 0.0]
            self.pub_state.publish(js)

        def _publish_heating(self):
            self.pub_heating.publish(self.msgs['String'](
                data='on' if self.heating else 'off'))

        def _on_timer(self):
            self._advance()
            self._publish()

        def _on_heartbeat(self):
            kv = self.msgs['KeyValue']
            st = self.msgs['DiagnosticStatus'](
                level=DiagnosticStatus.OK, name=self.label,
                message='heating' if self.heating else 'idle', hardware_id=self.label)
            st.values = [kv(key='heating', value=str(self.heating).lower()),
                         kv(key='fraction', value=repr(float(self.xi))),
                         kv(key='sim_time_s', value=repr(self._now()))]
            self.pub_heartbeat.publish(st)

    return SmaDriver()


def main(argv=None) -> int:
    return run_node('sma_driver', SUMMARY, PARAMS, make_node, argv)


if __name__ == '__main__':
    sys.exit(main())
