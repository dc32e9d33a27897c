"""Benchmark of the beam model of the snap (jumper_sim_node.beam); prints figures.

1. Tolerance sweep of the automated steps (simplified mass, 40 elements, 'without'): the
   coarsest tolerance at which the liftoff time moves < 0.1 % against the next finer one.
2. Snap-to-liftoff wall and CPU time at that tolerance (best of 5 each; goal <= 0.1 s on the
   2-core machine for the simplified model), both cases and mass models, and at the default
   tolerance; Newton iterations (total, per attempted step) and the time per iteration. The
   machine is shared: best-of-N wall time approaches the CPU time when the load allows.
3. Convergence table: 10/20/40/80 elements at the default tolerance, and the step tolerance
   divided by 8 (about halving the step, the error estimate being O(h^3)).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ('jumper_description', 'jumper_actuation', 'jumper_sim_node', 'jumper_analysis'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from jumper_analysis.jump_metrics import jump_metrics  # noqa: E402
from jumper_description import load_description  # noqa: E402
from jumper_sim_node.beam import DEFAULT_TOL, simulate_beam_snap  # noqa: E402


def wall(fn, repeat=5):
    """(best wall s, best CPU s, last result) over ``repeat`` runs."""
    best = cpu = float('inf')
    out = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return best, cpu, out


def main():
    d = load_description()
    print('1. tolerance sweep (simplified, 40 elements, without)')
    print(f'{"tol":>8} {"steps":>6} {"rej":>4} {"t_lift ms":>10} {"KE J":>8} {"move %":>7}')
    tols = [1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7]
    res = {tol: simulate_beam_snap(d, 'without', tol=tol) for tol in tols}
    coarsest = None
    for i, tol in enumerate(tols):
        r = res[tol]
        ke = jump_metrics(r.trajectory).vertical_ke_j
        move = (abs(r.liftoff_time / res[tols[i + 1]].liftoff_time - 1) * 100
                if i + 1 < len(tols) else float('nan'))
        if coarsest is None and move < 0.1:
            coarsest = tol
        print(f'{tol:8.0e} {r.steps:6d} {r.rejected_steps:4d} {r.liftoff_time * 1e3:10.4f} '
              f'{ke:8.4f} {move:7.3f}')
    print(f'   coarsest converged tolerance: {coarsest:.0e} (default {DEFAULT_TOL:.0e})')
    print('2. snap-to-liftoff time (best of 5; includes assembly, placement and the series)')
    for tol in sorted({coarsest, DEFAULT_TOL}, reverse=True):
        for case in ('without', 'with'):
            for mm in ('simplified', 'distributed'):
                w, c, r = wall(lambda: simulate_beam_snap(d, case, mass_model=mm, tol=tol))
                print(f'   tol {tol:.0e} {case:8s} {mm:12s} wall {w * 1e3:6.1f} ms  cpu '
                      f'{c * 1e3:6.1f} ms  steps {r.steps:4d}+{r.rejected_steps:<3d} Newton '
                      f'{r.newton_iterations:4d} ({r.mean_newton_iterations:.2f}/step, '
                      f'{c / r.newton_iterations * 1e6:4.0f} us per iteration overall)  t_lift '
                      f'{r.liftoff_time * 1e3:.4f} ms' + ('  (goal <= 100 ms)'
                                                        if mm == 'simplified' else ''))
    print('3. convergence (simplified, without | with): t_lift ms, vertical KE J')
    for ne in (10, 20, 40, 80):
        cells = []
        for case in ('without', 'with'):
            j = jump_metrics(simulate_beam_snap(d, case, n_elements=ne).trajectory)
            cells.append(f'{j.transition_time_s * 1e3:8.4f} {j.vertical_ke_j:7.4f}')
        print(f'   {ne:3d} elements, tol {DEFAULT_TOL:.0e}: ' + ' | '.join(cells))
    for ne in (40,):
        cells = []
        for case in ('without', 'with'):
            j = jump_metrics(simulate_beam_snap(d, case, n_elements=ne,
                                                tol=DEFAULT_TOL / 8).trajectory)
            cells.append(f'{j.transition_time_s * 1e3:8.4f} {j.vertical_ke_j:7.4f}')
        print(f'   {ne:3d} elements, tol {DEFAULT_TOL / 8:.1e}: ' + ' | '.join(cells))


if __name__ == '__main__':
    main()
