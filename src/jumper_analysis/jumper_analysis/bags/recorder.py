"""``ros2 run jumper_analysis recorder [--ros-args -p label:=run -p output_dir:=bags]``.

Node /jumper/recorder: records ``/clock`` and every ``/jumper/...`` topic but the liveness
heartbeats (``.../heartbeat``, see :func:`wanted`) into
``<output_dir>/<UTC time>_<label>/`` (rosbag2, metadata version 9, one MCAP file, CDR) with
rosbags, through :class:`jumper_analysis.bags.write.BagWriter`.

* Topics are discovered with ``get_topic_names_and_types`` on a timer (its period
  doubling up to ``DISCOVERY_MAX_S`` while no new topic appears) and subscribed raw
  (``raw=True``: the CDR bytes are stored untouched) with the message class imported from
  the type name. The subscription QoS matches what the publishers offer: transient local
  when every publisher is (so latched messages published before the recorder started are
  recorded), best effort when any publisher is, else reliable; KEEP_LAST with a deep queue.
  The offered QoS of the publishers (``get_publishers_info_by_topic``) is stored in the
  connection's ``offered_qos_profiles``; a publisher appearing later does not change it.
* Message time = simulation time: the ``header.stamp`` of messages whose first field is a
  ``std_msgs/Header`` (and the value of a /clock message), otherwise the latest /clock the
  recorder received (0 before the first). Per topic it is made monotone (never below the
  previous message of that topic).
* Callbacks only append to an in-memory queue; a dedicated thread writes the bag.
* Stop: SIGINT, SIGTERM or the ``/jumper/recorder/stop`` service (std_srvs/Trigger). The
  recorder then drains what DDS received before the stop (:meth:`RecorderNode.drained`: a
  topic is drained once it delivers a message received after the stop, or is quiet for
  ``drain_quiet_s``; at most ``drain_max_s``), closes the bag, logs the per-topic counts
  and prints ``bag: <path>``. A starved recorder runs behind the graph: a drain that ended
  on a wall-clock bound while the simulator still published once lost the landing's rows
  (no jump in the bag). Once every subscribed topic has a matched publisher it prints
  ``ready: <n> topics matched`` (what :func:`demo_recording` waits for).
* An output directory that cannot be written: one line on stderr, exit 2. An I/O error
  while recording (full disk): logged, writing stops, the bag is closed at once with what
  the last complete chunk held (readable, counts equal to metadata.yaml), exit 1 on stop.
* ``compression`` 'zstd' compresses the MCAP chunks; a chunk is closed (and flushed) at
  least every ``chunk_interval_s``, also while idle (the writer thread ticks), so a SIGKILL
  loses at most that much (``bag_info --recover`` gets the rest back);
  ``split_duration_s`` (sim time) / ``split_size_mb`` start the next, complete bag
  ``<bag>_partNNN`` (:class:`Split`). See docs/bags.md.
"""
from __future__ import annotations

import argparse
import queue
import signal
import struct
import sys
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import write as bag_write
from jumper_analysis.bags.read import BagError, QosSpec
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import (
    Param,
    ParameterError,
    declare_params,
    set_timer_period,
    split_ros_args,
)

DISCOVERY_MAX_S = 2.0      # wall s between discoveries once the topics are known
STOP_POLL_S = 0.5          # wall s between checks of a stop request while idle

PARAMS = (
    Param('label', 'run', 'suffix of the bag directory name', read_only=True),
    Param('output_dir', 'bags', 'directory that receives the bag', read_only=True),
    Param('discovery_period_s', 0.2, 'wall period of topic discovery (doubling up to '
          f'{DISCOVERY_MAX_S:g} s while no new topic appears)', low=0.01,
          read_only=True),
    Param('drain_quiet_s', 0.3, 'on stop: record until every topic has delivered what it '
          'received before the stop or is quiet this long', low=0.0, read_only=True),
    Param('drain_max_s', 10.0, 'on stop: record at most this long', low=0.0,
          read_only=True),
    Param('queue_depth', 10000, 'KEEP_LAST depth of every subscription', low=1,
          read_only=True),
    Param('compression', 'none', "MCAP chunk compression ('zstd': rosbag2's storage "
          'compression mode)', choices=bag_io.COMPRESSIONS, read_only=True),
    Param('chunk_interval_s', 1.0, 'close an MCAP chunk at least this often (wall s; 0: '
          'only at 1 MiB): what a SIGKILL can lose', low=0.0, read_only=True),
    Param('split_duration_s', 0.0, 'start the next bag <bag>_partNNN after this much sim '
          'time (0: never)', low=0.0, read_only=True),
    Param('split_size_mb', 0.0, 'start the next bag after this many MB of file (0: never)',
          low=0.0, read_only=True),
)
DESCRIPTION = ('Record /clock and every /jumper topic into <output_dir>/<UTC time>_<label>/ '
               '(rosbag2 v9 MCAP). Parameters (--ros-args -p name:=value): ' +
               '; '.join(f'{p.name} ({p.default!r}): {p.description}' for p in PARAMS) +
               '. Stop with SIGINT/SIGTERM or /jumper/recorder/stop.')


def bag_dir_name(label: str, now: datetime | None = None) -> str:
    now = now or datetime.now(UTC)
    safe = ''.join(c if (c.isalnum() or c in '-_.') else '_' for c in label) or 'run'
    return f'{now.strftime("%Y%m%dT%H%M%S")}_{now.microsecond // 1000:03d}Z_{safe}'


def wanted(topic: str) -> bool:
    """/clock and the graph's topics, but not the recorder's own nor the liveness
    heartbeats: they are wall-clock signs of life of the processes (meaningless on the sim
    time of a bag, and a replay of them would make a dead driver look alive to a live
    sequencer), and at rest they were a third of what the recorder received."""
    return (topic == '/clock' or topic.startswith('/jumper/')) and \
        not topic.startswith('/jumper/recorder/') and not topic.endswith('/heartbeat')


def stamp_ns(raw: bytes) -> int | None:
    """builtin_interfaces/Time at the start of a CDR message (Header.stamp, Clock.clock)."""
    if len(raw) < 12:
        return None
    fmt = '<iI' if raw[1] == 1 else '>iI'
    sec, nsec = struct.unpack_from(fmt, raw, 4)
    return sec * 1_000_000_000 + nsec


def offered_qos(infos) -> tuple[QosSpec, list]:
    """Subscription QoS compatible with every publisher, and their offered profiles
    (rosbags Qos) for the bag."""
    profiles, specs = [], []
    for info in infos:
        q = info.qos_profile
        spec = QosSpec(history=int(q.history), depth=int(q.depth),
                       reliability=int(q.reliability), durability=int(q.durability),
                       liveliness=int(q.liveliness))
        specs.append(spec)
        profiles.append(bag_io.to_rosbags_qos(
            spec, deadline_ns=q.deadline.nanoseconds, lifespan_ns=q.lifespan.nanoseconds,
            lease_ns=q.liveliness_lease_duration.nanoseconds))
    sub = QosSpec(
        history=1, depth=0,
        reliability=2 if any(s.best_effort for s in specs) else 1,
        durability=1 if specs and all(s.transient_local for s in specs) else 2)
    return sub, profiles


@dataclass(frozen=True)
class Split:
    """When to start the next bag: after ``duration_ns`` of sim time or ``size_bytes`` of
    file (0: never). The parts are ``<bag>``, ``<bag>_part001``, ... each a complete bag."""
    duration_ns: int = 0
    size_bytes: int = 0

    def due(self, writer: bag_write.BagWriter, first_t: int | None, t: int) -> bool:
        return bool((self.size_bytes and writer.bytes_written >= self.size_bytes) or
                    (self.duration_ns and first_t is not None
                     and t - first_t >= self.duration_ns))


def drained(topics, stop_ns: int, stop_mono: float, now: float, quiet_s: float) -> bool:
    """Whether a drain that began at a stop request (``stop_ns``: system clock ns,
    ``stop_mono``: monotonic s) is complete at ``now`` (monotonic s): each of ``topics``,
    (monotonic time of its last callback, that message's DDS reception time in ns), has
    delivered a message received after the request, or none for ``quiet_s`` since the later
    of its last callback and the request. A topic whose queue still holds messages from
    before the request delivers them at every spin, so it is neither."""
    return all(received_ns >= stop_ns or now - max(last_rx, stop_mono) >= quiet_s
               for last_rx, received_ns in topics)


def part_path(base: Path, k: int) -> Path:
    return base if k == 0 else base.with_name(f'{base.name}_part{k:03d}')


class BagThread(threading.Thread):
    """Writes queued (topic, t_ns, raw) items; ('__add__', topic, (type, qos)) adds one.
    ``new_writer(path)`` makes the writer of each part (see :class:`Split`)."""

    def __init__(self, new_writer, base: Path, log, split: Split = Split()):
        super().__init__(daemon=True, name='bag-writer')
        self.new_writer, self.base, self.log, self.split = new_writer, base, log, split
        self.paths = [base]
        self.writer = new_writer(base)
        self.q: queue.SimpleQueue = queue.SimpleQueue()
        self.conns = {}
        self.added = {}
        self.totals: dict = {}
        self.first_t = None
        self.dropped = 0
        self.error: str | None = None
        self.on_error = None

    def _next_part(self, t):
        for name, c in self.writer.close().items():
            self.totals[name] = self.totals.get(name, 0) + c
        path = part_path(self.base, len(self.paths))
        self.writer = self.new_writer(path)
        self.paths.append(path)
        self.conns = {n: self.writer.add(n, ty, q) for n, (ty, q) in self.added.items()}
        self.first_t = t
        self.log.info(f'split: recording to {path}')

    def run(self):
        while True:
            interval = self.writer.chunk_interval_s
            try:
                item = self.q.get(timeout=0.5 * interval if interval > 0 else None)
            except queue.Empty:
                item = ('__tick__', None, None)
            if item is None:
                break
            topic, t, payload = item
            if self.error is not None:
                if topic not in ('__add__', '__tick__'):
                    self.dropped += 1
                continue
            try:
                if topic == '__tick__':
                    self.writer.tick()
                elif topic == '__add__':
                    name, (msgtype, profiles) = t, payload
                    self.added[name] = (msgtype, profiles)
                    self.conns[name] = self.writer.add(name, msgtype, profiles)
                else:
                    if self.split.due(self.writer, self.first_t, t):
                        self._next_part(t)
                    if self.first_t is None:
                        self.first_t = t
                    self.writer.write(self.conns[topic], t, payload)
            except (OSError, BagError) as exc:
                self.error = f'{self.writer.path}: write failed: {exc.strerror or exc}' \
                    if isinstance(exc, OSError) else str(exc)
                self.log.error(f'{self.error}; recording stopped, closing what was written')
                try:
                    self.writer.close()
                except OSError as exc2:
                    self.log.error(f'{self.writer.path}: could not close the bag: {exc2}')
                if self.on_error:
                    self.on_error()

    def finish(self) -> dict:
        """Stop, close the bag; per-topic counts over all parts."""
        self.q.put(None)
        self.join()
        totals = dict(self.totals)
        for name, c in self.writer.close().items():
            totals[name] = totals.get(name, 0) + c
        return totals


class RecorderNode(LeanEvents, Node):
    """/jumper/recorder: discovery timer, raw subscriptions, ~/stop (module doc)."""

    def __init__(self):
        super().__init__('recorder', namespace='/jumper')
        p = declare_params(self, PARAMS)
        self.label = p['label']
        self.output_dir = Path(p['output_dir']).expanduser()
        self.drain_quiet_s = p['drain_quiet_s']
        self.drain_max_s = p['drain_max_s']
        self.depth = p['queue_depth']
        period = p['discovery_period_s']
        self.path = self.output_dir.resolve() / bag_dir_name(self.label)
        compression, interval = p['compression'], p['chunk_interval_s']

        def new_writer(path):
            return bag_write.BagWriter(path, compression=compression,
                                    chunk_interval_s=interval)
        split = Split(duration_ns=round(p['split_duration_s'] * 1e9),
                      size_bytes=round(p['split_size_mb'] * 1e6))
        self.bag = BagThread(new_writer, self.path, self.get_logger(), split)
        self.bag.on_error = self.request_stop
        self.bag.start()
        self.stop_requested = threading.Event()
        self.subs = {}
        self.ready = False
        self.received = {}
        self.last_t = {}
        self.clock_ns = 0
        #: per topic: monotonic time of its last callback, and that message's DDS reception
        #: time (system clock ns, rmw's message info): what the drain on stop reads
        self.last_rx, self.last_received_ns = {}, {}
        self.stop_ns, self.stop_mono = 0, 0.0          # the stop request (request_stop)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self.discovery_period = period
        self.discovery_timer = self.create_timer(period, self.discover)
        self.discover()
        self.get_logger().info(f'recording to {self.path}')
        print(f'recording to {self.path}', flush=True)

    def request_stop(self):
        if not self.stop_requested.is_set():          # the drain's reference: the request
            self.stop_ns, self.stop_mono = time.time_ns(), time.monotonic()
        self.stop_requested.set()

    def drained(self) -> bool:
        """After a stop request: whether every topic has delivered what DDS received before
        it (:func:`drained`)."""
        return drained([(self.last_rx[n], self.last_received_ns[n])
                        for n, sub in self.subs.items() if sub is not None],
                       self.stop_ns, self.stop_mono, time.monotonic(), self.drain_quiet_s)

    def _on_stop(self, _req, resp):
        self.request_stop()
        resp.success = True
        resp.message = f'stopping; bag {self.path}'
        return resp

    def discover(self):
        known = len(self.subs)
        self._subscribe_new()
        # the graph's topics appear at start-up: while nothing new comes, look less often
        timer = self.discovery_timer
        period = self.discovery_period if len(self.subs) != known else min(
            2.0 * timer.timer_period_ns * 1e-9, DISCOVERY_MAX_S)
        set_timer_period(timer, period, restart=True)
        live = [s for s in self.subs.values() if s is not None]
        if not self.ready and live and all(s.get_publisher_count() > 0 for s in live):
            self.ready = True
            print(f'ready: {len(live)} topics matched', flush=True)

    def _subscribe_new(self):
        import importlib
        for name, types in self.get_topic_names_and_types():
            if name in self.subs or not wanted(name) or not types:
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue           # wait for a publisher: its QoS is what we store
            msgtype = types[0]
            pkg, _, cls_name = msgtype.split('/')
            try:
                cls = getattr(importlib.import_module(f'{pkg}.msg'), cls_name)
                bag_io.typestore().types[msgtype]
            except (ImportError, AttributeError, KeyError):
                self.get_logger().warning(f'{name}: type {msgtype} unknown, not recorded')
                self.subs[name] = None
                continue
            spec, profiles = offered_qos(infos)
            fields = list(cls.get_fields_and_field_types().items())
            stamped = bool(fields) and fields[0][1] in ('std_msgs/Header',
                                                        'builtin_interfaces/Time')
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.depth,
                             reliability=ReliabilityPolicy(spec.reliability),
                             durability=DurabilityPolicy(spec.durability))
            self.bag.q.put(('__add__', name, (msgtype, profiles)))
            self.received[name] = 0
            self.last_t[name] = 0
            self.last_rx[name], self.last_received_ns[name] = time.monotonic(), 0
            self.subs[name] = self.create_subscription(
                cls, name, self._callback(name, stamped), qos, raw=True)
            self.get_logger().info(
                f'recording {name} [{msgtype}] '
                f'{"transient_local" if spec.transient_local else "volatile"} '
                f'{"best_effort" if spec.best_effort else "reliable"}')

    def _callback(self, name, stamped):
        is_clock = name == '/clock'
        put = self.bag.q.put
        received, last_t = self.received, self.last_t
        last_rx, last_received_ns = self.last_rx, self.last_received_ns

        def cb(raw, info):
            t = stamp_ns(raw) if stamped else None
            if is_clock and t is not None:
                self.clock_ns = max(self.clock_ns, t)
            if not t:
                t = self.clock_ns
            t = max(t, last_t[name])
            last_t[name] = t
            received[name] += 1
            last_rx[name] = time.monotonic()
            last_received_ns[name] = info['received_timestamp']
            put((name, t, raw))
        return cb

    def finish(self) -> int:
        counts = self.bag.finish()
        lines = [f'{t}: {counts.get(t, 0)} written / {n} received'
                 for t, n in sorted(self.received.items())]
        self.get_logger().info('per-topic counts: ' + '; '.join(lines))
        for line in lines:
            print(f'  {line}', flush=True)
        if self.bag.error:
            print(f'recorder: error: {self.bag.error} (bag closed with '
                  f'{sum(counts.values())} messages)', file=sys.stderr, flush=True)
        for path in self.bag.paths:
            print(f'bag: {path}', flush=True)
        return 1 if self.bag.error else 0



def demo_recording(graph, run_dir, output_dir='bags', label='demo', timeout=30.0):
    """Hook for scripts/demo.py (``EXTRA_PROCESSES``): start the recorder in the demo's
    graph (stopped with it, which closes the bag), wait until it has matched every topic
    then up, and print the bag's path. Returns the path."""
    out = Path(output_dir).resolve()
    rec = graph.start('recorder', {'output_dir': str(out), 'label': label},
                      package='jumper_analysis', exe='recorder')
    deadline = time.monotonic() + timeout
    path = None
    while time.monotonic() < deadline and rec.alive():
        text = rec.output()
        for line in text.splitlines():
            if line.startswith('recording to '):
                path = line[len('recording to '):].strip()
        if path and '\nready: ' in text:
            break
        time.sleep(0.05)
    if not path or not rec.alive():
        raise RuntimeError(f'recorder did not start: {rec.output()[-500:]}')
    print(f'recording the run to bag {path} (closed when the demo stops; '
          f'analyze with: ros2 run jumper_analysis analyze_bag {path})', flush=True)
    return path


def main(argv=None) -> int:
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog='recorder', description=DESCRIPTION)
    ap.parse_args(argv)
    rclpy.init(args=['recorder', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = None
    rc = 0
    try:
        try:
            node = RecorderNode()
        except (BagError, ParameterError) as exc:
            print(f'recorder: error: {exc}', file=sys.stderr, flush=True)
            return 2
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.request_stop())
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        try:
            while not node.stop_requested.is_set():
                ex.spin_once(timeout_sec=STOP_POLL_S)
            # drain what DDS received before the stop (RecorderNode.drained)
            deadline = node.stop_mono + node.drain_max_s
            while not node.drained() and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass
        rc = node.finish()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
