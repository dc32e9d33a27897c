"""The simulator's output side: what /jumper/sim publishes from its revealed samples.

* ``/jumper/kinematics`` (std_msgs/Float64MultiArray): every sample, one batch per run of
  equal phase, rows in ``trajectory.STREAM_FIELDS`` order (what the analysis node and
  analyze_bag read).
* On a **sim-time visualisation grid** taken from the samples themselves
  (:func:`grid_select`): in SNAPPING a sample every ``dense_period`` of sim time (0.25 ms
  by default: a 7 ms snap is ~29 frames), in AIRBORNE and LANDED every ``flight_period``
  (2 ms by default: the flight is ballistic, and at 0.25 ms the seconds of hops after the
  landing cost more than real time, measured 0.88 of wall time at realtime_factor 1 against
  1.004 at 2 ms); at rest (S1, S2, RESETTING) a sample
  when the shape or the forces changed, at most every ``rest_period``, and an unchanged
  state again after ``REPEAT_S``; the first sample of every phase always. With the beam
  (``shaped``) only samples that carry its outline are on the grid (the engine attaches
  it every viz_period_s: ``CycleEngine.shape_ratio``). On that grid, each message stamped
  with the sample's own sim time:
  - ``/jumper/joint_states`` (sensor_msgs/JointState: the four corner rotations, base_z),
  - ``/jumper/<actuator>/extension`` (sensor_msgs/JointState: extension, rate, force),
    thinned to ``extension_rate_hz`` (the drivers' input: a driver needs its extension
    only for the force in its state at a switch, and each message wakes its executor;
    /jumper/samples carries x1, x2 and the forces on the whole grid),
  - ``/jumper/samples`` (sensor_msgs/JointState, one named entry per quantity:
    :data:`SAMPLE_QUANTITIES`; position = value, velocity = its time derivative or NaN,
    effort NaN): plottable as scalars in PlotJuggler and Foxglove,
  - ``/jumper/markers`` (visualization_msgs/MarkerArray: the model's own shape,
    ``markers.structure_lines`` of theta or the beam's ``markers.beam_lines``, the ground,
    the centre of mass), thinned further to ``marker_rate_hz`` (0 = off).

The grid selection and the message builders are plain functions (no rclpy; tested
without a node); :class:`SimOutputs` only owns the publishers.
"""
from __future__ import annotations

import array
import itertools
import math
import operator
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from jumper_actuation.protocol.phases import SNAP_PHASES, SNAPPING
from jumper_actuation.protocol.sync import DRIVERS
from jumper_description.ros.params import qos_stream
from jumper_sim_node.models.outline import COM, GROUND, beam_lines, ground_line, structure_lines
from jumper_sim_node.models.trajectory import STREAM_FIELDS, eq15_contact_force

CORNERS = ('corner_bottom_left', 'corner_bottom_right', 'corner_top_left', 'corner_top_right')
DYNAMIC_PHASES = SNAP_PHASES   # the grid is dense in these
REPEAT_S = 1.0                 # sim s between repeats of an unchanged state at rest
EPS_S = 1e-9                   # grid tolerance (sample times are multiples of 1/rate)
FRAME = 'jumper'
NAN = math.nan

#: /jumper/samples entries: (name, value attribute, rate attribute or None). Besides these:
#: contact_force_eq15_n (Eq. 15 from a_bottom, a_top), xi_f1, xi_f2 (thermal fractions).
SAMPLE_QUANTITIES = (
    ('contact', 'contact', None),
    ('theta_rad', 'theta', 'theta_dot'),
    ('z_feet_m', 'z', 'z_dot'),
    ('z_bottom_m', 'z_bottom', 'v_bottom'),
    ('z_top_m', 'z_top', 'v_top'),
    ('z_com_m', 'z_com', 'v_com'),
    ('a_bottom_m_s2', 'a_bottom', None),
    ('a_top_m_s2', 'a_top', None),
    ('a_com_m_s2', 'a_com', None),
    ('ke_vertical_j', 'ke_vertical', None),
    ('ground_force_per_foot_n', 'ground_force_per_foot', None),
    ('x1_m', 'x1', 'x1_dot'),
    ('x2_m', 'x2', 'x2_dot'),
    ('f1_force_n', 'f1_force', None),
    ('f2_force_n', 'f2_force', None),
)
#: ... then the Eq. 15 force and the fractions, then quantities added later (at the end: the
#: indices of the older entries, which Foxglove layouts address, stay as they were)
LATER_QUANTITIES = (('y_foot_m', 'y_foot', 'y_foot_dot'),)
SAMPLE_NAMES = (tuple(q[0] for q in SAMPLE_QUANTITIES) + ('contact_force_eq15_n', 'xi_f1',
                                                          'xi_f2')
                + tuple(q[0] for q in LATER_QUANTITIES))


# ------------------------------------------------------------------------ the grid

@dataclass(frozen=True)
class Mark:
    """The last sample put on a grid: its node time, phase and state key."""
    t: float
    phase: str
    key: tuple


def state_key(s) -> tuple:
    """What 'changed' means at rest: the shape and the actuator forces."""
    return (s.theta, s.z, s.x1, s.x2, s.f1_force, s.f2_force)


def _same(a: tuple, b: tuple) -> bool:
    # NaN equals NaN (x != x: NaN of any number type, and no error on a non-number)
    return all(x == y or (x != x and y != y) for x, y in zip(a, b))  # noqa: PLR0124


def grid_select(samples, offset: float, mark: Mark | None, dense_period: float,  # noqa: PLR0917  (the grid's periods)
                rest_period: float, repeat_s: float = REPEAT_S,
                flight_period: float | None = None, shaped: bool = False) -> tuple:
    """(indices of ``samples`` on the visualisation grid, the new mark); times are
    ``s.t + offset``; ``flight_period`` None: ``dense_period`` in every dynamic phase;
    ``shaped``: only samples that carry the model's outline (the beam's, on the engine's
    outline grid) are candidates. Rules in the module doc; pure."""
    flight = dense_period if flight_period is None else flight_period
    picked = []
    for i, s in enumerate(samples):
        if shaped and s.shape is None:
            continue
        t = s.t + offset
        key = state_key(s)
        if mark is None or s.phase != mark.phase:
            take = True
        elif s.phase in DYNAMIC_PHASES:
            period = dense_period if s.phase == SNAPPING else flight
            take = t - mark.t >= period - EPS_S
        else:
            dt = t - mark.t
            take = dt >= repeat_s - EPS_S or \
                (dt >= rest_period - EPS_S and not _same(key, mark.key))
        if take:
            picked.append(i)
            mark = Mark(t, s.phase, key)
    return picked, mark


# ------------------------------------------------------------------------ messages

def stamp_of(t: float):
    from builtin_interfaces.msg import Time
    sec, nsec = divmod(round(t * 1e9), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


_STREAM_ROW = operator.attrgetter(*STREAM_FIELDS)


def sample_rows(samples, offset: float) -> np.ndarray:
    """(n, len(STREAM_FIELDS)) rows of samples, t shifted by offset."""
    rows = np.array(list(map(_STREAM_ROW, samples)), dtype=float)
    rows[:, 0] += offset
    return rows


def kinematics_msg(rows: np.ndarray) -> Float64MultiArray:
    n, w = rows.shape
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='sample', size=n, stride=n * w),
                      MultiArrayDimension(label=','.join(STREAM_FIELDS), size=w, stride=w)]
    data = array.array('d')          # rosidl takes an array('d') as it is; a list it checks
    data.frombytes(np.ascontiguousarray(rows, dtype=float).tobytes())   # element by element
    msg.data = data                                                    # twice (~0.5 us a row)
    return msg


def _joint_state(stamp, frame: str, names, pos, vel, eff) -> JointState:
    js = JointState()
    js.header.stamp = stamp
    js.header.frame_id = frame
    js.name = list(names)
    js.position = [float(v) for v in pos]
    js.velocity = [float(v) for v in vel]
    js.effort = [float(v) for v in eff]
    return js


def joint_msgs(s, t: float) -> tuple:
    """(/jumper/joint_states, {driver: /jumper/<driver>/extension}) of sample s at t."""
    stamp = stamp_of(t)
    js = _joint_state(stamp, FRAME, list(CORNERS) + ['base_z'], [s.theta] * 4 + [s.z],
                      [s.theta_dot] * 4 + [s.z_dot],
                      [s.m_tape] * 4 + [s.ground_force_per_foot])
    pairs = {'f1': (s.x1, s.x1_dot, s.f1_force), 'f2_left': (s.x2, s.x2_dot, s.f2_force),
             'f2_right': (s.x2, s.x2_dot, s.f2_force)}
    ext = {d: _joint_state(stamp, d, [d], [x], [v], [f]) for d, (x, v, f) in pairs.items()}
    return js, ext


def samples_msg(s, t: float, desc, fractions: tuple) -> JointState:
    """/jumper/samples of sample s at t: :data:`SAMPLE_NAMES` as named scalars."""
    pos = [float(getattr(s, a)) for _n, a, _r in SAMPLE_QUANTITIES]
    vel = [NAN if r is None else float(getattr(s, r)) for _n, _a, r in SAMPLE_QUANTITIES]
    force = float(eq15_contact_force(desc.eq15_factor, desc.masses.lumped, s.a_bottom,
                                     s.a_top))
    pos += [force, float(fractions[0]), float(fractions[1])]
    vel += [NAN, NAN, NAN]
    pos += [float(getattr(s, a)) for _n, a, _r in LATER_QUANTITIES]
    vel += [float(getattr(s, r)) for _n, _a, r in LATER_QUANTITIES]
    return _joint_state(stamp_of(t), FRAME, SAMPLE_NAMES, pos, vel, [NAN] * len(pos))


#: the keys of an engine event that /jumper/contact carries besides its time and phase
CONTACT_KEYS = ('z_dot', 'impact_loss', 'landing', 'ke_vertical', 'v_com')


def contact_msg(event: dict, offset: float) -> DiagnosticStatus:
    """/jumper/contact of an engine event (a liftoff, hop or touchdown) at engine time
    ``event['t']``: name = the event, message = its phase, values t_s (node time) and the
    :data:`CONTACT_KEYS` it has (floats as repr, others lower case)."""
    st = DiagnosticStatus(level=DiagnosticStatus.OK, name=event['name'],
                          message=event['phase'], hardware_id='sim')
    st.values = [KeyValue(key='t_s', value=repr(event['t'] + offset)),
                 KeyValue(key='phase', value=event['phase'])] + [
        KeyValue(key=k, value=repr(float(event[k])) if isinstance(event[k], float)
                 else str(event[k]).lower()) for k in CONTACT_KEYS if k in event]
    return st


def _marker(ns: str, ident: int, kind: int, width: float) -> Marker:
    m = Marker()
    m.header.frame_id = FRAME
    m.ns, m.id, m.type, m.action = ns, ident, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = width
    m.color.a = 1.0
    return m


class MarkerFrames:
    """The structure at a sample (the beam's own outline where the sample carries one, else
    the pseudo-rigid shape of theta; actuators coloured by fraction),
    the ground and the centre of mass, in the y-z plane of frame ``jumper``: one
    LINE_LIST marker per part (namespaces tape, leaf, feet, f1, f2, ground) and a sphere
    (com), always the same ids. Converting a Marker for publishing costs ~35 us plus
    ~2.5 us a point (a per-vertex colour ~10 us), so parts rather than strips are markers
    and colours are per marker; the MarkerArray is built once and refilled per frame
    (publishing serializes it at once)."""

    def __init__(self, g):
        self.g = g
        self.array = None

    @staticmethod
    def _fill(m: Marker, seg) -> None:
        """m's points at the (y, z) of seg: the Points of the last frame refilled where
        their number is the same (a new Point costs ~1.7 us, refilling one ~0.4 us: the
        publish before has serialized them)."""
        pts = m.points
        if len(pts) != len(seg):
            m.points = [Point(x=0.0, y=float(py), z=float(pz)) for py, pz in seg]
            return
        for p, (py, pz) in zip(pts, seg):
            p.y = float(py)
            p.z = float(pz)

    @staticmethod
    def parts(lines) -> dict:
        """{part: (segment end points [(y, z), ...], rgb, width)} of structure lines."""
        out = {}
        for part, pts, rgb, width in lines:
            seg = [p for a, b in itertools.pairwise(pts) for p in (a, b)]
            if part in out:
                out[part][0].extend(seg)
            else:
                out[part] = (seg, rgb, width)
        return out

    def __call__(self, s, t: float, fractions: tuple) -> MarkerArray | None:
        """The frame of sample s at node time t; None where the sample has no
        pseudo-rigid configuration (theta NaN)."""
        if s.shape is not None:                 # the model's own outline (the beam)
            lines = beam_lines(s.shape(), *fractions)
        elif not math.isfinite(s.theta):
            return None
        else:
            z = float(s.z) if math.isfinite(s.z) else 0.0
            lines = structure_lines(self.g, float(s.theta), z, *fractions)
        lines.append(('ground', ground_line(self.g), GROUND, 0.001))
        parts = self.parts(lines)
        if self.array is None:
            items = [_marker(part, k, Marker.LINE_LIST, width)
                     for k, (part, (_seg, _rgb, width)) in enumerate(parts.items())]
            items.append(_marker('com', len(items), Marker.SPHERE, 0.006))
            self.array = MarkerArray(markers=items)
        stamp = stamp_of(t)
        items = self.array.markers
        for m, (seg, rgb, _w) in zip(items, parts.values()):
            m.header.stamp = stamp
            m.color.r, m.color.g, m.color.b = (float(c) for c in rgb)
            self._fill(m, seg)
        com = items[-1]
        com.header.stamp = stamp
        com.color.r, com.color.g, com.color.b = COM
        com.pose.position.z = float(s.z_com) if math.isfinite(s.z_com) else 0.0
        com.action = Marker.ADD if math.isfinite(s.z_com) else Marker.DELETE
        return self.array


# ------------------------------------------------------------------------ publishers

class VizGrid:
    """The stream's visualisation grids (pure: no rclpy): the joint-state / samples grid
    (:func:`grid_select`), and two grids thinned from it: the markers' to
    ``marker_rate_hz`` (0 = no markers) and the extensions' to ``extension_rate_hz``; their
    marks carried from call to call."""

    def __init__(self, dense_period: float, rest_period: float, flight_period: float,
                 marker_rate_hz: float, shaped: bool = False,
                 extension_rate_hz: float = math.inf):
        self.dense_period, self.rest_period = dense_period, rest_period
        self.flight_period, self.marker_rate_hz = flight_period, marker_rate_hz
        self.extension_rate_hz = extension_rate_hz
        self.shaped = shaped                    # pick only samples with the model's outline
        self.mark: Mark | None = None           # the joint-state / samples grid
        self.marker_mark: Mark | None = None    # the (thinner) marker grid
        self.extension_mark: Mark | None = None  # the (thinner) extension grid

    def select(self, samples, offset: float) -> list:
        """[(index into samples, marked, extended)] of the samples on the grid, in order;
        ``marked``: a marker frame too, ``extended``: the extensions too. Times are
        ``s.t + offset``."""
        picked, self.mark = grid_select(samples, offset, self.mark, self.dense_period,
                                        self.rest_period, flight_period=self.flight_period,
                                        shaped=self.shaped)
        on_grid = [samples[i] for i in picked]
        marked, self.marker_mark = self._thin(on_grid, offset, self.marker_mark,
                                              self.marker_rate_hz)
        extended, self.extension_mark = self._thin(on_grid, offset, self.extension_mark,
                                                   self.extension_rate_hz)
        return [(i, k in marked, k in extended) for k, i in enumerate(picked)]

    def _thin(self, on_grid, offset: float, mark, rate_hz: float) -> tuple:
        """(positions in on_grid no closer than 1 / rate_hz in the dynamic phases, the new
        mark); rate_hz 0: none."""
        if not on_grid or rate_hz <= 0.0:
            return set(), mark
        if rate_hz == math.inf:
            return set(range(len(on_grid))), mark
        cap = 1.0 / rate_hz
        sub, mark = grid_select(on_grid, offset, mark, max(self.dense_period, cap),
                                self.rest_period, flight_period=max(self.flight_period, cap))
        return set(sub), mark


def grid_messages(s, t: float, desc, fractions: tuple, frames: MarkerFrames,
                  marked: bool, extended: bool = True) -> list:
    """[(topic, message)] of one sample on the grid at node time t: joint states, if
    ``extended`` the three extensions, /jumper/samples and, if ``marked``, the marker
    frame."""
    js, ext = joint_msgs(s, t)
    out = [('/jumper/joint_states', js)]
    if extended:
        out += [(f'/jumper/{d}/extension', m) for d, m in ext.items()]
    out.append(('/jumper/samples', samples_msg(s, t, desc, fractions)))
    if marked:
        arr = frames(s, t, fractions)
        if arr is not None:
            out.append(('/jumper/markers', arr))
    return out


class SimOutputs:
    """The publishers of the simulator's sample outputs on their grids (:class:`VizGrid`)."""

    def __init__(self, node, desc, geometry, dense_period: float, rest_period: float,  # noqa: PLR0917
                 marker_rate_hz: float, flight_period: float, shaped: bool = False,
                 extension_rate_hz: float = math.inf):
        self.desc, self.geometry = desc, geometry
        self.grid = VizGrid(dense_period, rest_period, flight_period, marker_rate_hz, shaped,
                            extension_rate_hz)
        qos = qos_stream()       # reliable, deep: at r = 0 bursts of a snap reach a recorder
        self.pub_kin = node.create_publisher(Float64MultiArray, '/jumper/kinematics', qos)
        topics = {'/jumper/joint_states': JointState, '/jumper/samples': JointState,
                  '/jumper/markers': MarkerArray}
        topics.update({f'/jumper/{d}/extension': JointState for d in DRIVERS})
        self.pubs = {name: node.create_publisher(kind, name, qos)
                     for name, kind in topics.items()}
        self.frames = MarkerFrames(geometry)

    def publish(self, samples, offset: float, fractions) -> None:
        """Publish samples (one phase, node time = s.t + offset); ``fractions(t)`` gives
        (xi_f1, xi_f2) at node time t (the heaters' exact law)."""
        self.pub_kin.publish(kinematics_msg(sample_rows(samples, offset)))
        for i, marked, extended in self.grid.select(samples, offset):
            s = samples[i]
            t = s.t + offset
            for topic, msg in grid_messages(s, t, self.desc, fractions(t), self.frames,
                                            marked, extended):
                self.pubs[topic].publish(msg)
