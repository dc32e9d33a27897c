"""Benchmark of the beam-model sweep (sweep --model beam): designs per second with 1 and 2
local workers (jumper_analysis.design.parallel), the same grid each time; prints figures.

A design is the beam model's paper-mode snap (simplified mass, 'with'); worker start-up
(spawned processes importing the workspace) is included, as a user pays it.
"""
from __future__ import annotations

import os
import time

import numpy as np

from jumper_analysis.design.beam_sweep import run_beam_sweep
from jumper_analysis.design.sweep import COLUMNS, KEYS

AXES = [('alpha_deg', np.linspace(50.0, 60.0, 8))]


def main():
    load = os.getloadavg()[0]
    print(f'== beam sweep, {AXES[0][1].size} designs, load average {load:.1f} '
          f'on {os.cpu_count()} cores')
    ref = None
    for workers in (1, 2):
        t0 = time.perf_counter()
        out = run_beam_sweep(None, [], AXES, KEYS, COLUMNS, case='with', workers=workers)
        wall = time.perf_counter() - t0
        n = int(np.isfinite(out['vertical_ke_j']).sum())
        print(f'workers {workers}: {wall:6.2f} s wall, {n / wall:5.2f} designs/s '
              f'({n} lifted off)')
        if ref is None:
            ref = out
        else:
            same = np.array_equal(ref['vertical_ke_j'], out['vertical_ke_j'])
            print(f'  results equal to the serial run: {same}')


if __name__ == '__main__':
    main()
