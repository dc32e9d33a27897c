"""Bag reading shared by the player, analyze_bag and bag_info, and the bag conventions of
the project (no rclpy here); writing is :mod:`jumper_analysis.bags.write`.

Every bag of the project is a rosbag2 directory, metadata version 9, one MCAP file, CDR,
written by rosbags (``Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)``, typestore
``Stores.ROS2_JAZZY``) with the publisher's offered QoS stored per connection.

Writing (:mod:`jumper_analysis.bags.write`): its ``BagWriter`` wraps the rosbags writer so
that an I/O error (full disk, file size limit) in the middle of a run loses only the
messages of the chunk being written: the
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

import functools
import struct
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumper_actuation.protocol.info import InfoError, SimInfo
from jumper_actuation.protocol.sync import key_numbers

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




@functools.cache
def typestore():
    """The rosbags Jazzy typestore (built once)."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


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
    from rosbags import interfaces as ri
    infinite = ri.QosTime(INFINITE_SEC, INFINITE_NSEC)
    return ri.Qos(history=ri.QosHistory(spec.history), depth=int(spec.depth),
                  reliability=ri.QosReliability(spec.reliability),
                  durability=ri.QosDurability(spec.durability),
                  deadline=_qostime(deadline_ns) if deadline_ns else infinite,
                  lifespan=_qostime(lifespan_ns) if lifespan_ns else infinite,
                  liveliness=ri.QosLiveliness(spec.liveliness),
                  liveliness_lease_duration=_qostime(lease_ns) if lease_ns else infinite,
                  avoid_ros_namespace_conventions=False)


def from_rosbags_qos(qos) -> QosSpec:
    return QosSpec(history=qos.history.value, depth=int(qos.depth),
                   reliability=qos.reliability.value, durability=qos.durability.value,
                   liveliness=qos.liveliness.value)


# ------------------------------------------------------------------------------ reading

@dataclass
class TopicInfo:
    name: str
    msgtype: str
    count: int                 # from metadata.yaml
    qos: list                  # rosbags Qos


@dataclass
class Bag:
    """A validated bag, read in ONE pass (:mod:`jumper_analysis.bags.mcap_scan`): metadata,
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


def refused(prog: str, exc: Exception, path) -> int:
    """The bag tools' refusal: one line ``prog: error: ...`` on stderr, a BagError as it
    is, an OSError with its file (else ``path``) and reason; returns the exit code 2."""
    if isinstance(exc, OSError):
        text = f'{exc.filename or path}: {exc.strerror or exc}'
    else:
        text = str(exc)
    print(f'{prog}: error: {text}', file=sys.stderr)
    return 2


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
    from jumper_analysis.bags import mcap_scan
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


def sim_infos_of(bag: Bag) -> tuple[list, list]:
    """(the :class:`SimInfo` of every kept /jumper/sim/info message, in bag order; one line
    for each message refused as the live nodes refuse it: ``SimInfo.from_json``)."""
    infos, refused = [], []
    for t_ns, msg in bag.decoded(SIM_INFO_TOPIC):
        try:
            infos.append(SimInfo.from_json(msg.data))
        except InfoError as exc:
            refused.append(f'{SIM_INFO_TOPIC} at {t_ns * 1e-9:.6f} s refused: {exc}')
    return infos, refused


def diagnostic_values_of(bag: Bag, topic=JUMP_TOPIC):
    """Key/values of the last kept DiagnosticStatus on ``topic`` (floats where they
    parse), or None."""
    msgs = bag.decoded(topic)
    return key_numbers(msgs[-1][1]) if msgs else None


def diagnostic_values(path, topic=JUMP_TOPIC):
    """Key/values of the last DiagnosticStatus on ``topic`` of a bag."""
    return diagnostic_values_of(open_bag(path, keep=[topic]), topic)


def series(path, topic):
    """Decoded messages of one topic of a bag: list of (t_ns, msg)."""
    return open_bag(path, keep=[topic]).decoded(topic)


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
