#!/usr/bin/env python3
"""Soak (issue 13 item 9): N >= 20 full cycles at realtime_factor 0 in one graph (FAST_CYCLE
design, start s1, recorder off). Before each snap the probe waits until both F2 springs are
cold to 1e-9 by the exact law (so no residual fraction of the previous reset enters the
jump). Prints per-cycle wall time, the jump-height spread (0 expected from the
deterministic coupling), FAULTs, and each node's RSS growth per cycle. Asserts nothing."""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'tests'))

import graph as G

from jumper_actuation.laws.heater import thermal_of


def rss_mb(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('cycles', nargs='?', type=int, default=20, help='full cycles (20)')
    ap.add_argument('--analysis-buffer', type=int, default=None, metavar='ROWS',
                    help="the analysis node's buffer_samples (default: the node's)")
    args = ap.parse_args()
    n = args.cycles
    if n < 1:
        ap.error('cycles must be >= 1')
    analysis = {} if args.analysis_buffer is None else {'buffer_samples': args.analysis_buffer}
    env = G.setup_environment()
    work = Path(tempfile.mkdtemp(prefix='bench-soak-'))
    desc = G.write_description(work / 'fast.yaml')
    print(f'soak bench: {n} full cycles, realtime_factor 0 (ROS_DOMAIN_ID '
          f'{env["ROS_DOMAIN_ID"]}, logs in {work})')
    import rclpy.qos as q
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    latched = q.QoSProfile(depth=10, reliability=q.ReliabilityPolicy.RELIABLE,
                           durability=q.DurabilityPolicy.TRANSIENT_LOCAL)
    with G.Graph(work / 'logs') as graph, G.Probe('soak') as probe:
        seen = G.watch(probe)
        clock = probe.collect('/clock', Clock, 10, lambda m: m.clock.sec + 1e-9 * m.clock.nanosec)
        f2 = {d: probe.collect(f'/jumper/{d}/state', JointState, latched,
                               lambda m, d=d: thermal_of(m, d)) for d in ('f2_left', 'f2_right')}
        G.start_jumper(graph, desc, realtime_factor=0.0, analysis_extra=analysis)
        G.wait_state(probe, seen, 'READY_S1', 120.0, graph)

        def cold():
            if not clock:
                return False
            t = clock[-1]
            return all(not s or (s[-1][0].t0 <= t and not s[-1][0].heating
                                 and s[-1][0].at(t, s[-1][1]) < 1e-9) for s in f2.values())
        rss0 = {k: rss_mb(p.pid) for k, p in graph.procs.items()}
        walls, heights = [], []
        for i in range(n):
            probe.wait_for(cold, 300.0, 'F2 cold')
            t0 = time.monotonic()
            n_jump = len(seen['jump'])
            assert probe.trigger('/jumper/snap', timeout=30.0).success
            G.wait_state(probe, seen, 'READY_S2', 300.0, graph)
            assert probe.trigger('/jumper/reset', timeout=30.0).success
            G.wait_state(probe, seen, 'READY_S1', 300.0, graph)
            probe.wait_for(lambda: len(seen['jump']) > n_jump, 30.0, '/jumper/jump')
            walls.append(time.monotonic() - t0)
            heights.append(seen['jump'][-1]['jump_height_eq17_m'])
            print(f'  cycle {i + 1:2d}: {walls[-1]:6.2f} s wall, Eq. 17 height '
                  f'{1e3 * heights[-1]:.9f} mm', flush=True)
        rss1 = {k: rss_mb(p.pid) for k, p in graph.procs.items()}
        faults = seen['state'].count('FAULT')
    print(f'wall per cycle: median {statistics.median(walls):.2f} s, min {min(walls):.2f}, '
          f'max {max(walls):.2f}')
    print(f'jump-height spread: {1e3 * (max(heights) - min(heights)):.3e} mm over {n} cycles; '
          f'FAULTs {faults}')
    if n > 2:
        rest = heights[1:]
        print(f'  cycles 2-{n} (each after a full cycle of the same engine): spread '
              f'{1e3 * (max(rest) - min(rest)):.3e} mm')
    rows = args.analysis_buffer or 400000
    print(f"  (the analysis node's row buffer grows to {rows} rows x 96 B = "
          f"{rows * 96 / 2**20:.1f} MiB, then stays)")
    for k, before in rss0.items():
        print(f'  {k:<10} RSS {before:7.1f} -> {rss1[k]:7.1f} MB '
              f'({1e3 * (rss1[k] - before) / n:+.1f} kB per cycle)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
