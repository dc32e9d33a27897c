#!/usr/bin/env python3
"""Node-graph benchmark (PRB model by default, start s1, the deterministic coupling of
docs/coupling.md). Prints figures; asserts nothing. Run inside the sourced install
(``make bench``).

1. One full cycle of the default design at realtime_factor 0: wall time from the snap
   request to READY_S1 after the reset (goal <= 15 s for ~27.6 s of sim), snap request ->
   /jumper/jump (published at the jump's landing, 0.45 s of sim after the onset), the snap
   samples received (goal 100 %).
2. The FAST_CYCLE design at realtime_factor 1: sim time against wall time over the cycle
   (goal within 1 %).
3. Repeated r = 0 snaps of the FAST_CYCLE design: the spread of the jump (goal 0).
4. Liveness: wall time from SIGKILL of a driver, and of the simulator, to the sequencer's
   FAULT in READY_S1 (goal <= 2 s; default thresholds).

Sections 1 and 2 also print the CPU time of the graph's processes over the cycle, and 2 their
idle cost after it (at rest in READY_S1 at realtime_factor 1, % of one core over
IDLE_WINDOW_S, the integration tests' DDS profile; bench_idle.py measures it with Fast DDS's
own settings and the recorder).

``bench_graph.py [--hogs N] [--model prb|beam]``: with N busy CPU processes beside the graph
for the whole bench (the load of tests/test_graph_determinism.py is 4); ``--model beam``:
the sim node's nonlinear beam model (``-p model:=beam``), sections 1 and 2 only (3 and 4
are the graph's, whatever the model).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'tests'))

import graph as G
from bench_idle import cpu_seconds

#: the idle window after section 2's cycle (wall s)
IDLE_WINDOW_S = 10.0
#: section 2's goal by model (the beam's: issue 23)
PACE_GOAL = {'prb': 'within 1 %', 'beam': '>= 0.98'}


def clock_probe(probe):
    from rosgraph_msgs.msg import Clock
    return probe.collect('/clock', Clock, 100, lambda m: (time.monotonic(),
                                                         m.clock.sec + 1e-9 * m.clock.nanosec))


def cpu_now(graph) -> dict:
    """{process: CPU s (user + system)} of the graph's processes now."""
    return {k: cpu_seconds(p.pid) for k, p in graph.procs.items()}


def full_cycle(desc_file, log_dir: Path, rtf: float, model: str = 'prb',
               idle_s: float = 0.0) -> dict:
    """One full cycle's figures; ``idle_s`` > 0: then the processes' CPU at rest over that
    many wall seconds ('idle_pct', % of one core by process)."""
    with G.Graph(log_dir) as graph, G.Probe('bench') as probe:
        seen = G.watch(probe)
        clock = clock_probe(probe)
        G.start_jumper(graph, desc_file, start='s1', case='with', model=model,
                       realtime_factor=rtf)
        G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
        cpu0 = cpu_now(graph)
        t0 = time.monotonic()
        ans = probe.trigger('/jumper/snap', timeout=30.0)
        if not ans.success:
            raise RuntimeError(ans.message)
        probe.wait_for(lambda: seen['jump'], 300.0, '/jumper/jump')
        t_jump = time.monotonic()
        sim0 = clock[-1][1]
        G.wait_state(probe, seen, 'READY_S2', 600.0, graph)
        ans = probe.trigger('/jumper/reset', timeout=30.0)
        if not ans.success:
            raise RuntimeError(ans.message)
        G.wait_state(probe, seen, 'READY_S1', 600.0, graph)
        t1 = time.monotonic()
        cpu1 = cpu_now(graph)
        if rtf > 0.0:        # at rest again: a lag from the cycle's dynamics is caught up
            time.sleep(2.5)  # within MAX_LAG_S (a measurement window, not a sync)
        window = [(w, s) for w, s in clock if w >= t0]
        (w_a, s_a), (w_b, s_b) = pace_ends(window, rtf)
        lag = max((w - w_a) * rtf - (s - s_a) for w, s in window) if rtf > 0.0 else 0.0
        idle = idle_cost(graph, idle_s) if idle_s > 0.0 else {}
        jump = seen['jump'][-1]
        return {'snap_to_jump_s': t_jump - t0, 'cycle_wall_s': t1 - t0, 'jump': jump,
                'sim_s': s_b - s_a, 'rate': (s_b - s_a) / (w_b - w_a), 'sim_at_jump': sim0,
                'max_lag_s': lag, 'faults': seen['state'].count('FAULT'),
                'cpu_s': {k: cpu1[k] - cpu0[k] for k in cpu0}, 'idle_pct': idle}


def idle_cost(graph, window_s: float) -> dict:
    """{process: % of one core} over ``window_s`` wall seconds from now."""
    c0, w0 = cpu_now(graph), time.monotonic()
    time.sleep(window_s)                 # the measurement window itself (not a sync)
    c1, w1 = cpu_now(graph), time.monotonic()
    return {k: 100.0 * (c1[k] - c0[k]) / (w1 - w0) for k in c0}


def cpu_text(r: dict) -> str:
    """The cycle's CPU: the simulator's and all processes', against its wall time."""
    cpu = r['cpu_s']
    return (f'CPU over the cycle: sim {cpu["sim"]:.1f} s, all {len(cpu)} processes '
            f'{sum(cpu.values()):.1f} s, for {r["cycle_wall_s"]:.1f} s wall')


def pace_ends(window, rtf: float, span_s: float = 1.0):
    """The window's two ends for the pace: in its first and in its last ``span_s`` of wall
    time, the /clock sample received with the least delay (smallest w - s / r). A receipt
    is never early, only late, so a late first receipt (a loaded machine) would otherwise
    count as sim time gained (r = 1 read 1.028 beside a test suite)."""
    if rtf <= 0.0:
        return window[0], window[-1]
    head = [x for x in window if x[0] <= window[0][0] + span_s]
    tail = [x for x in window if x[0] >= window[-1][0] - span_s]

    def delay(x):
        return x[0] - x[1] / rtf
    return min(head, key=delay), min(tail, key=delay)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--hogs', type=int, default=0, metavar='N',
                    help='busy CPU processes beside the graph (default 0)')
    ap.add_argument('--model', default='prb', choices=('prb', 'beam'),
                    help="the sim node's model (default prb); beam: sections 1 and 2")
    args = ap.parse_args()
    if args.hogs < 0:
        ap.error('--hogs must be >= 0')
    with G.cpu_hogs(args.hogs):
        return run(args.hogs, args.model)


def run(n_hogs: int, model: str) -> int:
    env = G.setup_environment()
    work = Path(tempfile.mkdtemp(prefix='bench-graph-'))
    fast = G.write_description(work / 'fast.yaml')
    print(f'node graph bench (ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}, {model.upper()} model, '
          f'start s1, 20 kHz stream, {n_hogs} busy CPU processes beside it, logs in {work})')

    r = full_cycle('', work / 'default', 0.0, model)
    j = r['jump']
    print('\n1. default design, realtime_factor 0, one full cycle')
    print(f'  snap request -> READY_S1 after reset: {r["cycle_wall_s"]:.1f} s wall for '
          f'{r["sim_s"]:.1f} s of sim (goal <= 15 s; {r["rate"]:.2f} sim s per wall s)')
    print(f'  snap request -> /jumper/jump       : {r["snap_to_jump_s"]:.3f} s '
          '(at the landing: the flight computed at r = 0)')
    print(f'  snap samples received              : {int(j["snap_samples_received"])}/'
          f'{int(j["snap_samples_expected"])}')
    print(f'  jump: transition {1e3 * j["transition_time_s"]:.4f} ms, KE '
          f'{j["vertical_ke_j"]:.5f} J, Eq. 17 {1e3 * j["jump_height_eq17_m"]:.2f} mm, COM '
          f'{1e3 * j["jump_height_com_m"]:.2f} mm; FAULTs {r["faults"]}')
    print(f'  {cpu_text(r)}')

    r = full_cycle(fast, work / 'rt1', 1.0, model, idle_s=IDLE_WINDOW_S)
    print('\n2. FAST_CYCLE design, realtime_factor 1, one full cycle')
    print(f'  sim time / wall time, snap request to 2.5 s after READY_S1 (least-delayed '
          f'/clock receipts of the first and last second): {r["rate"]:.4f} '
          f'({100 * (r["rate"] - 1):+.2f} %, goal {PACE_GOAL[model]}); {r["sim_s"]:.2f} s of sim; '
          f'largest lag behind wall time {r["max_lag_s"]:.3f} s (caught up at rest while '
          f'below MAX_LAG_S); FAULTs {r["faults"]}')
    print(f'  {cpu_text(r)}')
    idle = r['idle_pct']
    print(f'  at rest after it (READY_S1, {IDLE_WINDOW_S:g} s): '
          + ', '.join(f'{k} {v:.2f}' for k, v in idle.items())
          + f'; total {sum(idle.values()):.2f} % of one core')
    if model != 'prb':
        return 0

    heights = []
    for i in range(3):
        with G.Graph(work / f'rep{i}') as graph, G.Probe(f'rep{i}') as probe:
            seen = G.watch(probe)
            G.start_jumper(graph, fast, start='s1', case='with', realtime_factor=0.0)
            G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
            t0 = time.monotonic()
            probe.trigger('/jumper/snap', timeout=30.0)
            probe.wait_for(lambda: seen['jump'], 300.0, '/jumper/jump')
            heights.append((seen['jump'][-1]['jump_height_eq17_m'], time.monotonic() - t0))
    hs = [h for h, _ in heights]
    print('\n3. FAST_CYCLE design, realtime_factor 0, 3 fresh graphs')
    print('  Eq. 17 heights: ' + ', '.join(f'{1e3 * h:.6f} mm' for h in hs)
          + f'; spread {1e3 * (max(hs) - min(hs)):.2e} mm (goal 0)')
    print('  snap request -> /jumper/jump: ' + ', '.join(f'{w:.3f} s' for _, w in heights))

    print('\n4. SIGKILL -> FAULT (READY_S1, default liveness thresholds)')
    for victim in ('f1', 'sim'):
        lat = [kill_to_fault(fast, work / f'kill_{victim}{i}', victim) for i in range(3)]
        print(f'  {victim:<4}: ' + ', '.join(f'{x:.2f} s' for x in lat) + ' (goal <= 2 s)')
    return 0


def kill_to_fault(desc_file, log_dir: Path, victim: str) -> float:
    with G.Graph(log_dir) as graph, G.Probe('kill') as probe:
        seen = G.watch(probe)
        G.start_jumper(graph, desc_file, realtime_factor=1.0)
        G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
        time.sleep(1.0)                    # a steady state of heartbeats (not a sync)
        proc = graph.procs[victim]
        t0 = time.monotonic()
        proc.popen.kill()
        probe.wait_for(lambda: seen['state'][-1] == 'FAULT', 60.0, 'FAULT')
        return time.monotonic() - t0


if __name__ == '__main__':
    sys.exit(main())
