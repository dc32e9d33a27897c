"""Live analysis node (/jumper/analysis): contact force and jump metrics from the stream.

Everything is computed by ``jumper_analysis.metrics.jump`` (the functions the report and the
offline bag analysis use): ``contact_force_momentum`` / ``contact_force_eq15`` on each
message's rows (rebuilt as a ``Trajectory``), and ``JumpDetector`` fed the rows in order,
which gives the same ``SnapJump`` as ``snap_jump`` (analyze_bag) on the same rows: the jump
of ``jumper_sim_node.cycle.flights``, the snap's flight with the highest centre-of-mass apex,
known at its landing.

* subscribes ``/jumper/kinematics`` (std_msgs/Float64MultiArray, rows of
  ``trajectory.STREAM_FIELDS``; reliable, deep history) and ``/jumper/sim/info`` (the
  release time of each snap, model, case);
* publishes ``/jumper/contact_force`` (geometry_msgs/WrenchStamped, force.z = ground force
  per foot by the vertical momentum balance, N) and ``/jumper/contact_force_eq15`` (same
  type, Eq. 15 with its sign), at most ``force_rate_hz`` of sim time (every sample of a
  slower stream); an unchanged force (a structure at rest) is repeated once per sim second;
* at each snap's landing ``/jumper/jump`` (diagnostic_msgs/DiagnosticStatus, transient
  local, depth 1) with KeyValues liftoff_time_s, transition_time_s, vertical_ke_j,
  jump_height_eq17_m, jump_height_com_m, peak_contact_force_n, model (values as ``repr``
  so they round-trip), the flight (landing_time_s, flight_time_s, com_rise_m), the snap's
  precursor flights (count, air time, largest rise), warning, plus case, release_time_s,
  snap (the simulator's snap count: tells a new result from the last), stamp_s (the sim
  time of the landing, when the result became known) and the grid samples received during
  the snap against the count the publish rate implies. A warning (Eq. 17 height and the
  measured COM rise of the flight more than a factor 2 apart) sets level WARN and is
  logged.

Masses, gravity and the Eq. 15 factor come from the node's own ``description_file`` (it
must describe the same design as the simulator's; a mismatch is logged).
"""
from __future__ import annotations

import math
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, String

from jumper_actuation.protocol.info import SimInfo, info_of
from jumper_analysis.metrics.jump import (
    JumpDetector,
    contact_force_eq15,
    contact_force_momentum,
)
from jumper_analysis.nodes.row_ring import RowRing
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import (
    DESCRIPTION_FILE,
    Param,
    declare_params,
    default_use_sim_time,
    load_node_description,
    qos_latched,
    qos_stream,
    run_node,
)
from jumper_description.ros.refusals import Refusals
from jumper_description.ros.shutdown import QuietShutdown
from jumper_sim_node.models.trajectory import STREAM_FIELDS, Trajectory

REPEAT_S = 1.0     # sim s between repeats of an unchanged contact force

JUMP_KEYS = ('liftoff_time_s', 'transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m',
             'jump_height_com_m', 'peak_contact_force_n', 'model')

PARAMS = (
    DESCRIPTION_FILE,
    Param('force_rate_hz', 2000.0, 'sim-time rate of the contact force topics (every '
          'sample when the stream is slower)', low=1.0, high=1.0e6),
    Param('buffer_samples', 400000, 'rows kept to analyse a snap whose release time '
          'arrives after its samples (memory: 96 bytes a row)', low=1000, high=10000000,
          read_only=True),
)

SUMMARY = ('Live jump analysis (node /jumper/analysis): /jumper/contact_force, '
           '/jumper/contact_force_eq15 and /jumper/jump from /jumper/kinematics.')


def result_values(result, extra: dict) -> list:
    """(key, value text) pairs of a JumpResult and ``extra``, each key once (an extra
    replaces the result's value of the same key, e.g. 'case'): floats as repr (they
    round-trip)."""
    d = result.as_dict()
    merged = {k: d[k] for k in JUMP_KEYS + tuple(k for k in d if k not in JUMP_KEYS)}
    merged.update(extra)
    return [(k, repr(float(v)) if isinstance(v, float) else str(v)) for k, v in merged.items()]


class AnalysisNode(QuietShutdown, LeanEvents, Node):
    def __init__(self):
        super().__init__('analysis', namespace='jumper')
        default_use_sim_time(self)
        p = declare_params(self, PARAMS, self._on_param)
        self.desc = load_node_description(p['description_file'])
        d = self.desc
        self.total_mass = d.masses.total
        self.corner_mass = d.masses.lumped
        self.gravity = d.environment.gravity
        self.eq15 = d.eq15_factor
        self.force_period = 1.0 / p['force_rate_hz']
        self.next_force_t = -math.inf
        self.force_key = None
        self.force_t = -math.inf
        self.buffer = RowRing(p['buffer_samples'], len(STREAM_FIELDS))
        self.info = SimInfo()                 # until the simulator's arrives
        self.detector = None
        self.snap_key = None                  # (snap_count, release_time) analysed
        self.count = 0
        self.refuse = Refusals(self.get_logger())
        self.pub_force = self.create_publisher(WrenchStamped, '/jumper/contact_force', 100)
        self.pub_eq15 = self.create_publisher(WrenchStamped, '/jumper/contact_force_eq15',
                                              100)
        self.pub_jump = self.create_publisher(DiagnosticStatus, '/jumper/jump',
                                              qos_latched())
        self.create_subscription(Float64MultiArray, '/jumper/kinematics',
                                 self._on_kinematics, qos_stream())
        self.create_subscription(String, '/jumper/sim/info', self._on_info, qos_latched())

    def _on_param(self, name, value):
        if name == 'force_rate_hz':
            self.force_period = 1.0 / float(value)

    @property
    def model(self) -> str:
        return self.info.model

    @property
    def case(self) -> str:
        return self.info.case

    @property
    def rate(self) -> float:
        """The simulator's sample rate in the snap (Hz): its grid is k / rate."""
        return self.info.publish_rate_hz

    def _on_info(self, msg):
        info = info_of(msg, self.refuse)
        if info is None:
            return
        self.info = info
        for key, theirs, mine in (('total_mass_kg', info.total_mass_kg, self.total_mass),
                                  ('gravity_m_s2', info.gravity_m_s2, self.gravity)):
            if theirs is not None and not math.isclose(theirs, mine, rel_tol=1e-12):
                self.get_logger().warning(
                    f'simulator {key} {theirs} differs from this node\'s description '
                    f'({mine}): check description_file')
        release = info.release_time_s
        if release is None:
            return
        key = (info.snap_count, release, info.buckled_time)
        if key == self.snap_key:
            return
        if self.snap_key is not None and key[:2] == self.snap_key[:2] \
                and self.detector is not None and self.detector.done:
            self.snap_key = key                # this snap's jump is out already
            return
        self.snap_key = key
        # a new snap, or news of its buckling: the detector reads the snap's rows anew
        self.detector = JumpDetector(total_mass=self.total_mass, gravity=self.gravity,
                                     release_time=float(release), buckled_time=key[2],
                                     model=self.model, case=self.case, g=self.gravity)
        # the simulator's snap samples lie on the absolute grid k / publish_rate_hz
        self.first_grid = math.ceil(float(release) * self.rate - 1e-6)
        # rows that arrived before the release time did: feed them in order
        self._feed(self.buffer.from_last_before(float(release)))

    def _feed(self, rows):
        det = self.detector
        if det is None or det.done or len(rows) == 0:
            return
        for row in rows:
            result = det.feed(row)
            if result is not None:
                self._publish_jump(result, float(row[0]))
                return

    def _publish_jump(self, result, stamp: float):
        det = self.detector
        # grid samples strictly before the liftoff: one located on a sample (the first
        # airborne one, where a steep drop of the force clips the extrapolation) is not one
        last = math.ceil(result.liftoff_time_s * self.rate - 1e-6)
        k = self.buffer.from_last_before(det.release_time)[:, 0] * self.rate
        on_grid = np.abs(k - np.round(k)) < 1e-6          # not the events' own samples
        received = int(np.count_nonzero(on_grid & (k > self.first_grid - 1e-6)
                                        & (k < last - 1e-6)))
        expected = last - self.first_grid
        extra = {'case': self.case, 'release_time_s': float(det.release_time),
                     'snap': self.snap_key[0], 'stamp_s': stamp,
                     'snap_samples_received': received,
                     'snap_samples_expected': expected}
        kv = KeyValue
        st = DiagnosticStatus(
            level=DiagnosticStatus.WARN if result.warning else DiagnosticStatus.OK,
            name='jumper/jump',
            message=(f'liftoff after {1e3 * result.transition_time_s:.4f} ms, '
                     f'Eq. 17 height {1e3 * result.jump_height_eq17_m:.2f} mm, COM rise '
                     f'{1e3 * result.com_rise_m:.2f} mm, {result.precursor_flights} '
                     f'precursor flight(s)'),
            hardware_id=self.model)
        st.values = [kv(key=k, value=v) for k, v in result_values(result, extra)]
        self.pub_jump.publish(st)
        self.get_logger().info(st.message)
        if result.warning:
            self.get_logger().warning(f'snap {self.snap_key[0]}: {result.warning}')

    def _on_kinematics(self, msg):
        w = len(STREAM_FIELDS)
        data = np.asarray(msg.data, dtype=float)
        if data.size == 0 or data.size % w:
            self.refuse('bad kinematics', f'{data.size} values are not rows of {w} fields')
            return
        rows = data.reshape(-1, w)
        if not np.all(np.isfinite(rows[:, 0])):
            self.refuse('bad kinematics', 'non-finite sample time')
            return
        self.buffer.extend(rows)
        self._publish_forces(rows)
        self._feed(rows)

    def _publish_forces(self, rows):
        traj = Trajectory.from_stream_rows(
            rows, model=self.model, case=self.case, total_mass=self.total_mass,
            corner_mass=self.corner_mass, gravity=self.gravity, eq15_factor=self.eq15)
        fm = contact_force_momentum(traj)
        fe = contact_force_eq15(traj)
        for i in range(len(rows)):
            if rows[i, 0] < self.next_force_t:
                continue
            key = (float(fm[i]), float(fe[i]))
            if key == self.force_key and rows[i, 0] - self.force_t < REPEAT_S:
                continue                          # unchanged (a structure at rest)
            self.force_key, self.force_t = key, rows[i, 0]
            self.next_force_t = rows[i, 0] + self.force_period * (1.0 - 1e-9)
            ns = round(rows[i, 0] * 1e9)
            for pub, f, frame in ((self.pub_force, fm[i], 'momentum_balance'),
                                  (self.pub_eq15, fe[i], 'eq15')):
                m = WrenchStamped()
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                m.header.frame_id = frame
                m.wrench.force.z = float(f)
                pub.publish(m)


def main(argv=None) -> int:
    return run_node('analysis_node', SUMMARY, PARAMS, AnalysisNode, argv)


if __name__ == '__main__':
    sys.exit(main())
