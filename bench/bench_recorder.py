#!/usr/bin/env python3
"""Recorder throughput: sustained messages/s into the bag, and drops at the simulator's
fastest stream (the snap at realtime_factor 0: 1 kHz ticks, each with /clock,
/jumper/kinematics of 40 rows (2 ms at 20 kHz) and /jumper/joint_states: ~3k msgs/s).

Runs the installed recorder (make build) against a publisher in this process; prints the
figures. Phase 1 paces the snap mix at 1 kHz ticks for 2 s; phase 2 publishes as fast as
this process can (reliable, deep queues) for 3 s. Counts in the bag are read back with
rosbags (validated against metadata.yaml).
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO / 'tests'), str(REPO / 'src' / 'jumper_analysis'),
                str(REPO / 'src' / 'jumper_sim_node'), str(REPO / 'src' / 'jumper_description'),
                str(REPO / 'src' / 'jumper_actuation')]

from graph import Graph, Probe, session_domain_id, setup_environment


def publishers(node):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    m = len(STREAM_FIELDS)
    kin = Float64MultiArray()
    kin.layout.dim = [MultiArrayDimension(label='sample', size=40, stride=40 * m),
                      MultiArrayDimension(label=','.join(STREAM_FIELDS), size=m, stride=m)]
    kin.data = [0.5] * (40 * m)
    js = JointState()
    js.name = ['corner_bottom', 'corner_top', 'leaf']
    js.position = js.velocity = js.effort = [0.1, 0.2, 0.3]
    pubs = {'/clock': node.create_publisher(Clock, '/clock', 1000),
            '/jumper/kinematics': node.create_publisher(Float64MultiArray,
                                                        '/jumper/kinematics', 1000),
            '/jumper/joint_states': node.create_publisher(JointState, '/jumper/joint_states',
                                                          1000)}
    clock = Clock()

    def tick(i):
        ns = (i + 1) * 2_000_000
        clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
        js.header.stamp = clock.clock
        pubs['/clock'].publish(clock)
        pubs['/jumper/kinematics'].publish(kin)
        pubs['/jumper/joint_states'].publish(js)
    return pubs, tick


def run_phase(tmp, label, hz, seconds):
    from rclpy.duration import Duration

    from jumper_analysis.bags import read as bag_io
    out = Path(tmp) / label
    with Graph(Path(tmp) / f'logs-{label}') as g, Probe(f'bench_{label}') as probe:
        pubs, tick = publishers(probe.node)
        rec = g.start('recorder', {'output_dir': str(out), 'label': label},
                      package='jumper_analysis', exe='recorder')
        probe.wait_for(lambda: all(p.get_subscription_count() for p in pubs.values())
                       or not rec.alive(), 30, 'recorder subscriptions')
        n = 0
        t0 = time.monotonic()
        while True:
            now = time.monotonic() - t0
            if now >= seconds:
                break
            if hz:
                due = int(now * hz)
                while n <= due:
                    tick(n)
                    n += 1
                time.sleep(0.0005)
            else:
                tick(n)
                n += 1
        pub_s = time.monotonic() - t0
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=20))
        acked_s = time.monotonic() - t0
        assert probe.trigger('/jumper/recorder/stop', timeout=10).success
        rec.popen.wait(timeout=60)
        bag = next(p for p in out.iterdir() if p.is_dir())
    counts = bag_io.open_bag(bag).counts
    sent = 3 * n
    got = sum(counts.values())
    return sent, got, pub_s, acked_s, bag


def main() -> int:
    setup_environment(domain_id=session_domain_id(75, 89))
    with tempfile.TemporaryDirectory() as tmp:
        sent, got, pub_s, acked_s, bag = run_phase(tmp, 'snap', 1000, 2.0)
        size = sum(f.stat().st_size for f in bag.iterdir())
        print(f'snap stream (1 kHz ticks x 3 topics, 40-row kinematics): published {sent} '
              f'msgs in {pub_s:.2f} s = {sent / pub_s:.0f} msg/s; recorded {got}; '
              f'drops {sent - got}; bag {size / 1e6:.2f} MB')
        sent, got, pub_s, acked_s, _ = run_phase(tmp, 'max', 0, 3.0)
        print(f'as fast as possible: published {sent} msgs in {pub_s:.2f} s '
              f'({sent / pub_s:.0f} msg/s offered), all acked after {acked_s:.2f} s: '
              f'recorder sustained {got / acked_s:.0f} msg/s; recorded {got}; '
              f'drops {sent - got} (offered load above what the recorder sustains overflows '
              f'the KEEP_LAST queues)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
