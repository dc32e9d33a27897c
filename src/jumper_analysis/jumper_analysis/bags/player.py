"""``ros2 run jumper_analysis player <bag> [--rate R] [--topics ...] [--loop]``.

Replays a bag onto the graph with /clock from bag time: the player publishes /clock itself
(the recorded /clock is not replayed) at a steady cadence (``--clock-hz`` of wall time) and
before every message whose time is ahead of the last published clock, and each message at
its bag time scaled by ``R`` (bag time runs R times wall time; ``R = 0``: as fast as
possible, /clock stepping to each message's time). A live analysis node with
``use_sim_time`` therefore reproduces the recorded /jumper/jump from the replayed
/jumper/kinematics.

Default topics: every recorded topic EXCEPT /clock (re-generated) and the analysis node's
outputs /jumper/jump, /jumper/contact_force and /jumper/contact_force_eq15, which would
collide with a live analysis node's; ``--topics`` names the topics to replay explicitly
(any of them, these included). Publishers use the QoS offered at recording time (transient
local where it was, so latched /jumper/phase, /jumper/sim/info reach late subscribers);
messages go out as their recorded CDR bytes. The bag is validated first (one line naming
the file, exit 2, on a truncated or garbled bag or counts that disagree with metadata.yaml).
"""
from __future__ import annotations

import argparse
import importlib
import math
import signal
import sys
import threading
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags.read import BagError
from jumper_description.ros.events import LeanEvents
from jumper_description.ros.params import split_ros_args

ANALYSIS_OUTPUTS = ('/jumper/jump', '/jumper/contact_force', '/jumper/contact_force_eq15')
NOT_REPLAYED = ('/clock', *ANALYSIS_OUTPUTS)


def default_topics(recorded) -> list[str]:
    return sorted(t for t in recorded if t not in NOT_REPLAYED)


def _qos_profile(qos_list):
    spec = bag_io.from_rosbags_qos(qos_list[0]) if qos_list else bag_io.QosSpec()
    if qos_list:
        # several publishers: transient local only if all were; best effort if any was
        specs = [bag_io.from_rosbags_qos(q) for q in qos_list]
        durability = 1 if all(s.transient_local for s in specs) else 2
        reliability = 2 if any(s.best_effort for s in specs) else 1
    else:
        durability, reliability = spec.durability, spec.reliability
    depth = spec.depth if spec.depth > 0 else 1
    if durability != 1:
        depth = max(depth, 1000)    # a deep queue so that R = 0 does not drop on our side
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy(reliability),
                      durability=DurabilityPolicy(durability))


def _message_class(msgtype: str):
    pkg, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


class PlaybackClock:
    """Bag time of a replay (no ROS): bag time runs ``rate`` times wall time from
    ``start_ns`` while playing and stands still while paused; ``rate`` 0 = as fast as
    possible (every message is due at once). ``now`` is the wall clock (s)."""

    def __init__(self, start_ns: int, rate: float, *, paused=False, now=time.monotonic):
        self.start_ns, self.rate, self._now = int(start_ns), float(rate), now
        self._played = 0.0               # wall s played before the current run
        self._since = None if paused else now()

    @property
    def paused(self) -> bool:
        return self._since is None

    def pause(self) -> bool:
        if self.paused:
            return False
        self._played += self._now() - self._since
        self._since = None
        return True

    def resume(self) -> bool:
        if not self.paused:
            return False
        self._since = self._now()
        return True

    def restart(self):
        """Back to ``start_ns`` (the next --loop pass), paused or not as now."""
        self._played = 0.0
        if not self.paused:
            self._since = self._now()

    def played_s(self) -> float:
        return self._played + (0.0 if self.paused else self._now() - self._since)

    def bag_ns(self) -> int:
        return self.start_ns + int(self.played_s() * self.rate * 1e9)

    def wait_s(self, t_ns: int) -> float:
        """Wall seconds until bag time ``t_ns`` is due (inf while paused)."""
        if self.paused:
            return math.inf
        if self.rate <= 0:
            return 0.0
        return (t_ns - self.start_ns) * 1e-9 / self.rate - self.played_s()


def main(argv=None) -> int:
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(
        prog='player', description='Replay a bag onto the graph with /clock from bag time. '
        'Default topics: all recorded except ' + ', '.join(NOT_REPLAYED) + '. Services '
        '/jumper/player/pause and /jumper/player/resume (std_srvs/Trigger).')
    ap.add_argument('bag', help='bag directory (or its .mcap file)')
    ap.add_argument('--rate', type=float, default=1.0,
                    help='bag seconds per wall second (0: as fast as possible); default 1')
    ap.add_argument('--topics', nargs='+', metavar='TOPIC',
                    help='topics to replay (default: see above)')
    ap.add_argument('--loop', action='store_true', help='replay until interrupted')
    ap.add_argument('--clock-hz', type=float, default=100.0,
                    help='/clock cadence in wall Hz (default 100)')
    ap.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                    help='wait up to S s for a subscriber on every replayed topic first; '
                         'none by then: one line, exit 1')
    ap.add_argument('--start-paused', action='store_true',
                    help='start paused (resume with the ~/resume service)')
    ap.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                    help='start S s of bag time after the bag start (default 0)')
    args = ap.parse_args(argv)
    if args.rate < 0 or not args.clock_hz > 0 or args.start_offset < 0 \
            or args.wait_for_subscribers < 0:
        print('player: error: --rate, --start-offset and --wait-for-subscribers must be >= 0 '
              'and --clock-hz > 0', file=sys.stderr)
        return 2
    try:
        bag = bag_io.open_bag(args.bag, keep=args.topics or None)
        topics = args.topics if args.topics else default_topics(bag.topics)
        unknown = [t for t in topics if t not in bag.topics]
        if unknown:
            raise BagError(f'{bag.path}: not in the bag: {", ".join(unknown)}')
        start_ns = bag.start_ns + round(args.start_offset * 1e9)
        if start_ns > bag.end_ns:
            raise BagError(f'{bag.path}: --start-offset {args.start_offset} s is past the '
                           f'end of the bag ({(bag.end_ns - bag.start_ns) * 1e-9:.6f} s)')
        messages = [m for m in bag.in_time_order(topics) if m[0] >= start_ns]
    except BagError as exc:
        print(f'player: error: {exc}', file=sys.stderr)
        return 2
    return _play(args, ros_args, bag, topics, messages, start_ns)



class PlayerNode(LeanEvents, Node):
    """/jumper/player: a publisher per replayed topic with its recorded QoS, /clock, and
    ~/pause, ~/resume (std_srvs/Trigger, as rosbag2's player). The services only flip
    the :class:`PlaybackClock` and wake the pacing loop (they never block)."""

    def __init__(self, bag, topics, clock: PlaybackClock, wake: threading.Event):
        super().__init__('player', namespace='/jumper')
        self.clock, self.wake = clock, wake
        self.pubs = {t: self.create_publisher(_message_class(bag.topics[t].msgtype), t,
                                              _qos_profile(bag.topics[t].qos))
                     for t in topics}
        self.clock_pub = self.create_publisher(Clock, '/clock', QoSProfile(depth=100))
        self.create_service(Trigger, '~/pause', self._service(clock.pause, 'paused'))
        self.create_service(Trigger, '~/resume', self._service(clock.resume, 'resumed'))

    def _service(self, action, word):
        def cb(_req, resp):
            resp.success = action()
            resp.message = (f'{word} at bag time {self.clock.bag_ns() * 1e-9:.6f} s'
                            if resp.success else f'already {word}')
            self.wake.set()
            return resp
        return cb


def _play(args, ros_args, bag, topics, messages, start_ns) -> int:
    rclpy.init(args=['player', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    wake = threading.Event()
    stop = []

    def on_signal(*_):
        stop.append(1)
        wake.set()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    clock = PlaybackClock(start_ns, args.rate, paused=args.start_paused)
    node = PlayerNode(bag, topics, clock, wake)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True, name='player-spin')
    spinner.start()
    try:
        if args.wait_for_subscribers > 0:
            missing = _wait_for_subscribers(node.pubs, args.wait_for_subscribers, stop, wake)
            if missing and not stop:
                print(f'player: error: no subscriber after {args.wait_for_subscribers:g} s '
                      f'on {", ".join(missing)}', file=sys.stderr, flush=True)
                return 1
        sent = _replay(args, bag, messages, pubs=node.pubs, clock_pub=node.clock_pub,
                       clock=clock, stop=stop, wake=wake)
        for p in node.pubs.values():
            p.wait_for_all_acked(Duration(seconds=5))
        node.clock_pub.wait_for_all_acked(Duration(seconds=5))
        print(f'player: {sent} messages of {len(topics)} topics replayed from {bag.path}',
              flush=True)
        return 0
    finally:
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=2.0)         # spin has returned: no thread left in rclpy
        node.destroy_node()
        rclpy.try_shutdown()


def _wait_for_subscribers(pubs, timeout_s, stop, wake) -> list:
    """Topics still without a subscriber after ``timeout_s`` (wall), [] once all have."""
    deadline = time.monotonic() + timeout_s
    while True:
        missing = sorted(t for t, p in pubs.items() if p.get_subscription_count() == 0)
        left = deadline - time.monotonic()
        if not missing or stop or left <= 0:
            return missing
        wake.wait(min(left, 0.02))


def _replay(args, bag, messages, *, pubs, clock_pub, clock, stop, wake) -> int:
    """Publish the messages at their bag times (see :class:`PlaybackClock`), /clock at
    the cadence and before every message ahead of it; returns how many were sent."""
    msg = Clock()
    last = [None]

    def publish_clock(t_ns):
        if last[0] is None or t_ns > last[0]:
            msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
            clock_pub.publish(msg)
            last[0] = t_ns
    period = 1.0 / args.clock_hz
    sent = 0
    while True:
        for t, topic, raw in messages:
            while not stop:
                wait = clock.wait_s(t)
                if wait <= 0:
                    break
                if not clock.paused:
                    publish_clock(clock.bag_ns())
                wake.wait(min(wait, period))
                wake.clear()
            if stop:
                break
            publish_clock(t)
            pubs[topic].publish(raw)
            sent += 1
        if not stop and not clock.paused:
            publish_clock(bag.end_ns)
        if not args.loop or stop:
            return sent
        clock.restart()
        last[0] = None


if __name__ == '__main__':
    sys.exit(main())
