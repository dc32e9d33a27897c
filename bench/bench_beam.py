"""Benchmark of the beam model of the snap (jumper_sim_node.models.beam.structure); prints figures.

1. Tolerance sweep of the automated steps (simplified mass, 40 elements, 'without'): the
   coarsest tolerance at which the liftoff time moves < 0.1 % against the next finer one.
2. Snap-to-liftoff wall and CPU time at that tolerance (best of 5 each; goal <= 0.1 s on the
   2-core machine for the simplified model), both cases and mass models, and at the default
   tolerance; Newton iterations (total, per attempted step) and the time per iteration. The
   machine is shared: best-of-N wall time approaches the CPU time when the load allows.
3. Convergence table: 10/20/40/80 elements at the default tolerance, and the step tolerance
   divided by 8 (about halving the step, the error estimate being O(h^3)).
4. The beam's full cycle (jumper_sim_node.models.beam.model on the cycle engine, run by
   cycle_runner.run_full_cycle with the real Sequencer; default design, gravity on):
   phase times, touchdowns, jump, energy ledger and its residual, wall time (goal <= 60 s
   for 'with') and real-time factor; beside the PRB cycle (wall and CPU of both, their
   ratio: goal beam <= 10 s, ratio <= 4) and the beam with a circular leaf (which should
   agree with the PRB to 0.5 %). What a process pays once (the imports, the compiled kernels
   loaded from the JIT cache: 0.7 s for the beam) is timed apart, on the cycle up to its
   snap run first, and printed beside a fresh process's total.

``python bench/bench_beam.py cycle [with] [without]`` runs section 4 only (default 'with').
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ('jumper_description', 'jumper_actuation', 'jumper_sim_node', 'jumper_analysis'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from jumper_analysis.metrics.jump import jump_metrics
from jumper_description import load_description
from jumper_sim_node.cycle.engine import CycleEngine, CycleError
from jumper_sim_node.cycle.runner import run_full_cycle
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.beam.snap import simulate_beam_snap
from jumper_sim_node.models.beam.structure import DEFAULT_TOL
from jumper_sim_node.models.prb.model import PrbModel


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


def _cycle_row(label, res):
    j, led = res.jump, res.ledger
    t_end = float(res.history['t'][-1])
    phases = ' '.join(f'{p} {t:.4f}' for p, t in res.phases)
    td = sum(1 for e in res.events if e['name'] == 'touchdown')
    hops = sum(1 for e in res.events if e['name'] in ('hop', 'liftoff'))
    print(f'   {label}: completed {res.completed} {res.failure or ""}')
    print(f'      phases (s): {phases}')
    if j.get('jumped'):
        print(f'      onset {j["snap_onset_time"]:.4f} s, onset -> liftoff '
              f'{j["transition_time"] * 1e3:.3f} ms, KE {j["ke_vertical"]:.4f} J, Eq. 17 '
              f'{j["eq17_height"]:.4f} m, COM rise {j.get("com_rise", float("nan")):.4f} m, '
              f'flight {j.get("flight_time", float("nan")):.4f} s')
    if 'precursor_flights' in j:
        print(f'      the snap\'s flights (jumper_sim_node.cycle.flights): '
              f'{j["precursor_flights"]} precursor(s) '
              f'({j["precursor_air_time_s"] * 1e3:.3f} ms in the air, largest COM rise '
              f'{j["precursor_largest_rise_m"] * 1e3:.3f} mm), the jump, '
              f'{j["later_flights"]} later bout(s) to the end of the run '
              f'({j["later_air_time_s"]:.3f} s in the air, largest rise '
              f'{j["later_largest_rise_m"] * 1e3:.1f} mm)')
    print(f'      all contact events: touchdowns {td}, liftoffs {hops}; ledger (J): initial '
          f'{led["initial_mechanical"]:.4f}, actuator work {led["actuator_work"]:+.4f}, '
          f'F1 slack {led["f1_slack_exchange"]:+.4f}, damping {-led["damping_dissipated"]:+.4f}, '
          f'numerical {-led.get("numerical_dissipated", 0.0):+.4f}, '
          f'impacts {-led["impact_loss"]:+.4f}, relaxation {-led["quasistatic_relaxation"]:+.4f},'
          f' final {led["mechanical"]:.4f}; residual {led["residual"]:.2e} J = '
          f'{led["relative_residual"]:.2e} of the S1 strain energy')
    print(f'      wall {res.wall_time_s:.1f} s for {t_end:.2f} s simulated: real-time factor '
          f'{t_end / res.wall_time_s:.2f}' + ('  (goal: wall <= 60 s)' if label == 'beam' else ''))


def beam_cycle(d, cases=('with',)):
    print('4. full cycle, default design, gravity on')
    for case in cases:
        print(f'   case {case!r}')
        cost, first = {}, {}
        for model in ('beam', 'prb'):
            # what a process pays once (the imports the models make when first built, their
            # compiled kernels loaded from the JIT cache), timed apart: the cycle to its snap
            t0, c0 = time.perf_counter(), time.process_time()
            run_full_cycle(d, case=case, model=model, stop_at_phase='SNAPPING')
            first[model] = (time.perf_counter() - t0, time.process_time() - c0)
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                res = run_full_cycle(d, case=case, model=model)
            except CycleError as exc:
                print(f'   {model}: failed after {time.perf_counter() - t0:.1f} s wall: {exc}')
                break
            cost[model] = (time.perf_counter() - t0, time.process_time() - c0)
            _cycle_row(model, res)
        if len(cost) == 2:
            (bw, bc), (pw, pc) = cost['beam'], cost['prb']
            print(f'   beam cycle {bw:.1f} s wall ({bc:.1f} s CPU), PRB cycle {pw:.1f} s wall '
                  f'({pc:.1f} s CPU): ratio beam/PRB {bw / pw:.1f} wall, {bc / pc:.1f} CPU '
                  '(goal: beam <= 10 s, ratio <= 4)')
            (fw, fc), (gw, gc) = first['beam'], first['prb']
            print(f'   before them, once in this process (imports, the compiled kernels loaded, '
                  f'the cycle up to the snap): beam {fw:.1f} s wall ({fc:.1f} s CPU), PRB '
                  f'{gw:.1f} s wall ({gc:.1f} s CPU): a fresh process\'s first beam cycle '
                  f'<= {fw + bw:.1f} s wall')
    print('   circular leaf (beam) against the PRB, case with, one driver for both')
    rows = {}
    for label, model in (('prb', PrbModel(d, 'with')),
                         ('beam, circular leaf', BeamModel(d, 'with', circular=True))):
        eng = CycleEngine(model, d, start='s1')
        t0 = time.perf_counter()
        try:
            run_full_cycle(d, cycle=eng)
        except CycleError as exc:
            print(f'      {label}: failed at t = {eng.t:.4f} s in {eng.phase}: {exc}')
            return
        rows[label] = eng
        wall_s = time.perf_counter() - t0
        td = sum(1 for e in eng.events if e['name'] == 'touchdown')
        print(f'      {label:20s} phases ' + ' '.join(f'{p} {t:.5f}' for p, t in eng.phase_log)
              + f'; liftoff {eng.liftoff.t:.6f} s KE {eng.liftoff.ke_vertical:.5f} J; '
              f'touchdowns {td}; residual {eng.ledger["relative_residual"]:.1e}; wall '
              f'{wall_s:.1f} s')
    a, b = rows['beam, circular leaf'], rows['prb']
    worst = max(abs(ta / tb - 1.0) for (_, ta), (_, tb) in zip(a.phase_log[1:],
                                                             b.phase_log[1:]))
    print(f'      largest relative difference of the phase times {worst * 100:.3f} %, '
          f'liftoff KE {(a.liftoff.ke_vertical / b.liftoff.ke_vertical - 1) * 100:+.3f} %')


def main():
    d = load_description()
    if sys.argv[1:2] == ['cycle']:
        beam_cycle(d, tuple(sys.argv[2:]) or ('with',))
        return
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
    beam_cycle(d)


if __name__ == '__main__':
    main()
