#!/usr/bin/env python3
"""Idle cost of the whole graph (issue 10 item 4): the six nodes and the recorder at rest in
READY_S1 at realtime_factor 1, CPU time of each process over a window (from
/proc/<pid>/stat), in % of one core (goal: <= 10 % in total). Prints figures; asserts
nothing. Run inside the sourced install (``make bench``).

``bench_idle.py [WINDOW_S] [--test-dds]``: by default the nodes run with Fast DDS's own
discovery settings, as a user's graph does (participants announce themselves every 3 s);
``--test-dds`` keeps the integration tests' profile (tests/fastdds_profile.xml: an
announcement every 250 ms and a 3 s lease, so that tests discover nodes quickly), whose
discovery traffic is part of the figure then."""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'tests'))

import graph as G

WINDOW_S = 20.0
TICK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK        # utime + stime


def main() -> int:
    args = [a for a in sys.argv[1:] if a != '--test-dds']
    window = float(args[0]) if args else WINDOW_S
    env = G.setup_environment()
    if '--test-dds' not in sys.argv[1:]:
        os.environ.pop('FASTRTPS_DEFAULT_PROFILES_FILE')
    dds = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', "Fast DDS's defaults")
    work = Path(tempfile.mkdtemp(prefix='bench-idle-'))
    desc = G.write_description(work / 'fast.yaml')
    print(f'idle bench (ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}, realtime_factor 1, READY_S1, '
          f'window {window:g} s, DDS profile: {dds}, logs in {work})')
    with G.Graph(work / 'logs') as graph, G.Probe('bench_idle') as probe:
        seen = G.watch(probe)
        G.start_jumper(graph, desc, realtime_factor=1.0)
        graph.start('recorder', {'output_dir': str(work / 'bags'), 'label': 'idle'},
                    package='jumper_analysis', exe='recorder')
        G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
        probe.wait_for(lambda: 'READY_S1' in seen['state'], 5.0)
        time.sleep(5.0)                    # settle: start-up work (imports, discovery) done
        pids = {k: p.pid for k, p in graph.procs.items()}
        c0, w0 = {k: cpu_seconds(p) for k, p in pids.items()}, time.monotonic()
        time.sleep(window)                 # the measurement window itself (not a sync)
        c1, w1 = {k: cpu_seconds(p) for k, p in pids.items()}, time.monotonic()
        assert seen['state'][-1] == 'READY_S1', seen['state']
    total = 0.0
    for k in pids:
        pct = 100.0 * (c1[k] - c0[k]) / (w1 - w0)
        total += pct
        print(f'  {k:<10} {pct:6.2f} % of one core')
    print(f'  total      {total:6.2f} % (goal <= 10 %)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
