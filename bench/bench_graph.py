#!/usr/bin/env python3
"""Node-graph benchmark (PRB model, realtime_factor 0): wall time from the /jumper/snap
request to /jumper/jump (goal <= 1.5 s) and the fraction of the snap's kinematic samples the
analysis node received (goal 100 %), in paper mode (snap = release) and in s1 mode (snap =
heat F1 until the tape buckles). Also the paper-mode /jumper/jump against the report's twin
row. Prints figures; asserts nothing.

Run inside the sourced install (``make bench``).
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'tests'))

import graph as G  # noqa: E402

KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'peak_contact_force_n')


def one_snap(start: str, desc_file: Path, log_dir: Path) -> dict:
    with G.Graph(log_dir) as graph, G.Probe('bench') as probe:
        seen = G.watch(probe)
        G.start_jumper(graph, desc_file, start=start, case='with')
        t_up = time.monotonic()
        G.wait_state(probe, seen, 'READY_S1', 60.0, graph)
        t_ready = time.monotonic()
        t0 = time.monotonic()
        ans = probe.trigger('/jumper/snap')
        if not ans.success:
            raise RuntimeError(ans.message)
        probe.wait_for(lambda: seen['jump'], 60.0, '/jumper/jump')
        t1 = time.monotonic()
        jump = seen['jump'][-1]
        return {'start_to_ready_s': t_ready - t_up, 'snap_to_jump_s': t1 - t0, 'jump': jump,
                'received': jump['snap_samples_received'],
                'expected': jump['snap_samples_expected']}


def main() -> int:
    env = G.setup_environment()
    work = Path(tempfile.mkdtemp(prefix='bench-graph-'))
    desc_file = G.write_description(work / 'design.yaml')
    print(f'node graph bench (ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}, realtime_factor 0, '
          f'PRB model, 20 kHz stream, logs in {work})')
    ref = G.reference_jump(desc_file, 'with')
    for start, runs in (('paper', 3), ('s1', 2)):
        results = [one_snap(start, desc_file, work / f'{start}{i}') for i in range(runs)]
        walls = [r['snap_to_jump_s'] for r in results]
        frac = [r['received'] / r['expected'] for r in results]
        print(f'\nstart {start}: {runs} runs')
        print(f'  graph up to READY_S1        : '
              f'{statistics.median(r["start_to_ready_s"] for r in results):.3f} s (median)')
        print(f'  snap request -> /jumper/jump: median {statistics.median(walls):.3f} s, '
              f'max {max(walls):.3f} s (goal <= 1.5 s)')
        print('  snap samples received       : '
              + ', '.join(f'{int(r["received"])}/{int(r["expected"])}' for r in results)
              + f' -> {100 * min(frac):.2f} % min (goal 100 %)')
        jump = results[-1]['jump']
        if start == 'paper':
            print('  /jumper/jump vs report twin row (same function, same grid):')
            for k in KEYS:
                print(f'    {k:<22} {jump[k]:.9g} vs {ref[k]:.9g}  '
                      f'({100 * (jump[k] / ref[k] - 1):+.5f} %)')
        else:
            spread = max(r['jump']['jump_height_eq17_m'] for r in results) - \
                min(r['jump']['jump_height_eq17_m'] for r in results)
            print(f'  Eq. 17 height {jump["jump_height_eq17_m"]:.4f} m, transition '
                  f'{1e3 * jump["transition_time_s"]:.3f} ms; spread of the height over '
                  f'runs {1e3 * spread:.2f} mm')
    return 0


if __name__ == '__main__':
    sys.exit(main())
