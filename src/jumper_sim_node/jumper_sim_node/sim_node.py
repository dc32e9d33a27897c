"""Simulator node (/jumper/sim): the structure on sim time, the clock source of the graph.

The physics is the pure core: ``model=prb`` runs ``jumper_sim_node.prb_cycle.PrbCycle``
(full cycle: S1, snap, flight, landing, S2, quasistatic reset), ``model=beam`` (paper mode
only) replays ``jumper_sim_node.beam.simulate_beam_snap(...).trajectory``. This node only
maps time, topics and services onto it.

Time: a steady-clock timer advances the model. ``realtime_factor`` r > 0: sim time follows
wall time times r; r = 0: as fast as possible (one chunk of sim time per tick: 2 ms during
the dynamic phases, 50 ms in the quasistatic ones). Sim time is published on /clock after
the data of each chunk, so a subscriber that sees time t has been sent every sample <= t.
``reset_simulation`` restarts the model but never turns /clock back.

Actuators: the drivers' fractions enter ``PrbCycle.advance`` (held over each call: 1 ms of
sim time while a fraction moves); the symmetric half model has ONE F2 per half, so it takes
the mean of F2 left and right. Each driver's latest stamped state (/jumper/<name>/state:
fraction, heating, sim time) is carried to the current sim time with
``niti.advance_fraction``, so the coupling does not depend on transport latency; the model
runs at most 10 ms of sim time ahead of a live driver's clock (lockstep), and a driver
without a heartbeat for 0.5 s wall no longer holds it back.
"""
from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

from jumper_description.ros_params import (Param, ParameterError, declare_params,
                                           load_node_description, qos_latched, qos_stream,
                                           run_node)

from jumper_actuation import niti

from .trajectory import STREAM_FIELDS

DYNAMIC_PHASES = ('SNAPPING', 'AIRBORNE', 'LANDED')
DRIVERS = ('f1', 'f2_left', 'f2_right')
CORNERS = ('corner_bottom_left', 'corner_bottom_right', 'corner_top_left', 'corner_top_right')
TICK_S = 0.001                 # wall period of the stepping timer
DYNAMIC_CHUNK_S = 0.005        # sim s per tick at realtime_factor 0, dynamic phases
QUASISTATIC_CHUNK_S = 0.05     # sim s per tick at realtime_factor 0, quasistatic phases
ACTUATED_CHUNK_S = 0.001       # sim s per tick at realtime_factor 0 while a fraction moves
MAX_DRIVER_LAG_S = 0.01        # sim s the model may run ahead of a live driver's clock
DRIVER_ALIVE_S = 0.5           # wall s since a driver's last heartbeat/state: live
MAX_LAG_S = 0.05               # wall s the sim may fall behind before it drops real time

PARAMS = (
    Param('description_file', '', "partial or full description YAML ('' = default)",
          read_only=True),
    Param('model', 'prb', 'structure model', choices=('prb', 'beam'), read_only=True,
          constraints="beam needs start 'paper'"),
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
    Param('marker_rate_hz', 30.0, 'wall rate of /jumper/markers (0 = off)', low=0.0,
          high=1000.0),
)

SUMMARY = ('Simulator of the bistable jumper (node /jumper/sim): /clock, /jumper/kinematics, '
           '/jumper/joint_states, /jumper/phase, /jumper/<actuator>/extension, '
           '/jumper/markers, /jumper/sim/info; services reset_simulation, pause, unpause, '
           'release.')


# ------------------------------------------------------------------------------------------
# Backends (pure: no rclpy)
# ------------------------------------------------------------------------------------------
class CycleBackend:
    """PrbCycle: the full cycle, actuated by the drivers' fractions."""

    def __init__(self, desc, start, case, rate, qs_rate):
        from .prb_cycle import PrbCycle
        self._make = lambda: PrbCycle(desc, start=start, case=case, sample_rate_hz=rate,
                                      quasistatic_rate_hz=qs_rate)
        self.cycle = self._make()
        self.start = start

    @property
    def t(self) -> float:
        return float(self.cycle.t)

    @property
    def phase(self) -> str:
        return str(self.cycle.phase)

    def release(self):
        self.cycle.release()

    def reset(self):
        if hasattr(self.cycle, 'reset'):
            self.cycle.reset()
        else:
            self.cycle = self._make()

    def advance(self, t_target, xi1, xi2):
        return self.cycle.advance(t_target, xi1, xi2)

    @property
    def snap_onset(self) -> float:
        """Backend time of the latest snap onset (release or tape unlock), nan if none."""
        return float(getattr(self.cycle, 'snap_onset_time', float('nan')))

    def grid_time(self, t) -> float:
        """The first time of the sample grid at or after t."""
        r = self.cycle.sample_rate_hz
        return math.ceil(t * r - 1e-6) / r


class ReplayBackend:
    """A precomputed snap trajectory (beam model, paper mode): held until release, then the
    samples in sim time; after the last sample the structure rests in S2 (the beam model
    covers the snap only)."""

    def __init__(self, traj, rate, qs_rate):
        self.rate = float(rate)
        self.traj = traj
        self.rows = traj.stream_rows()
        self.rows[:, 0] -= traj.release_time
        self.qs_dt = 1.0 / qs_rate
        self.extras = traj.extras or {}
        self.reset()

    def reset(self):
        self.t = 0.0
        self.released_at = None
        self.index = 0
        self.phase = 'S1'
        self._next_hold = 0.0
        self._last_hold = -math.inf

    @property
    def snap_onset(self) -> float:
        return float('nan') if self.released_at is None else self.released_at

    def grid_time(self, t) -> float:
        return math.ceil(t * self.rate - 1e-6) / self.rate

    def release(self):
        if self.released_at is not None:
            raise RuntimeError('already released')
        self.released_at = self.t
        self.phase = 'SNAPPING'
        # the row at the release instant is the held state: skip it if already sampled
        if abs(self._last_hold - self.t) < 1e-9:
            self.index = int(np.searchsorted(self.rows[:, 0], 1e-12, side='right'))

    def _sample(self, i, t, phase):
        row = self.rows[i].copy()
        row[0] = t
        sample = _RowSample(row, phase)
        for name, key in (('theta', 'theta'), ('theta', 'theta_bottom'),
                          ('theta_dot', 'theta_dot'), ('z', 'z_feet'),
                          ('ground_force_per_foot', 'ground_force_per_foot')):
            if math.isfinite(getattr(sample, name)):
                continue
            series = self.extras.get(key)
            if series is not None and len(series) > i:
                setattr(sample, name, float(series[i]))
        return sample

    def advance(self, t_target, xi1, xi2):
        out = []
        if self.released_at is None or self.index >= len(self.rows):
            i = 0 if self.released_at is None else len(self.rows) - 1
            while self._next_hold <= t_target + 1e-12:
                out.append(self._sample(i, self._next_hold, self.phase))
                self._last_hold = self._next_hold
                self._next_hold += self.qs_dt
            self.t = t_target
            return out
        while self.index < len(self.rows):
            t = self.released_at + self.rows[self.index, 0]
            if t > t_target:
                break
            contact = self.rows[self.index, 1] > 0.5
            self.phase = 'SNAPPING' if contact else 'AIRBORNE'
            out.append(self._sample(self.index, t, self.phase))
            self.index += 1
        if self.index >= len(self.rows):
            self.phase = 'S2'
            self._next_hold = (math.floor(t_target / self.qs_dt) + 1) * self.qs_dt
        self.t = t_target
        return out


class _RowSample:
    """A sample of a replayed Trajectory with the attribute names of CycleSample."""

    def __init__(self, row, phase):
        for i, f in enumerate(STREAM_FIELDS):
            setattr(self, f, float(row[i]))
        self.contact = bool(row[1] > 0.5)
        self.phase = phase
        self.theta = float('nan')
        self.theta_dot = float('nan')
        self.z = float('nan')                 # foot height: from the extras if any
        self.z_dot = float('nan')
        for name in ('x1', 'x1_dot', 'f1_force', 'x2', 'x2_dot', 'f2_force', 'm_tape',
                     'm_leaf', 'ground_force_per_foot'):  # not in a Trajectory's rows
            setattr(self, name, float('nan'))


def make_backend(desc, model, start, case, rate, qs_rate):
    """The model backend, or ParameterError with the reason."""
    if model == 'beam':
        if start != 'paper':
            raise ParameterError("model 'beam' supports start 'paper' only (the beam model "
                                 "covers the snap from release; use model 'prb' for s1)")
        try:
            from .beam import simulate_beam_snap
        except ImportError:
            raise ParameterError("model 'beam' is not available in this build "
                                 '(jumper_sim_node.beam missing)') from None
        traj = simulate_beam_snap(desc, case, gravity=desc.environment.gravity,
                                  sample_rate_hz=rate).trajectory
        return ReplayBackend(traj, rate, qs_rate), traj
    try:
        return CycleBackend(desc, start, case, rate, qs_rate), None
    except ImportError as exc:
        raise ParameterError(f"model 'prb' is not available in this build ({exc})") from None


def sample_rows(samples, offset: float) -> np.ndarray:
    """(n, len(STREAM_FIELDS)) rows of CycleSample-like objects, t shifted by offset."""
    rows = np.empty((len(samples), len(STREAM_FIELDS)))
    for i, s in enumerate(samples):
        for j, f in enumerate(STREAM_FIELDS):
            rows[i, j] = float(getattr(s, f))
    rows[:, 0] += offset
    return rows


def leaf_arc(y, z0, z1, chord, phi, inward, n=9):
    """Points (y, z) of a circular leaf of chord ``chord`` and turning angle phi between
    (y, z0) and (y, z1); it bows towards ``inward`` (-1/+1) for phi > 0."""
    pts = []
    for k in range(n):
        u = -0.5 * phi + phi * k / (n - 1)
        if abs(phi) < 1e-9:
            along, lateral = (k / (n - 1) - 0.5) * chord, 0.0
        else:
            r = chord / (2.0 * math.sin(0.5 * phi))
            along, lateral = r * math.sin(u), r * (math.cos(u) - math.cos(0.5 * phi))
        pts.append((y + inward * lateral, 0.5 * (z0 + z1) + along))
    return pts


# ------------------------------------------------------------------------------------------
# Node
# ------------------------------------------------------------------------------------------
def make_node():
    from diagnostic_msgs.msg import DiagnosticStatus
    from geometry_msgs.msg import Point
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock as ClockMsg
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, String
    from std_srvs.srv import Trigger
    from visualization_msgs.msg import Marker, MarkerArray

    from .prb_kinematics import Geometry, kinematics

    class SimNode(Node):
        def __init__(self):
            super().__init__('sim', namespace='jumper')
            p = declare_params(self, PARAMS, self._on_param)
            if self.get_parameter('use_sim_time').value:
                raise ParameterError('use_sim_time must be false: the sim node is the '
                                     'clock source')
            self.p = p
            self.desc = load_node_description(p['description_file'])
            self.geometry = Geometry.from_description(self.desc)
            try:
                self.backend, self.replay_traj = make_backend(
                    self.desc, p['model'], p['start'], p['case'], p['publish_rate_hz'],
                    p['quasistatic_rate_hz'])
            except ParameterError:
                raise
            except Exception as exc:  # noqa: BLE001 - a model that cannot start
                raise ParameterError(f'cannot start model {p["model"]}: {exc}') from None
            self.offset = 0.0                 # node sim time = offset + backend.t
            self.rtf = p['realtime_factor']
            self.paused = False
            self.fractions = {d: 0.0 for d in DRIVERS}
            self.phase = self.backend.phase
            self.last_sample = None
            self.release_time = None
            self.left_s1 = False
            self.snap_count = 0
            self.samples_published = 0
            self.steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.wall_last = time.monotonic()
            self.M = dict(Point=Point, ClockMsg=ClockMsg, JointState=JointState,
                          Float64=Float64, Float64MultiArray=Float64MultiArray,
                          MultiArrayDimension=MultiArrayDimension, String=String,
                          Marker=Marker, MarkerArray=MarkerArray)
            self.kinematics_fn = kinematics

            latched = qos_latched()
            self.pub_clock = self.create_publisher(ClockMsg, '/clock', 10) \
                if p['publish_clock'] else None
            self.pub_kin = self.create_publisher(Float64MultiArray, '/jumper/kinematics',
                                                 qos_stream())
            self.pub_joints = self.create_publisher(JointState, '/jumper/joint_states', 10)
            self.pub_phase = self.create_publisher(String, '/jumper/phase', qos_latched(20))
            self.pub_info = self.create_publisher(String, '/jumper/sim/info', latched)
            self.pub_ext = {d: self.create_publisher(JointState, f'/jumper/{d}/extension', 10)
                            for d in DRIVERS}
            self.pub_markers = self.create_publisher(MarkerArray, '/jumper/markers', 10)
            self.driver_seen = {}
            self.driver_time = {}
            self.stamped = {}                  # driver -> (sim t, xi, heating)
            for d in DRIVERS:
                self.create_subscription(Float64, f'/jumper/{d}/fraction',
                                         lambda m, d=d: self._on_fraction(d, m), 10)
                self.create_subscription(JointState, f'/jumper/{d}/state',
                                         lambda m, d=d: self._on_state_msg(d, m), 10)
                self.create_subscription(
                    DiagnosticStatus, f'/jumper/{d}/heartbeat',
                    lambda m, d=d: self._on_heartbeat(d, m), 10)
            self.create_service(Trigger, '/jumper/sim/reset_simulation', self._on_reset)
            self.create_service(Trigger, '/jumper/sim/pause', self._on_pause)
            self.create_service(Trigger, '/jumper/sim/unpause', self._on_unpause)
            self.create_service(Trigger, '/jumper/sim/release', self._on_release)
            self.timer = self.create_timer(TICK_S, self._on_tick, clock=self.steady)
            self.marker_timer = None
            self._set_marker_rate(p['marker_rate_hz'])
            self._publish_info()
            self._publish_phase()
            self._publish_clock()
            self.get_logger().info(
                f'model {p["model"]}, start {p["start"]}, case {p["case"]}, realtime factor '
                f'{self.rtf:g}, {p["publish_rate_hz"]:g} Hz; description {self.desc.source}')

        # -------------------------------------------------------------- helpers
        def now(self) -> float:
            return self.offset + self.backend.t

        def _publish_clock(self):
            self.clock_wall = time.monotonic()
            if self.pub_clock is None:
                return
            ns = int(round(self.now() * 1e9))
            msg = self.M['ClockMsg']()
            msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
            self.pub_clock.publish(msg)

        def _publish_phase(self):
            self.pub_phase.publish(self.M['String'](data=self.phase))

        def _publish_info(self):
            d = self.desc
            info = dict(model=self.p['model'], case=self.p['case'], start=self.p['start'],
                        description=d.source, description_name=d.name,
                        publish_rate_hz=self.p['publish_rate_hz'],
                        quasistatic_rate_hz=self.p['quasistatic_rate_hz'],
                        realtime_factor=self.rtf, total_mass_kg=d.masses.total,
                        corner_mass_kg=d.masses.lumped, gravity_m_s2=d.environment.gravity,
                        eq15_factor=d.eq15_factor,
                        stream_fields=list(STREAM_FIELDS), release_time_s=self.release_time,
                        snap_count=self.snap_count, paused=self.paused,
                        f2_fraction='mean of f2_left and f2_right')
            self.pub_info.publish(self.M['String'](data=json.dumps(info)))

        def _set_marker_rate(self, rate):
            if self.marker_timer is not None:
                self.marker_timer.cancel()
                self.destroy_timer(self.marker_timer)
                self.marker_timer = None
            if rate > 0.0:
                self.marker_timer = self.create_timer(1.0 / rate, self._on_markers,
                                                      clock=self.steady)

        # -------------------------------------------------------------- callbacks
        def _on_param(self, name, value):
            if name == 'realtime_factor':
                self.rtf = float(value)
                self.wall_last = time.monotonic()
                self._publish_info()
            elif name == 'marker_rate_hz':
                self._set_marker_rate(float(value))

        def _on_fraction(self, driver, msg):
            v = float(msg.data)
            if math.isfinite(v):
                self.fractions[driver] = min(max(v, 0.0), 1.0)

        def _on_reset(self, _req, res):
            t = self.now()
            self.backend.reset()
            # keep the sample grid absolute (k / publish_rate_hz) and /clock monotonic
            rate = self.p['publish_rate_hz']
            self.offset = math.ceil((t - self.backend.t) * rate - 1e-6) / rate
            self.release_time = None
            self.left_s1 = False
            self.last_sample = None
            self.wall_last = time.monotonic()
            self._phase_changed(self.backend.phase)
            self._publish_info()
            res.success = True
            res.message = f'simulation reset at t = {t:.6f} s (phase {self.phase})'
            return res

        def _on_pause(self, _req, res):
            res.success = not self.paused
            res.message = 'already paused' if self.paused else f'paused at {self.now():.6f} s'
            self.paused = True
            self._publish_info()
            return res

        def _on_unpause(self, _req, res):
            res.success = self.paused
            res.message = f'running from {self.now():.6f} s' if self.paused \
                else 'not paused'
            self.paused = False
            self.wall_last = time.monotonic()
            self._publish_info()
            return res

        def _on_release(self, _req, res):
            res.success = False
            if self.p['start'] != 'paper':
                res.message = "release refused: only in paper mode (start 'paper'); in " \
                              "start 's1' the snap is driven by heating F1 (/jumper/snap)"
                return res
            if self.phase != 'S1' or self.release_time is not None:
                res.message = f'release refused: already released (phase {self.phase})'
                return res
            try:
                # release on the sample grid, so the snap is sampled at release + k / rate
                t_grid = self.backend.grid_time(self.backend.t)
                if t_grid > self.backend.t:
                    held = self.backend.advance(t_grid, self._xi('f1'), self._xi2())
                    if held:
                        self._publish_samples(held)
                self.backend.release()
            except Exception as exc:  # noqa: BLE001 - the model's own refusal
                res.message = f'release refused: {exc}'
                return res
            self.release_time = self.now()
            self.snap_count += 1
            self._publish_info()
            res.success = True
            res.message = f'released at t = {self.release_time:.6f} s'
            return res

        def _phase_changed(self, phase):
            if phase == self.phase:
                return
            self.phase = phase
            self._publish_phase()

        def _driver_limit(self, wall):
            """Lockstep: sim time may run at most MAX_DRIVER_LAG_S ahead of the latest sim
            time reported by every live driver (heartbeat within DRIVER_ALIVE_S wall)."""
            live = [d for d in DRIVERS
                    if wall - self.driver_seen.get(d, -math.inf) <= DRIVER_ALIVE_S]
            if not live:
                return math.inf
            return min(self.driver_time.get(d, 0.0) for d in live) + MAX_DRIVER_LAG_S

        def _on_tick(self):
            wall = time.monotonic()
            if self.paused:
                self.wall_last = wall
                return
            t0 = self.backend.t
            phase = self.backend.phase
            if self.rtf > 0.0:
                # wall_last: the wall time the sim has caught up to; more than MAX_LAG_S
                # behind, real time is dropped
                self.wall_last = max(self.wall_last, wall - MAX_LAG_S)
                step = (wall - self.wall_last) * self.rtf
            else:
                step = DYNAMIC_CHUNK_S if phase in DYNAMIC_PHASES else (
                    ACTUATED_CHUNK_S if self._heating_any() else QUASISTATIC_CHUNK_S)
            target = min(t0 + step, self._driver_limit(wall) - self.offset)
            if self.rtf > 0.0 and target > t0:
                self.wall_last += (target - t0) / self.rtf
            if target <= t0:
                if wall - self.clock_wall > 0.02:   # waiting on a driver: remind it
                    self._publish_clock()
                return
            try:
                samples = self.backend.advance(target, self._xi('f1'), self._xi2())
            except Exception as exc:  # noqa: BLE001 - keep the node alive, say why
                self.get_logger().error(f'model step failed at t = {self.now():.6f} s: '
                                        f'{exc}; pausing (reset_simulation to recover)')
                self.paused = True
                self._publish_info()
                return
            # publish runs of equal phase in order, each phase change between them
            start = 0
            for i in range(1, len(samples) + 1):
                if i == len(samples) or samples[i].phase != samples[start].phase:
                    self._phase_changed(samples[start].phase)
                    self._publish_samples(samples[start:i])
                    start = i
            self._phase_changed(self.backend.phase)
            self._publish_clock()

        def _on_heartbeat(self, driver, msg):
            for kv in msg.values:
                if kv.key == 'sim_time_s':
                    try:
                        self._on_driver_state(driver, float(kv.value), time.monotonic())
                    except ValueError:
                        pass

        def _xi2(self) -> float:
            """The symmetric half model has one F2: the mean of F2 left and right."""
            return 0.5 * (self._xi('f2_left') + self._xi('f2_right'))

        def _xi(self, driver) -> float:
            """The driver's fraction now: its latest stamped (xi, heating), carried to the
            current sim time by the same exact law the driver runs (niti.advance_fraction),
            so the coupling does not depend on transport latency."""
            stamped = self.stamped.get(driver)
            if stamped is None:
                return self.fractions[driver]
            t_s, xi, heating = stamped
            dt = self.now() - t_s
            if dt <= 0.0:
                return xi
            return niti.advance_fraction(xi, heating, dt, self.desc.actuation.niti)

        def _heating_any(self) -> bool:
            return any(h for _, _, h in self.stamped.values()) or \
                any(self._xi(d) > 1e-3 for d in DRIVERS)

        def _on_state_msg(self, driver, msg):
            t_s = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            self._on_driver_state(driver, t_s, time.monotonic())
            name = driver + '_fraction'
            if name in msg.name:
                i = list(msg.name).index(name)
                try:
                    xi = min(max(float(msg.position[i]), 0.0), 1.0)
                    heating = float(msg.effort[i]) > 0.5
                except (IndexError, ValueError):
                    return
                old = self.stamped.get(driver)
                if old is None or t_s >= old[0]:
                    self.stamped[driver] = (t_s, xi, heating)

        def _on_driver_state(self, driver, stamp_s, wall):
            self.driver_seen[driver] = wall
            self.driver_time[driver] = max(self.driver_time.get(driver, 0.0), stamp_s)

        def _publish_samples(self, samples):
            # the snap starts where the model's phase first leaves S1 (s1 mode); in paper
            # mode at the release call
            if self.release_time is None and samples[0].phase == 'SNAPPING':
                onset = self.backend.snap_onset
                if not math.isfinite(onset):
                    prev = self.last_sample
                    onset = prev.t if prev is not None else samples[0].t
                self.release_time = self.offset + onset
                self.get_logger().info(
                    f'snap onset at t = {self.release_time:.6f} s (xi_f1 {self._xi("f1"):.4f}, '
                    f'xi_f2 {self._xi2():.4f})')
                self.snap_count += 1
                self._publish_info()
            rows = sample_rows(samples, self.offset)
            msg = self.M['Float64MultiArray']()
            dim = self.M['MultiArrayDimension']
            n, w = rows.shape
            msg.layout.dim = [dim(label='sample', size=n, stride=n * w),
                              dim(label=','.join(STREAM_FIELDS), size=w, stride=w)]
            msg.data = rows.ravel().tolist()
            self.pub_kin.publish(msg)
            self.samples_published += n
            last = samples[-1]
            self.last_sample = last
            self._publish_joints(last, rows[-1, 0])
            if last.phase != 'S1':
                self.left_s1 = True
            elif self.left_s1:
                self.release_time = None       # back in S1: ready for the next snap
                self.left_s1 = False

        def _stamp(self, t):
            from builtin_interfaces.msg import Time
            ns = int(round(t * 1e9))
            sec, nsec = divmod(ns, 1_000_000_000)
            return Time(sec=sec, nanosec=nsec)

        def _publish_joints(self, s, t):
            stamp = self._stamp(t)
            js = self.M['JointState']()
            js.header.stamp = stamp
            js.header.frame_id = 'jumper'
            th = float(getattr(s, 'theta', float('nan')))
            thd = float(getattr(s, 'theta_dot', float('nan')))
            m_tape = float(getattr(s, 'm_tape', float('nan')))
            js.name = list(CORNERS) + ['base_z']
            js.position = [th] * 4 + [float(getattr(s, 'z', float('nan')))]
            js.velocity = [thd] * 4 + [float(getattr(s, 'z_dot', float('nan')))]
            js.effort = [m_tape] * 4 + [float(getattr(s, 'ground_force_per_foot',
                                                      float('nan')))]
            self.pub_joints.publish(js)
            pairs = {'f1': ('x1', 'x1_dot', 'f1_force'), 'f2_left': ('x2', 'x2_dot', 'f2_force'),
                     'f2_right': ('x2', 'x2_dot', 'f2_force')}
            for d, (xk, vk, fk) in pairs.items():
                e = self.M['JointState']()
                e.header.stamp = stamp
                e.header.frame_id = d
                e.name = [d]
                e.position = [float(getattr(s, xk, float('nan')))]
                e.velocity = [float(getattr(s, vk, float('nan')))]
                e.effort = [float(getattr(s, fk, float('nan')))]
                self.pub_ext[d].publish(e)

        def _on_markers(self):
            s = self.last_sample
            if s is None or not math.isfinite(getattr(s, 'theta', float('nan'))):
                return
            g = self.geometry
            k = self.kinematics_fn(g, float(s.theta))
            th, z = float(s.theta), float(getattr(s, 'z', 0.0))
            if not math.isfinite(z):
                z = 0.0
            cs, sn = math.cos(th), math.sin(th)
            yc = 0.5 * g.b * cs
            zb, zt = z + float(k.xb), z + float(k.xt)
            P = self.M['Point']
            items = []

            def line(ns, pts, rgb, width=0.002):
                m = self.M['Marker']()
                m.header.frame_id = 'jumper'
                m.header.stamp = self._stamp(self.now())
                m.ns = ns
                m.id = len(items)
                m.type = m.LINE_STRIP
                m.action = m.ADD
                m.pose.orientation.w = 1.0
                m.scale.x = width
                m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
                m.points = [P(x=0.0, y=float(py), z=float(pz)) for py, pz in pts]
                items.append(m)

            foot = 0.5 * g.b + g.l2
            line('tape', [(-foot * cs, z), (-yc, zb), (0.0, zb + 0.5 * g.b * sn), (yc, zb),
                          (foot * cs, z)], (0.2, 0.4, 0.9))
            line('tape', [(-yc, zt), (0.0, zt - 0.5 * g.b * sn), (yc, zt)], (0.2, 0.4, 0.9))
            for side in (-1.0, 1.0):
                line('leaf', leaf_arc(side * yc, zb, zt, float(k.c), float(k.phi), -side),
                     (0.9, 0.5, 0.1))
                line('feet', [(side * yc, zb), (side * foot * cs, z)], (0.3, 0.3, 0.3), 0.004)
                ya = side * (0.5 * g.b + g.l1) * cs
                line('actuators', [(ya, zb - g.l1 * sn), (ya, zt + g.l1 * sn)],
                     (0.8, 0.1, 0.1), 0.003)
            line('actuators', [(0.0, zb + 0.5 * g.b * sn), (0.0, zt - 0.5 * g.b * sn)],
                 (0.8, 0.1, 0.1), 0.003)
            self.pub_markers.publish(self.M['MarkerArray'](markers=items))

    return SimNode()


def main(argv=None) -> int:
    return run_node('sim_node', SUMMARY, PARAMS, make_node, argv)


if __name__ == '__main__':
    sys.exit(main())
