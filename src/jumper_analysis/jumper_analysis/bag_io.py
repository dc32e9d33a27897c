"""Bag reading and writing shared by the recorder, the player and analyze_bag (no rclpy here).

Every bag of the project is a rosbag2 directory, metadata version 9, one MCAP file, CDR,
written by rosbags (``Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)``, typestore
``Stores.ROS2_JAZZY``) with the publisher's offered QoS stored per connection.

Writing: :class:`BagWriter` wraps the rosbags writer so that an I/O error (full disk, file
size limit) in the middle of a run loses only the messages of the chunk being written: the
MCAP file is cut back to the end of the last complete chunk, the counters are rolled back to
that chunk and the summary and ``metadata.yaml`` are written, so what was written stays a
readable bag whose counts agree with its metadata. A small ballast file, removed on error,
keeps room for that summary on a disk that filled up.

Reading: :func:`open_bag` / :func:`read_messages` refuse, with one :class:`BagError` line
naming the file, a bag that is missing, truncated, garbled, or whose per-topic message
counts disagree with its ``metadata.yaml`` (the counts are checked by reading every message,
not by trusting the summary).
"""
from __future__ import annotations

import contextlib
import json
import os
import struct
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Topic of the simulator's kinematic stream and of its run description.
KINEMATICS_TOPIC = '/jumper/kinematics'
SIM_INFO_TOPIC = '/jumper/sim/info'
SAMPLES_TOPIC = '/jumper/samples'
JUMP_TOPIC = '/jumper/jump'
BALLAST_NAME = '.ballast'
BALLAST_BYTES = 256 * 1024
COMPRESSIONS = ('none', 'zstd')
INFINITE_SEC = 2147483647
INFINITE_NSEC = 4294967295


class BagError(Exception):
    """A bag that cannot be used; str() is one line naming the file."""


_TYPESTORE = None


def typestore():
    """The rosbags Jazzy typestore (built once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# ---------------------------------------------------------------------------------- QoS

@dataclass(frozen=True)
class QosSpec:
    """The parts of a QoS profile the project stores and replays (rmw enum values)."""
    history: int = 1          # 1 KEEP_LAST, 2 KEEP_ALL
    depth: int = 10
    reliability: int = 1      # 1 RELIABLE, 2 BEST_EFFORT
    durability: int = 2       # 1 TRANSIENT_LOCAL, 2 VOLATILE
    liveliness: int = 1       # 1 AUTOMATIC

    @property
    def transient_local(self) -> bool:
        return self.durability == 1

    @property
    def best_effort(self) -> bool:
        return self.reliability == 2


def _qostime(ns):
    from rosbags.interfaces import QosTime
    if ns >= INFINITE_SEC * 10**9:
        return QosTime(INFINITE_SEC, INFINITE_NSEC)
    return QosTime(int(ns // 10**9), int(ns % 10**9))


def to_rosbags_qos(spec: QosSpec, *, deadline_ns=0, lifespan_ns=0, lease_ns=0):
    """rosbags ``Qos`` of a :class:`QosSpec` (0 durations = 'infinite' as rmw reports it)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    infinite = QosTime(INFINITE_SEC, INFINITE_NSEC)
    return Qos(history=QosHistory(spec.history), depth=int(spec.depth),
               reliability=QosReliability(spec.reliability),
               durability=QosDurability(spec.durability),
               deadline=_qostime(deadline_ns) if deadline_ns else infinite,
               lifespan=_qostime(lifespan_ns) if lifespan_ns else infinite,
               liveliness=QosLiveliness(spec.liveliness),
               liveliness_lease_duration=_qostime(lease_ns) if lease_ns else infinite,
               avoid_ros_namespace_conventions=False)


def from_rosbags_qos(qos) -> QosSpec:
    return QosSpec(history=qos.history.value, depth=int(qos.depth),
                   reliability=qos.reliability.value, durability=qos.durability.value,
                   liveliness=qos.liveliness.value)


# ------------------------------------------------------------------------------ writing

class BagWriter:
    """A rosbags MCAP v9 writer that survives I/O errors with a readable, consistent bag.

    ``add(topic, msgtype, qos_profiles)`` returns a connection; ``write(conn, t_ns, raw)``
    appends a CDR message; ``close()`` finishes the bag. After an ``OSError`` in ``write``
    the writer is ``failed`` (the error is re-raised once); ``close()`` then saves what the
    last complete chunk held. ``counts`` are the per-topic messages that are in the bag.
    """

    def __init__(self, path, *, ballast: bool = True, compression: str = 'none',
                 chunk_interval_s: float = 0.0):
        from rosbags.rosbag2 import StoragePlugin, Writer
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
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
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
        self._storage = self._writer.storage
        self._conns = {}
        self.failed: OSError | None = None
        self.closed = False
        self._snapshot()
        # observe chunk closes to keep a consistent rollback point
        orig_close_chunk = self._storage.close_chunk

        def close_chunk():
            orig_close_chunk()
            self._storage.bio.flush()
            self._snapshot()
            self._chunk_opened = None
        self._storage.close_chunk = close_chunk

    # rollback point: file offset after the last complete chunk, and the counters then
    def _snapshot(self):
        s, _w = self._storage, self._writer
        # (the storage counters already include the message that closed the chunk; the
        # writer's are updated after storage.write returns)
        self._good = {'offset': s.bio.tell(), 'chunks': len(s.chunks),
                          'stats': dict(s.channel_stats), 'counts': dict(s.channel_stats),
                          'mst': s.message_start_time, 'met': s.message_end_time,
                          'mint': s.message_start_time, 'maxt': s.message_end_time}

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
            self._writer.write(conn, int(t_ns), bytes(raw))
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
            self._storage.close_chunk()
        except OSError as exc:
            self.failed = exc
            raise

    @property
    def bytes_written(self) -> int:
        """Bytes of the MCAP file so far (closed chunks; the pending one is in memory)."""
        return self._storage.bio.tell()

    @property
    def counts(self) -> dict:
        src = self._good['counts'] if self.failed is not None else self._writer.counts
        return {c.topic: src.get(c.id, 0) for c in self._conns.values()}

    def _rollback(self):
        """Cut the file back to the last complete chunk and restore the counters."""
        s, w, g = self._storage, self._writer, self._good
        from collections import defaultdict
        from io import BytesIO

        from rosbags.rosbag2.storage_mcap import PendingChunk
        old = s.bio
        fd = None
        with contextlib.suppress(Exception):
            fd = os.dup(old.fileno())
        with contextlib.suppress(Exception):
            os.close(old.fileno())   # drop the unflushed buffer: close() below cannot flush
        with contextlib.suppress(Exception):
            old.close()
        if fd is None:
            raise OSError(f'{self.path}: lost the bag file handle')
        os.ftruncate(fd, g['offset'])
        nb = os.fdopen(fd, 'r+b')
        nb.seek(g['offset'])
        s.bio = nb
        del s.chunks[g['chunks']:]
        s.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        s.channel_stats = dict(g['stats'])
        for cid in list(s.channel_stats):
            s.channel_stats.setdefault(cid, 0)
        for c in self._conns.values():
            s.channel_stats.setdefault(c.id, 0)
        s.message_start_time, s.message_end_time = g['mst'], g['met']
        w.counts.clear()
        w.counts.update({c.id: g['counts'].get(c.id, 0) for c in self._conns.values()})
        w.min_timestamp, w.max_timestamp = g['mint'], g['maxt']

    def close(self) -> dict:
        """Finish the bag (after a failure: what the last complete chunk held); counts."""
        if self.closed:
            return self.counts
        if self._ballast is not None:
            with contextlib.suppress(OSError):
                self._ballast.unlink()
            self._ballast = None
        if self.failed is not None:
            self._rollback()
        try:
            self._writer.close()
        except OSError as exc:
            if self.failed is None:
                self.failed = exc
                self._rollback()
                self._writer.storage = self._storage
                self._writer.close()
            else:
                raise
        self.closed = True
        return self.counts

    def _abort_quietly(self):
        with contextlib.suppress(Exception):
            self._writer.abort()


# ------------------------------------------------------------------------------ reading

@dataclass
class TopicInfo:
    name: str
    msgtype: str
    count: int                 # from metadata.yaml
    qos: list                  # rosbags Qos


@dataclass
class Bag:
    """A validated bag, read in ONE pass (:mod:`jumper_analysis.mcap_scan`): metadata,
    the data section and the summary checked against each other. ``messages``: topic ->
    [(t_ns, raw CDR)] of the topics asked for with ``keep``."""
    path: Path
    topics: dict               # name -> TopicInfo
    counts: dict               # name -> messages actually read
    start_ns: int
    end_ns: int
    messages: dict = field(default_factory=dict)
    file: Path | None = None
    size: int = 0
    chunks: int = 0
    compression: tuple = ()

    def decoded(self, topic) -> list:
        """[(t_ns, msg)] of a kept topic, decoded by rosbags (by the mcap-ros2 decoder
        where rosbags cannot: rclpy-serialized JointState with an empty last array)."""
        raws = self.messages.get(topic, [])
        if not raws:
            return []
        msgtype = self.topics[topic].msgtype
        try:
            return [(t, deserialize(raw, msgtype)) for t, raw in raws]
        except Exception:  # noqa: BLE001 (any rosbags decoding failure: second decoder)
            from mcap.records import Schema
            from mcap_ros2.decoder import DecoderFactory
            schema = Schema(id=1, name=msgtype, encoding='ros2msg',
                            data=typestore().generate_msgdef(msgtype, ros_version=2)[0].encode())
            decode = DecoderFactory().decoder_for('cdr', schema)
            return [(t, decode(raw)) for t, raw in raws]

    def in_time_order(self, topics) -> list:
        return time_ordered(self.messages, topics)


def time_ordered(messages: dict, topics) -> list:
    """[(t_ns, topic, raw)] of ``topics`` of {topic: [(t, raw)]}, by time (stable)."""
    out = [(t, name, raw) for name in topics for t, raw in messages.get(name, [])]
    out.sort(key=lambda m: m[0])
    return out


def _one_line(exc) -> str:
    return ' '.join(str(exc).split()) or type(exc).__name__


def bag_dir(path) -> Path:
    path = Path(path)
    return path.parent if path.is_file() and path.suffix == '.mcap' else path


def _bag_file(path: Path) -> Path:
    files = sorted(path.glob('*.mcap'))
    return files[0] if len(files) == 1 else path


def read_metadata(path) -> dict:
    """metadata.yaml of a bag directory as a dict (PyYAML's C loader); BagError."""
    import yaml
    meta = bag_dir(path) / 'metadata.yaml'
    if not meta.is_file():
        raise BagError(f'{meta}: missing (not a rosbag2 bag, or the recorder did not '
                       f'close it: try bag_info --recover)')
    try:
        info = yaml.load(meta.read_text(), Loader=yaml.CSafeLoader)['rosbag2_bagfile_information']
        info['topics_with_message_count'] = list(info['topics_with_message_count'])
        for t in info['topics_with_message_count']:
            int(t['message_count']), str(t['topic_metadata']['name'])
        return info
    except Exception as exc:  # noqa: BLE001 (any parse failure = bad metadata)
        raise BagError(f'{meta}: garbled metadata: {_one_line(exc)}') from None


def qos_list(profiles: list) -> list:
    """rosbags Qos of metadata.yaml's offered_qos_profiles (version 9 dicts). rosbags'
    parse_qos does the same, but importing rosbags.rosbag2 for it costs more than reading
    a demo bag; names it does not know become UNKNOWN as there."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def enum(cls, value):
        if isinstance(value, int):
            return cls(value)
        return cls.__members__.get(str(value).upper(), cls.UNKNOWN)

    def time_(d):
        return QosTime(int(d['sec']), int(d['nsec']))
    return [Qos(history=enum(QosHistory, p['history']), depth=int(p['depth']),
                reliability=enum(QosReliability, p['reliability']),
                durability=enum(QosDurability, p['durability']),
                deadline=time_(p['deadline']), lifespan=time_(p['lifespan']),
                liveliness=enum(QosLiveliness, p['liveliness']),
                liveliness_lease_duration=time_(p['liveliness_lease_duration']),
                avoid_ros_namespace_conventions=bool(
                    p.get('avoid_ros_namespace_conventions', False)))
            for p in profiles]


def open_bag(path, *, check_counts: bool = True, keep=(), progress=None) -> Bag:
    """Open and validate a bag directory (or its .mcap file) in one pass: every record of
    the MCAP read by :func:`mcap_scan.scan` (an implementation of the MCAP spec apart
    from rosbags' reader), the per-topic counts of the data section equal to the summary's
    statistics and to metadata.yaml; the raw messages of ``keep`` (topic names; None: all)
    are kept.
    Raises :class:`BagError` (one line naming the file)."""
    from . import mcap_scan
    path = bag_dir(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    info = read_metadata(path)
    files = [path / f for f in info.get('relative_file_paths') or []]
    if len(files) != 1 or not files[0].is_file():
        raise BagError(f'{path}: metadata.yaml names {len(files)} file(s) '
                       f'{[str(f.name) for f in files]}; one existing .mcap expected')
    try:
        topics = {}
        for t in info['topics_with_message_count']:
            md = t['topic_metadata']
            topics[md['name']] = TopicInfo(md['name'], md['type'], int(t['message_count']),
                                           qos_list(md.get('offered_qos_profiles') or []))
    except Exception as exc:  # noqa: BLE001 (any parse failure = bad metadata)
        raise BagError(f'{path / "metadata.yaml"}: garbled metadata: '
                       f'{_one_line(exc)}') from None
    try:
        scan = mcap_scan.scan(files[0], keep=None if keep is None else set(keep),
                              progress=progress)
    except (mcap_scan.ScanError, OSError, ValueError) as exc:
        raise BagError(f'{files[0]}: truncated or garbled bag: {_one_line(exc)}') from None
    types = {ch.topic: ch.msgtype for ch in scan.channels.values()}
    for name, ti in topics.items():
        if name in types and types[name] != ti.msgtype:
            raise BagError(f'{files[0]}: {name} is {types[name]} in the MCAP, '
                           f'{ti.msgtype} in metadata.yaml')
    if check_counts:
        names = set(topics) | set(scan.counts)
        bad = [f'{n} metadata {topics[n].count if n in topics else 0} read '
               f'{scan.counts.get(n, 0)}' for n in sorted(names)
               if (topics[n].count if n in topics else 0) != scan.counts.get(n, 0)]
        if bad:
            raise BagError(f'{files[0]}: message counts disagree with metadata.yaml '
                           f'({"; ".join(bad)})')
    counts = {n: c for n, c in scan.counts.items() if c}
    return Bag(path=path, topics=topics, counts=counts, start_ns=scan.start_ns or 0,
               end_ns=scan.end_ns or 0, messages=scan.kept, file=files[0], size=scan.size,
               chunks=scan.chunks, compression=tuple(sorted(scan.compression)))


def read_messages(path, topics=None):
    """(topic, msgtype, t_ns, raw bytes) of a bag in time order, read by rosbags' Reader
    (no validation: call :func:`open_bag` for that). ``topics``: None for all."""
    from rosbags.rosbag2 import Reader
    path = bag_dir(path)
    try:
        with Reader(path) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            if not conns:
                return
            for conn, t, raw in reader.messages(connections=conns):
                yield conn.topic, conn.msgtype, t, raw
    except BagError:
        raise
    except Exception as exc:  # noqa: BLE001 (any reader failure = bad bag)
        raise BagError(f'{_bag_file(path)}: truncated or garbled bag: {_one_line(exc)}') from None


def deserialize(raw, msgtype):
    return typestore().deserialize_cdr(raw, msgtype)


def serialize(msg, msgtype):
    return typestore().serialize_cdr(msg, msgtype)


# ------------------------------------------------------------- project-specific content

def _f64_array_rows(raw: bytes):
    """(dims [(label, size, stride)], data_offset, float64 data) of a CDR
    std_msgs/Float64MultiArray: a second decoder beside rosbags' (numpy, no per-value
    Python objects), checked against it by :func:`rows_of_messages`."""
    endian = '<' if raw[1] == 1 else '>'
    u32 = struct.Struct(endian + 'I')
    off = 4

    def align(o, n):
        return o + (-(o - 4)) % n
    (ndim,) = u32.unpack_from(raw, off)
    off += 4
    dims = []
    for _ in range(ndim):
        (n,) = u32.unpack_from(raw, off)
        label = bytes(raw[off + 4:off + 4 + n - 1]).decode('utf-8')
        off = align(off + 4 + n, 4)
        size, stride = struct.unpack_from(endian + 'II', raw, off)
        off += 8
        dims.append((label, size, stride))
    (data_offset,) = u32.unpack_from(raw, off)
    (count,) = u32.unpack_from(raw, off + 4)
    off = align(off + 8, 8)
    if off + 8 * count > len(raw):
        raise ValueError('float64 data runs past the message')
    data = np.frombuffer(raw, dtype=endian + 'f8', count=count, offset=off)
    return dims, data_offset, data


def rows_of_messages(raws, fields, where='bag', cross_check=256) -> np.ndarray:
    """All /jumper/kinematics rows of raw messages [(t, raw)], (n, len(fields)), in
    stream order. The label of dim[1] must name exactly ``fields`` (else BagError).
    ``cross_check`` messages spread over the stream (all when fewer) are also decoded by
    rosbags and must agree bit for bit."""
    label = ','.join(fields)
    chunks = []
    step = max(1, len(raws) // cross_check) if cross_check else 0
    for i, (_t, raw) in enumerate(raws):
        try:
            dims, data_offset, data = _f64_array_rows(raw)
        except (ValueError, struct.error, UnicodeDecodeError) as exc:
            raise BagError(f'{where}: garbled {KINEMATICS_TOPIC} message: '
                           f'{_one_line(exc)}') from None
        data = data[data_offset:]
        if step and (i % step == 0 or i == len(raws) - 1):
            ref = deserialize(raw, 'std_msgs/msg/Float64MultiArray')
            if not np.array_equal(np.asarray(ref.data)[ref.layout.data_offset:], data,
                                  equal_nan=True):
                raise BagError(f'{where}: {KINEMATICS_TOPIC} message {i} decodes '
                               f'differently in rosbags')
        if len(dims) >= 2:
            if dims[1][0] != label:
                raise BagError(f'{where}: {KINEMATICS_TOPIC} columns '
                               f'{dims[1][0]!r} are not {label!r}')
            n, m = int(dims[0][1]), int(dims[1][1])
        else:
            m = len(fields)
            n = data.size // m
        if m != len(fields) or data.size < n * m:
            raise BagError(f'{where}: {KINEMATICS_TOPIC} message of '
                           f'{data.size} values does not hold {n} x {len(fields)}')
        chunks.append(data[:n * m].reshape(n, m))
    if not chunks:
        return np.zeros((0, len(fields)))
    rows = np.vstack(chunks)
    if not np.all(np.isfinite(rows)):
        raise BagError(f'{where}: garbled bag: non-finite values in {KINEMATICS_TOPIC}')
    return rows


def kinematics_rows(path, fields) -> np.ndarray:
    """All /jumper/kinematics rows of a bag (validated, one pass)."""
    bag = open_bag(path, keep=[KINEMATICS_TOPIC])
    return rows_of_messages(bag.messages.get(KINEMATICS_TOPIC, []), fields, bag.file)


def sample_series(bag: Bag, names, field: str = 'position') -> dict:
    """name -> (times s, values) of quantities of /jumper/samples (the simulator's named
    scalars at their sample stamps; ``field`` 'velocity': their rates), for the ``names``
    the bag has; {} without the topic."""
    msgs = bag.decoded(SAMPLES_TOPIC)
    if not msgs:
        return {}
    have = list(msgs[0][1].name)
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in msgs])
    return {n: (t, np.array([getattr(m, field)[have.index(n)] for _, m in msgs],
                            dtype=float))
            for n in names if n in have}


def sim_infos_of(bag: Bag) -> list:
    """The JSON objects of every kept /jumper/sim/info message, in bag order."""
    out = []
    for _t, msg in bag.decoded(SIM_INFO_TOPIC):
        try:
            info = json.loads(msg.data)
        except ValueError as exc:
            raise BagError(f'{bag.file}: {SIM_INFO_TOPIC} is not JSON: {exc}') from None
        if isinstance(info, dict):
            out.append(info)
    return out


def diagnostic_values_of(bag: Bag, topic=JUMP_TOPIC):
    """Key/values of the last kept DiagnosticStatus on ``topic`` (floats where they
    parse), or None."""
    msgs = bag.decoded(topic)
    return key_values(msgs[-1][1]) if msgs else None


def diagnostic_values(path, topic=JUMP_TOPIC):
    """Key/values of the last DiagnosticStatus on ``topic`` of a bag."""
    return diagnostic_values_of(open_bag(path, keep=[topic]), topic)


def key_values(msg) -> dict:
    """KeyValues of a DiagnosticStatus (rclpy or rosbags message) as a dict, floats where
    they parse: the one reader of /jumper/jump, live or from a bag."""
    out = {}
    for kv in msg.values:
        try:
            out[kv.key] = float(kv.value)
        except ValueError:
            out[kv.key] = kv.value
    return out


def series(path, topic):
    """Decoded messages of one topic of a bag: list of (t_ns, msg)."""
    return open_bag(path, keep=[topic]).decoded(topic)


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
    from jumper_sim_node.trajectory import STREAM_FIELDS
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


def mcap_counts(path) -> dict:
    """Per-topic counts by the independent ``mcap`` + ``mcap-ros2-support`` readers, every
    message DECODED (dev requirement; raises BagError naming the file on any failure)."""
    from mcap.reader import make_reader  # ImportError passes through
    from mcap_ros2.decoder import DecoderFactory
    path = Path(path)
    f = path if path.is_file() else _bag_file(path)
    counts = Counter()
    try:
        with open(f, 'rb') as fh:
            reader = make_reader(fh, validate_crcs=True, decoder_factories=[DecoderFactory()])
            for _schema, channel, _message, decoded in reader.iter_decoded_messages():
                assert decoded is not None
                counts[channel.topic] += 1
    except Exception as exc:  # noqa: BLE001 (any reader failure = bad bag)
        raise BagError(f'{f}: mcap reader: {_one_line(exc)}') from None
    return dict(counts)
