"""Benchmark of the paper-mode 1-DOF snap (jumper_sim_node.models.prb.snap); prints figures.

1. Results vs Santer Table 1 (analytic model), gravity 0 (Eq. 4) and gravity on.
2. Convergence of RK4 in the step, and the coarsest step at which the liftoff time and the
   vertical KE move < 0.1 % from the adaptive (DOP853, rtol 1e-12) reference.
3. Wall time of simulate_snap per case at that step and at the default step (goal <= 2 ms).
4. batch_snap throughput for 10,000 designs (goal <= 1 s).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for pkg in ('jumper_description', 'jumper_actuation', 'jumper_sim_node'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from jumper_description import load_description
from jumper_sim_node.models.prb.batch import DEFAULT_BATCH_DT, batch_snap
from jumper_sim_node.models.prb.kinematics import Geometry
from jumper_sim_node.models.prb.snap import DEFAULT_DT, simulate_snap

D = load_description()
G = D.environment.gravity
READINGS = (('without', 'without', None), ('with', 'with', None), ('with, 2*F2', 'with', 2))
PAPER = {'without': (0.0061, 0.174, 0.254), 'with': (0.0072, 0.100, 0.146)}
DTS = (4e-3, 3e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5, 2.5e-5)


def best_time(fn, repeat=7, number=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def main() -> None:
    print('== Paper-mode snap vs Table 1 (analytic model); RK4 dt = '
          f'{DEFAULT_DT * 1e6:g} us, liftoff located in the step')
    print(f'{"reading":<12} {"g":>5} {"t (ms)":>8} {"KE (J)":>8} {"s17 (m)":>8} '
          f'{"s_com (m)":>9} {"paper t/KE/s":>20}')
    for name, case, f2 in READINGS:
        for grav in (0.0, G):
            lo = simulate_snap(D, case, gravity=grav, f2_springs_per_half=f2).liftoff
            ref = PAPER.get(name)
            paper = f'{ref[0] * 1e3:.1f}/{ref[1]:.3f}/{ref[2]:.3f}' if ref and grav == 0 \
                else ''
            print(f'{name:<12} {grav:>5.2f} {lo.t * 1e3:>8.3f} {lo.ke_vertical:>8.4f} '
                  f'{lo.eq17_height(G):>8.4f} {lo.com_height(G):>9.4f} {paper:>20}')

    print('\n== RK4 step convergence (gravity 0) vs DOP853 rtol 1e-12')
    chosen = {}
    for name, case, f2 in READINGS:
        ref = simulate_snap(D, case, integrator='adaptive', f2_springs_per_half=f2).liftoff
        coarsest = None
        rows = []
        for dt in DTS:
            r = simulate_snap(D, case, dt=dt, f2_springs_per_half=f2)
            et = abs(r.liftoff.t / ref.t - 1.0)
            ek = abs(r.liftoff.ke_vertical / ref.ke_vertical - 1.0)
            rows.append((dt, r.steps, et, ek, r.energy_drift))
        # coarsest step from which on every finer step stays within 0.1 %
        for dt, _, et, ek, _ in reversed(rows):
            if et >= 1e-3 or ek >= 1e-3:
                break
            coarsest = dt
        chosen[name] = coarsest
        print(f'-- {name}')
        print(f'   {"dt (us)":>8} {"steps":>6} {"|dt_lift|":>10} {"|dKE|":>10} {"E drift":>10}')
        for dt, n, et, ek, drift in rows:
            print(f'   {dt * 1e6:>8.1f} {n:>6d} {et:>10.2e} {ek:>10.2e} {drift:>10.2e}')
        print(f'   coarsest step with < 0.1 %: {coarsest * 1e6:g} us')

    print('\n== simulate_snap wall time per case (best of 7 x 5), goal <= 2 ms')
    for name, case, f2 in READINGS:
        dt = chosen[name]
        t_conv = best_time(lambda c=case, s=dt, f=f2:
                           simulate_snap(D, c, dt=s, f2_springs_per_half=f))
        t_def = best_time(lambda c=case, f=f2: simulate_snap(D, c, f2_springs_per_half=f),
                          number=2)
        t_ad = best_time(lambda c=case, f=f2: simulate_snap(D, c, integrator='adaptive',
                                                            f2_springs_per_half=f), number=2)
        print(f'   {name:<12} converged dt {dt * 1e6:g} us: {t_conv * 1e3:6.2f} ms   '
              f'default dt {DEFAULT_DT * 1e6:g} us: {t_def * 1e3:6.2f} ms   '
              f'adaptive: {t_ad * 1e3:6.2f} ms')

    n = 10_000
    rng = np.random.default_rng(0)
    g0 = Geometry.from_description(D)
    spread = replace(g0, alpha=np.radians(rng.uniform(45.0, 65.0, n)),
                     ei=g0.ei * rng.uniform(0.5, 1.5, n))
    same = replace(g0, a=np.full(n, g0.a))
    print(f'\n== batch_snap, {n} designs, dt = {DEFAULT_BATCH_DT * 1e6:g} us, goal <= 1 s')
    for label, geo in (('identical designs', same),
                       ('alpha 45-65 deg, EI x0.5-1.5', spread)):
        for case in ('without', 'with'):
            t0 = time.perf_counter()
            b = batch_snap(geo, D.tape_law, D.actuation.niti, case=case)
            el = time.perf_counter() - t0
            print(f'   {label:<30} {case:<8} {el:6.3f} s  {n / el:9.0f} designs/s  '
                  f'{int(b.success.sum())} lifted off, {b.steps} steps')


if __name__ == '__main__':
    main()
