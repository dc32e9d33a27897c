"""Sweep throughput: designs per second of jumper_analysis.design.sweep.run_sweep (batch PRB snap +
vectorised S1/S2 + reset margin). Goal: 10,000 designs in <= 1 s. Prints figures only."""
import time

from jumper_analysis.design import sweep
from jumper_description.design.description import load_description


def main():
    desc = load_description()
    sweep.run_sweep(desc, [sweep.parse_vary('alpha_deg=50,55')])   # warm-up (imports)
    for n_alpha, n_l2 in ((10, 10), (100, 100)):
        axes = [sweep.parse_vary(f'alpha_deg=45:65:{n_alpha}'),
                sweep.parse_vary(f'l2_mm=15:35:{n_l2}')]
        for case in ('without', 'with'):
            t0 = time.perf_counter()
            out = sweep.run_sweep(desc, axes, case=case)
            dt = time.perf_counter() - t0
            n = n_alpha * n_l2
            ok = int((out['reason'] == '').sum())
            print(f'{n:6d} designs ({case:7s}): {dt:.3f} s, {n / dt:9.0f} designs/s, '
                  f'{ok} with liftoff')


if __name__ == '__main__':
    main()
