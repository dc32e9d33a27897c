"""optimize's speed and quality (issue 25): prints figures only.

1. The search: 10,000 evaluations, 6 variables, 2 objectives, 2 constraints (the issue's
   example), in this process after a warm-up: wall and CPU time, the batch's share
   (sweep.evaluate) and pymoo's, evaluations per second (goal: <= 3 s wall on the 2-core
   machine). The default population 250 (40 generations) beside 500 and 1000 (20 and 10
   generations: faster, a weaker front).
2. Quality: the front's hypervolume against a uniform random search with the same budget
   (the same batch), with one reference point (the worse nadir of the two); the share of
   front points a random design dominates by more than 1 % in both objectives.
3. The base (paper's) design against the front: the height the front reaches at an equal
   or better reset margin with the same actuators; the binding bounds and constraints.
4. The whole CLI as a user runs it (imports, the twin of the best design, the files), and
   ``--confirm 5`` on top (the beam model on local worker processes; goal <= 60 s more).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from jumper_analysis.design import optimize_front as fr
from jumper_analysis.design import optimize_spec as spec
from jumper_analysis.design.optimize_run import base_design
from jumper_analysis.design.optimize_search import Evaluator, run_search
from jumper_description.design.description import load_description

VARY = ('alpha_deg=40:70', 'l1_mm=5:30', 'l2_mm=10:40', 'ei_nmm2=30000:70000', 'a_mm=90:150',
        'b_mm=90:150')
OBJECTIVES = (('jump_height_eq17_m', 1), ('reset_min_margin_n', 1))
CONSTRAINTS = ('reset_min_margin_n>=1', 'f2_stroke_mm<=110')


def problem():
    variables = [spec.parse_variable(t) for t in VARY]
    objectives = [spec.Objective(c, s) for c, s in OBJECTIVES]
    constraints = [spec.parse_constraint(t, variables) for t in CONSTRAINTS]
    return variables, objectives, constraints


def search(desc, n, population, seed):
    variables, objectives, constraints = problem()
    ev = Evaluator(desc, variables, objectives, constraints)
    w0, c0 = time.perf_counter(), time.process_time()
    archive = run_search(ev, evaluations=n, population=population, seed=seed)
    return archive, time.perf_counter() - w0, time.process_time() - c0, ev.seconds


def front_of(archive, objectives):
    """(the feasible designs' objectives, the front's objectives), minimised."""
    f = fr.minimised(archive.rows, objectives)
    ok = np.flatnonzero(archive.feasible)
    return f[ok], f[ok][fr.non_dominated(f[ok])]


def random_search(desc, n, seed):
    variables, objectives, constraints = problem()
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(v.lo, v.hi, n) for v in variables])
    ev = Evaluator(desc, variables, objectives, constraints)
    w0 = time.perf_counter()
    ev(x)
    return ev.archive(), time.perf_counter() - w0


def cli(out, confirm):
    cmd = [sys.executable, '-m', 'jumper_analysis.design.optimize', '--quiet',
           '--evaluations', '10000', '--seed', '1', '--out', str(out)]
    for t in VARY:
        cmd += ['--vary', t]
    for c, _ in OBJECTIVES:
        cmd += ['--maximize', c]
    for t in CONSTRAINTS:
        cmd += ['--constraint', t]
    cmd += ['--confirm', str(confirm)] if confirm else []
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f'optimize failed ({proc.returncode}): {proc.stderr[-800:]}')
    return wall, proc.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--evaluations', type=int, default=10000)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--no-cli', action='store_true', help='skip part 4')
    args = parser.parse_args()
    desc = load_description()
    variables, objectives, constraints = problem()
    n = args.evaluations
    print(f'== optimize, {len(variables)} variables, {len(objectives)} objectives, '
          f'{n} evaluations; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores')
    search(desc, 200, 100, 0)                                   # warm-up: imports
    results = {}
    for population in (250, 500, 1000):
        archive, wall, cpu, batch = search(desc, n, population, args.seed)
        results[population] = archive
        print(f'population {population:4d} x {n // population:3d} generations: {wall:6.2f} s '
              f'wall ({cpu:5.2f} s CPU), batch {batch:5.2f} s, pymoo and the rest '
              f'{wall - batch:4.2f} s; {archive.size / wall:6.0f} evaluations/s; '
              f'{int(archive.feasible.sum())} feasible')
    rand, rwall = random_search(desc, n, 100 + args.seed)
    f_r, front_r = front_of(rand, objectives)
    print(f'random search: {rand.size} designs in one batch {rwall:.2f} s '
          f'({rand.size / rwall:.0f} designs/s), {int(rand.feasible.sum())} feasible')
    fronts = {p: front_of(a, objectives) for p, a in results.items()}
    ref = np.max([fr.reference_point(f_r)] + [fr.reference_point(f) for f, _ in
                                              fronts.values()], axis=0)
    print('hypervolume (reference: jump_height_eq17_m '
          f'{-ref[0]:.3g} m, reset_min_margin_n {-ref[1]:.3g} N):')
    print(f'  random search {fr.hypervolume(front_r, ref):.4f} ({len(front_r)} on its front)')
    for p, (_, front) in fronts.items():
        u_r, u_p = -f_r, -front
        beats = np.all(u_r[:, None, :] > u_p[None, :, :] + 0.01 * np.abs(u_p[None, :, :]),
                       axis=2).any(axis=0)
        print(f'  optimize, population {p:4d}: {fr.hypervolume(front, ref):.4f} '
              f'({len(front)} on the front; {int(beats.sum())} of them dominated by a random '
              'design by > 1 % in both)')
    archive = results[250]
    f_all = fr.minimised(archive.rows, objectives)
    ok = np.flatnonzero(archive.feasible)
    nd = ok[fr.non_dominated(f_all[ok])]
    args_ns = argparse.Namespace(case='with', gravity=0.0)
    base = base_design(desc, variables, constraints, args_ns)
    f_base = fr.minimised({k: np.array([v]) for k, v in base.items() if k != 'reason'},
                          objectives)[0]
    vs = fr.versus_base(f_all[nd], f_base)
    print(f"paper's design: {base['jump_height_eq17_m']:.4f} m at a reset margin of "
          f"{base['reset_min_margin_n']:.3f} N (F2 stroke {base['f2_stroke_mm']:.2f} mm)")
    if vs:
        i = nd[vs['index']]
        row = archive.take([i])
        print(f'  the front at an equal or better margin: {row["jump_height_eq17_m"][0]:.4f} m '
              f'({100 * vs["gain"]:+.1f} %) at {row["reset_min_margin_n"][0]:.3f} N; '
              + ', '.join(f'{v.name} {row[v.name][0]:.4g}' for v in variables))
    for line in fr.binding_words(fr.binding(archive.take(nd), variables, constraints),
                                 variables):
        print(f'  binding: {line}')
    if args.no_cli:
        return
    with tempfile.TemporaryDirectory() as tmp:
        wall, _ = cli(Path(tmp) / 'a', 0)
        print(f'CLI: optimize (10,000 evaluations, the twin of the best design, the files): '
              f'{wall:.2f} s wall')
        wall5, out = cli(Path(tmp) / 'b', 5)
        print(f'CLI with --confirm 5 (beam on {os.cpu_count()} local workers): {wall5:.2f} s '
              f'wall, {wall5 - wall:+.2f} s for the confirmation')
        table = [line for line in out.splitlines()
                 if line.startswith('NN') or (line[:2].isdigit() and not line.endswith('-'))]
        print('the confirmed designs (PRB, twin and beam Eq. 17 heights, the beam\'s rank):')
        print('\n'.join(table))


if __name__ == '__main__':
    main()
