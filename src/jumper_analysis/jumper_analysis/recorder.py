"""``ros2 run jumper_analysis recorder [--ros-args -p label:=run -p output_dir:=bags]``.

Node /jumper/recorder: records ``/clock`` and every ``/jumper/...`` topic into
``<output_dir>/<UTC time>_<label>/`` (rosbag2, metadata version 9, one MCAP file, CDR) with
rosbags, through :class:`jumper_analysis.bag_io.BagWriter`.

* Topics are discovered with ``get_topic_names_and_types`` on a timer and subscribed raw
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
  recorder then drains what is already delivered (until the subscriptions are quiet for
  ``drain_quiet_s``, at most ``drain_max_s``), closes the bag, logs the per-topic counts
  and prints ``bag: <path>``. Once every subscribed topic has a matched publisher it prints
  ``ready: <n> topics matched`` (what :func:`demo_recording` waits for).
* An output directory that cannot be written: one line on stderr, exit 2. An I/O error
  while recording (full disk): logged, writing stops, the bag is closed at once with what
  the last complete chunk held (readable, counts equal to metadata.yaml), exit 1 on stop.
"""
from __future__ import annotations

import argparse
import queue
import signal
import struct
import sys
import threading
import time
from datetime import UTC, datetime
from pathlib import Path

from jumper_description.ros_params import split_ros_args

from . import bag_io
from .bag_io import BagError, QosSpec

DESCRIPTION = ('Record /clock and every /jumper topic into <output_dir>/<UTC time>_<label>/ '
               '(rosbag2 v9 MCAP). Parameters (--ros-args -p name:=value): label (run), '
               'output_dir (bags), discovery_period_s (0.2), drain_quiet_s (0.3), '
               'drain_max_s (1.0), '
               'queue_depth (10000). Stop with SIGINT/SIGTERM or /jumper/recorder/stop.')


def bag_dir_name(label: str, now: datetime | None = None) -> str:
    now = now or datetime.now(UTC)
    safe = ''.join(c if (c.isalnum() or c in '-_.') else '_' for c in label) or 'run'
    return f'{now.strftime("%Y%m%dT%H%M%S")}_{now.microsecond // 1000:03d}Z_{safe}'


def wanted(topic: str) -> bool:
    return (topic == '/clock' or topic.startswith('/jumper/')) and \
        not topic.startswith('/jumper/recorder/')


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


class BagThread(threading.Thread):
    """Writes queued (topic, t_ns, raw) items; ('__add__', topic, (type, qos)) adds one."""

    def __init__(self, writer: bag_io.BagWriter, log):
        super().__init__(daemon=True, name='bag-writer')
        self.writer, self.log = writer, log
        self.q: queue.SimpleQueue = queue.SimpleQueue()
        self.conns = {}
        self.dropped = 0
        self.error: str | None = None
        self.on_error = None

    def run(self):
        while True:
            item = self.q.get()
            if item is None:
                break
            topic, t, payload = item
            if self.error is not None:
                if topic != '__add__':
                    self.dropped += 1
                continue
            try:
                if topic == '__add__':
                    name, (msgtype, profiles) = t, payload
                    self.conns[name] = self.writer.add(name, msgtype, profiles)
                else:
                    self.writer.write(self.conns[topic], t, payload)
            except OSError as exc:
                self.error = f'{self.writer.path}: write failed: {exc.strerror or exc}'
                self.log.error(f'{self.error}; recording stopped, closing what was written')
                try:
                    self.writer.close()
                except OSError as exc2:
                    self.log.error(f'{self.writer.path}: could not close the bag: {exc2}')
                if self.on_error:
                    self.on_error()

    def finish(self) -> dict:
        self.q.put(None)
        self.join()
        return self.writer.close()


def _make_node(rclpy_mod):
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_srvs.srv import Trigger

    class RecorderNode(Node):
        def __init__(self):
            super().__init__('recorder', namespace='/jumper')
            self.declare_parameter('label', 'run')
            self.declare_parameter('output_dir', 'bags')
            self.declare_parameter('discovery_period_s', 0.2)
            self.declare_parameter('drain_quiet_s', 0.3)
            self.declare_parameter('drain_max_s', 1.0)
            self.declare_parameter('queue_depth', 10000)
            gp = self.get_parameter
            self.label = str(gp('label').value)
            self.output_dir = Path(str(gp('output_dir').value)).expanduser()
            self.drain_quiet_s = float(gp('drain_quiet_s').value)
            self.drain_max_s = float(gp('drain_max_s').value)
            self.depth = int(gp('queue_depth').value)
            period = float(gp('discovery_period_s').value)
            if period <= 0 or self.depth < 1 or self.drain_quiet_s < 0:
                raise BagError('discovery_period_s and drain_quiet_s must be > 0 (>= 0), '
                               'queue_depth >= 1')
            self.path = self.output_dir.resolve() / bag_dir_name(self.label)
            self.bag = BagThread(bag_io.BagWriter(self.path), self.get_logger())
            self.bag.on_error = self.request_stop
            self.bag.start()
            self.stop_requested = threading.Event()
            self.subs = {}
            self.ready = False
            self.received = {}
            self.last_t = {}
            self.clock_ns = 0
            self.last_rx = time.monotonic()
            self.create_service(Trigger, '~/stop', self._on_stop)
            self._qos = (QoSProfile, HistoryPolicy, ReliabilityPolicy, DurabilityPolicy)
            self.create_timer(period, self.discover)
            self.discover()
            self.get_logger().info(f'recording to {self.path}')
            print(f'recording to {self.path}', flush=True)

        def request_stop(self):
            self.stop_requested.set()

        def _on_stop(self, _req, resp):
            self.request_stop()
            resp.success = True
            resp.message = f'stopping; bag {self.path}'
            return resp

        def discover(self):
            self._subscribe_new()
            live = [s for s in self.subs.values() if s is not None]
            if not self.ready and live and all(s.get_publisher_count() > 0 for s in live):
                self.ready = True
                print(f'ready: {len(live)} topics matched', flush=True)

        def _subscribe_new(self):
            import importlib
            QoSProfile, History, Rel, Dur = self._qos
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
                qos = QoSProfile(history=History.KEEP_LAST, depth=self.depth,
                                 reliability=Rel(spec.reliability),
                                 durability=Dur(spec.durability))
                self.bag.q.put(('__add__', name, (msgtype, profiles)))
                self.received[name] = 0
                self.last_t[name] = 0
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

            def cb(raw):
                t = stamp_ns(raw) if stamped else None
                if is_clock and t is not None:
                    self.clock_ns = max(self.clock_ns, t)
                if not t:
                    t = self.clock_ns
                t = max(t, last_t[name])
                last_t[name] = t
                received[name] += 1
                self.last_rx = time.monotonic()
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
            print(f'bag: {self.path}', flush=True)
            return 1 if self.bag.error else 0

    return RecorderNode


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
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=['recorder', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = None
    rc = 0
    try:
        try:
            node = _make_node(rclpy)()
        except BagError as exc:
            print(f'recorder: error: {exc}', file=sys.stderr, flush=True)
            return 2
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.request_stop())
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        try:
            while not node.stop_requested.is_set():
                ex.spin_once(timeout_sec=0.1)
            # drain what DDS already delivered: spin until the subscriptions are quiet
            deadline = time.monotonic() + node.drain_max_s
            node.last_rx = time.monotonic()
            while (time.monotonic() - node.last_rx < node.drain_quiet_s
                   and time.monotonic() < deadline):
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
