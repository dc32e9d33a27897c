"""Bag writing: :class:`BagWriter`, the rosbags MCAP v9 writer of the recorder and bag_info
that survives I/O errors with a readable, consistent bag (on rosbags' public API and the
pinned subclass of :mod:`jumper_analysis.bags.chunked`; see :mod:`jumper_analysis.bags.read`
for the conventions), and the writers of synthetic bags for tests and offline runs."""
from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path

import numpy as np

from jumper_analysis.bags.read import (
    BALLAST_BYTES,
    BALLAST_NAME,
    COMPRESSIONS,
    JUMP_TOPIC,
    KINEMATICS_TOPIC,
    SIM_INFO_TOPIC,
    BagError,
    QosSpec,
    serialize,
    to_rosbags_qos,
    typestore,
)

# ------------------------------------------------------------------------------ writing

class BagWriter:
    """A rosbags MCAP v9 writer that survives I/O errors with a readable, consistent bag.

    ``add(topic, msgtype, qos_profiles)`` returns a connection; ``write(conn, t_ns, raw)``
    appends a CDR message; ``close()`` finishes the bag. Every closed chunk is flushed to
    the file (:mod:`jumper_analysis.bags.chunked`), with ``chunk_interval_s`` > 0 at least
    that often: a killed process loses the open chunk only. After an ``OSError`` in
    ``write`` the writer is ``failed`` (the error is re-raised once); ``close()`` then saves
    what the last complete chunk held. ``counts`` are the per-topic messages that are in
    the bag, ``on_disk`` those of the complete chunks.
    """

    def __init__(self, path, *, ballast: bool = True, compression: str = 'none',
                 chunk_interval_s: float = 0.0):
        from jumper_analysis.bags.chunked import ChunkedWriter
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(f'compression must be one of {", ".join(COMPRESSIONS)}, '
                           f'got {compression!r}')
        parent = self.path.parent
        if not parent.is_dir():
            try:
                parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BagError(f'{parent}: cannot create output directory: '
                               f'{exc.strerror or exc}') from None
        if not os.access(parent, os.W_OK | os.X_OK):
            raise BagError(f'{parent}: output directory is not writable')
        self._writer = ChunkedWriter(self.path)
        if compression == 'zstd':      # MCAP chunk compression (rosbag2's "storage" mode)
            from rosbags.rosbag2 import CompressionFormat, CompressionMode
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.chunk_interval_s = float(chunk_interval_s)
        self._chunk_opened = None
        try:
            self._writer.open()
        except Exception as exc:  # noqa: BLE001
            raise BagError(f'{self.path}: cannot open bag for writing: {exc}') from None
        self._ballast = None
        if ballast:
            b = self.path / BALLAST_NAME
            try:
                with open(b, 'wb') as fh:
                    fh.write(b'\0' * BALLAST_BYTES)
                    fh.flush()
                    os.fsync(fh.fileno())
                self._ballast = b
            except OSError as exc:
                self._abort_quietly()
                raise BagError(f'{self.path}: cannot write (disk full?): '
                               f'{exc.strerror or exc}') from None
        self.storage = self._writer.storage    # its file side (ChunkedMcapStorage)
        self._conns = {}
        self.failed: OSError | None = None
        self.closed = False

    def add(self, topic: str, msgtype: str, qos_profiles=()):
        """Connection for ``topic`` (``msgtype`` like 'std_msgs/msg/String'); rosbags Qos list."""
        if topic in self._conns:
            return self._conns[topic]
        conn = self._writer.add_connection(topic, msgtype, typestore=typestore(),
                                           offered_qos_profiles=list(qos_profiles))
        self._conns[topic] = conn
        return conn

    def write(self, conn, t_ns: int, raw) -> None:
        """Append a message; with ``chunk_interval_s`` > 0 a chunk older than that (wall
        time) is closed, so that a killed process loses at most that much (the pending
        chunk lives in memory until it is closed)."""
        if self.failed is not None or self.closed:
            return
        try:
            if self._chunk_opened is None:
                self._chunk_opened = time.monotonic()
            mark = self.storage.mark
            self._writer.write(conn, int(t_ns), bytes(raw))
            if self.storage.mark is not mark:     # the message filled the chunk: closed
                self._chunk_opened = None
        except OSError as exc:
            self.failed = exc
            raise
        self.tick()

    def tick(self) -> None:
        """Close the pending chunk once it is ``chunk_interval_s`` old (call it also when
        idle: a quiet topic's last messages then reach the disk too)."""
        if self.failed is not None or self.closed or self.chunk_interval_s <= 0 \
                or self._chunk_opened is None \
                or time.monotonic() - self._chunk_opened < self.chunk_interval_s:
            return
        try:
            self._writer.flush_chunk()
            self._chunk_opened = None
        except OSError as exc:
            self.failed = exc
            raise

    @property
    def bytes_written(self) -> int:
        """Bytes of the MCAP file so far (closed chunks; the pending one is in memory)."""
        return self.storage.mark.offset

    @property
    def on_disk(self) -> dict:
        """Per-topic messages of the complete chunks: what a kill now would leave."""
        return self._by_topic(self.storage.mark.counts)

    @property
    def counts(self) -> dict:
        return self._by_topic(self.storage.mark.counts if self.failed is not None
                              else self._writer.counts)

    def _by_topic(self, counts: dict) -> dict:
        return {c.topic: counts.get(c.id, 0) for c in self._conns.values()}

    def close(self) -> dict:
        """Finish the bag (after a failure: what the last complete chunk held); counts."""
        if self.closed:
            return self.counts
        if self._ballast is not None:
            with contextlib.suppress(OSError):
                self._ballast.unlink()
            self._ballast = None
        if self.failed is not None:
            self._writer.rollback()
        try:
            self._writer.close()
        except OSError as exc:
            if self.failed is not None or self._writer.storage is None:
                raise
            self.failed = exc
            self._writer.rollback()
            self._writer.close()
        self.closed = True
        return self.counts

    def _abort_quietly(self):
        with contextlib.suppress(Exception):
            self._writer.abort()


# --------------------------------------------------------- writing synthetic test bags

def float64_multiarray(rows, fields):
    """A std_msgs/Float64MultiArray (rosbags class) of stream rows."""
    ts = typestore()
    M = ts.types['std_msgs/msg/Float64MultiArray']
    L = ts.types['std_msgs/msg/MultiArrayLayout']
    D = ts.types['std_msgs/msg/MultiArrayDimension']
    rows = np.asarray(rows, dtype=float).reshape(-1, len(fields))
    n, m = rows.shape
    layout = L(dim=[D(label='sample', size=n, stride=n * m),
                    D(label=','.join(fields), size=m, stride=m)], data_offset=0)
    return M(layout=layout, data=rows.reshape(-1).copy())


def string_msg(text):
    return typestore().types['std_msgs/msg/String'](data=text)


def diagnostic_status(name, values: dict, message='', level=0):
    ts = typestore()
    KV = ts.types['diagnostic_msgs/msg/KeyValue']
    S = ts.types['diagnostic_msgs/msg/DiagnosticStatus']
    return S(level=level, name=name, message=message,
             hardware_id='jumper',
             values=[KV(key=k, value=repr(float(v)) if isinstance(v, float) else str(v))
                     for k, v in values.items()])


def clock_msg(t_ns):
    ts = typestore()
    Time = ts.types['builtin_interfaces/msg/Time']
    C = ts.types['rosgraph_msgs/msg/Clock']
    return C(clock=Time(sec=int(t_ns // 10**9), nanosec=int(t_ns % 10**9)))


def joint_state_msg(t_ns, names, positions):
    """sensor_msgs/JointState with every array filled (rosbags' CDR decoder needs that)."""
    ts = typestore()
    Time = ts.types['builtin_interfaces/msg/Time']
    H = ts.types['std_msgs/msg/Header']
    J = ts.types['sensor_msgs/msg/JointState']
    n = len(names)
    return J(header=H(stamp=Time(sec=int(t_ns // 10**9), nanosec=int(t_ns % 10**9)),
                      frame_id='jumper'),
             name=list(names), position=np.asarray(positions, dtype=float),
             velocity=np.zeros(n), effort=np.zeros(n))


def write_trajectory_bag(path, traj, info: dict, *, rows_per_msg: int = 10,
                         jump: dict | None = None) -> dict:
    """Write a bag of a Trajectory as the simulator streams it (tests, offline runs):
    /clock per message, /jumper/kinematics in messages of ``rows_per_msg`` rows,
    /jumper/sim/info (JSON, transient local) and, when given, /jumper/jump (transient
    local). Returns the per-topic counts written."""
    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    reliable = to_rosbags_qos(QosSpec(depth=1000))
    latched = to_rosbags_qos(QosSpec(depth=1, durability=1))
    w = BagWriter(path, ballast=False)
    c_clock = w.add('/clock', 'rosgraph_msgs/msg/Clock', [to_rosbags_qos(QosSpec(depth=1))])
    c_info = w.add(SIM_INFO_TOPIC, 'std_msgs/msg/String', [latched])
    c_kin = w.add(KINEMATICS_TOPIC, 'std_msgs/msg/Float64MultiArray', [reliable])
    rows = traj.stream_rows()
    w.write(c_info, 0, serialize(string_msg(json.dumps(info)), 'std_msgs/msg/String'))
    for i in range(0, len(rows), rows_per_msg):
        block = rows[i:i + rows_per_msg]
        t_ns = round(block[-1, 0] * 1e9)
        w.write(c_clock, t_ns, serialize(clock_msg(t_ns), 'rosgraph_msgs/msg/Clock'))
        w.write(c_kin, t_ns, serialize(float64_multiarray(block, STREAM_FIELDS),
                                       'std_msgs/msg/Float64MultiArray'))
    if jump is not None:
        c_jump = w.add(JUMP_TOPIC, 'diagnostic_msgs/msg/DiagnosticStatus', [latched])
        t_ns = round(rows[-1, 0] * 1e9)
        w.write(c_jump, t_ns, serialize(diagnostic_status('jump', jump),
                                        'diagnostic_msgs/msg/DiagnosticStatus'))
    return w.close()
