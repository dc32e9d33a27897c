"""Benchmark of the beam-model sweep (sweep --model beam): designs per second with 1 and 2
local workers (jumper_analysis.design.parallel), the same grid each time; prints figures.

A design is the beam model's paper-mode snap (simplified mass, 'with'); worker start-up
(spawned processes importing the workspace and loading the compiled kernels from the JIT
cache) is included, as a user pays it: on 8 designs it is most of the wall time, so the rate
is printed for 8 and for 40 designs (goal: >= 10 designs/s on 2 workers).
"""
from __future__ import annotations

import os
import time

import numpy as np

from jumper_analysis.design.beam_sweep import run_beam_sweep
from jumper_analysis.design.sweep import COLUMNS, KEYS

GRIDS = (8, 40)


def main():
    for n_designs in GRIDS:
        sweep(n_designs)


def sweep(n_designs: int):
    axes = [('alpha_deg', np.linspace(50.0, 60.0, n_designs))]
    load = os.getloadavg()[0]
    print(f'== beam sweep, {n_designs} designs, load average {load:.1f} '
          f'on {os.cpu_count()} cores')
    ref = None
    for workers in (1, 2):
        t0 = time.perf_counter()
        out = run_beam_sweep(None, [], axes, KEYS, COLUMNS, case='with', workers=workers)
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
