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
import signal
import sys
import time

from jumper_description.ros_params import split_ros_args

from . import bag_io
from .bag_io import BagError

ANALYSIS_OUTPUTS = ('/jumper/jump', '/jumper/contact_force', '/jumper/contact_force_eq15')
NOT_REPLAYED = ('/clock', *ANALYSIS_OUTPUTS)


def default_topics(recorded) -> list[str]:
    return sorted(t for t in recorded if t not in NOT_REPLAYED)


def schedule(times_ns, rate: float, t0_ns: int):
    """Wall offsets (s from the start) at which messages of bag times ``times_ns`` go out:
    (t - t0) / rate; 0 for rate 0 (as fast as possible)."""
    if rate <= 0:
        return [0.0 for _ in times_ns]
    return [(t - t0_ns) * 1e-9 / rate for t in times_ns]


def _qos_profile(qos_list):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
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


def main(argv=None) -> int:
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(
        prog='player', description='Replay a bag onto the graph with /clock from bag time. '
        'Default topics: all recorded except ' + ', '.join(NOT_REPLAYED) + '.')
    ap.add_argument('bag', help='bag directory (or its .mcap file)')
    ap.add_argument('--rate', type=float, default=1.0,
                    help='bag seconds per wall second (0: as fast as possible); default 1')
    ap.add_argument('--topics', nargs='+', metavar='TOPIC',
                    help='topics to replay (default: see above)')
    ap.add_argument('--loop', action='store_true', help='replay until interrupted')
    ap.add_argument('--clock-hz', type=float, default=100.0,
                    help='/clock cadence in wall Hz (default 100)')
    ap.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                    help='wait up to S s for a subscriber on every replayed topic first')
    args = ap.parse_args(argv)
    if args.rate < 0 or not args.clock_hz > 0:
        print('player: error: --rate must be >= 0 and --clock-hz > 0', file=sys.stderr)
        return 2
    try:
        bag = bag_io.open_bag(args.bag)
        topics = args.topics if args.topics else default_topics(bag.topics)
        unknown = [t for t in topics if t not in bag.topics]
        if unknown:
            raise BagError(f'{bag.path}: not in the bag: {", ".join(unknown)}')
        messages = [(t, topic, raw) for topic, _ty, t, raw
                    in bag_io.read_messages(bag.path, set(topics))]
    except BagError as exc:
        print(f'player: error: {exc}', file=sys.stderr)
        return 2
    return _play(args, ros_args, bag, topics, messages)


def _play(args, ros_args, bag, topics, messages) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    rclpy.init(args=['player', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    node = Node('player', namespace='/jumper')
    try:
        pubs = {t: node.create_publisher(_message_class(bag.topics[t].msgtype), t,
                                         _qos_profile(bag.topics[t].qos)) for t in topics}
        clock_pub = node.create_publisher(Clock, '/clock', QoSProfile(depth=100))
        if args.wait_for_subscribers > 0:
            deadline = time.monotonic() + args.wait_for_subscribers
            while (not stop and time.monotonic() < deadline and
                   not all(p.get_subscription_count() > 0 for p in pubs.values())):
                rclpy.spin_once(node, timeout_sec=0.02)
        t0 = bag.start_ns
        clock = Clock()

        def publish_clock(t_ns):
            clock.clock.sec, clock.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
            clock_pub.publish(clock)

        period = 1.0 / args.clock_hz
        sent = 0
        while True:
            offsets = schedule([m[0] for m in messages], args.rate, t0)
            w0 = time.monotonic()
            last_clock, next_tick = None, 0.0
            for (t, topic, raw), off in zip(messages, offsets, strict=True):
                if stop:
                    break
                # wait for the message's wall time, ticking /clock at the cadence
                while True:
                    now = time.monotonic() - w0
                    if now >= off:
                        break
                    if now >= next_tick:
                        bag_t = t0 + int(now * args.rate * 1e9)
                        if last_clock is None or bag_t > last_clock:
                            publish_clock(bag_t)
                            last_clock = bag_t
                        next_tick += period
                    time.sleep(min(off - now, max(0.0, next_tick - now), period))
                if last_clock is None or t > last_clock:
                    publish_clock(t)
                    last_clock = t
                pubs[topic].publish(raw)
                sent += 1
            if last_clock is None or bag.end_ns > last_clock:
                publish_clock(bag.end_ns)
            if not args.loop or stop:
                break
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=5))
        clock_pub.wait_for_all_acked(Duration(seconds=5))
        print(f'player: {sent} messages of {len(topics)} topics replayed from {bag.path}',
              flush=True)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
