"""Benchmark of the PRB full actuation cycle (jumper_sim_node.cycle, model prb); prints figures.

1. run_full_cycle per case (best of 3): wall time, simulated time, samples, phases, jump,
   ledger closure, and the speed-up over the figures before the scalar fast path.
2. Stepping throughput of the PRB CycleEngine.advance (make_cycle) in 1 ms chunks (the
   simulator node's use), in simulated seconds per wall second, at the default rates
   (20 kHz / 200 Hz): quasistatic (S1 at rest, F2 cooling), dynamic (paper-mode snap,
   flight, landing) and the node's whole cycle driven by the thermal law (1 ms chunks all
   the way); the goal is >= 1 simulated s per wall s in the dynamic phases (the node's
   realtime_factor 1).
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ('jumper_description', 'jumper_actuation', 'jumper_sim_node'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from jumper_actuation.laws import niti
from jumper_description import load_description
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.runner import run_full_cycle

D = load_description()

#: The same figures before the scalar fast path (commit 01f179f: numpy prb_dynamics in the
#: right-hand side, scipy's DOP853 object per call), measured on this 2-core machine at load
#: ~0.5 right before the change: the reference of the goals printed below.
BEFORE_FULL_CYCLE_S = {'without': 16.71, 'with': 16.02}
BEFORE_STEPPING = {'quasistatic: S1 at rest': 5.42,
                   'quasistatic: S1, F1 warming to 0.3 (no snap)': 2.10,
                   'dynamic: paper-mode snap + 30 ms': 0.22, 'dynamic: flight': 0.38,
                   'dynamic: landing, hops, settling (1 s)': 0.51,
                   'node cycle, 1 ms chunks, to the end of the reset': 0.82}
GOAL_SPEEDUP = 5.0          # run_full_cycle wall time
GOAL_REALTIME = 1.0         # sim s per wall s in 1 ms calls, snap / flight / settling


def full_cycles():
    print('1. run_full_cycle (default schedule, 20 kHz / 200 Hz)')
    print(f'{"case":8s} {"wall s":>7s} {"sim s":>6s} {"samples":>8s} {"t_lift ms":>9s} '
          f'{"KE_v J":>7s} {"Eq.17 m":>7s} {"com m":>6s} {"|res|/U_S1":>10s}  phases')
    for case in ('without', 'with'):
        r = min((run_full_cycle(D, case=case) for _ in range(3)), key=lambda x: x.wall_time_s)
        j = r.jump
        print(f'{case:8s} {r.wall_time_s:7.2f} {r.schedule["end"]:6.2f} {len(r.history["t"]):8d} '
              f'{1e3 * j["transition_time"]:9.3f} {j["ke_vertical"]:7.4f} '
              f'{j["eq17_height"]:7.4f} {j["com_ballistic_height"]:6.4f} '
              f'{r.ledger["relative_residual"]:10.2e}  {"-".join(r.phase_sequence)}')
        speedup = BEFORE_FULL_CYCLE_S[case] / r.wall_time_s
        print(f'         best of 3; {speedup:.1f}x faster than the stored time before the '
              f'scalar fast path, {BEFORE_FULL_CYCLE_S[case]:.2f} s (goal >= '
              f'{GOAL_SPEEDUP:.0f}x; that reference was measured once, so the ratio moves '
              'with the machine\'s speed, up to 2x within an hour)')
        led = r.ledger
        print('         ledger (J): ' + ', '.join(
            f'{k} {led[k]:.4f}' for k in ('initial_mechanical', 'mechanical', 'actuator_work',
                                          'f1_slack_exchange', 'damping_dissipated',
                                          'impact_loss', 'quasistatic_relaxation')))


def stepping(label, cyc, t_end, fractions, chunk=1e-3):
    n = round((t_end - cyc.t) / chunk)
    t0 = cyc.t
    k0 = round(t0 / chunk)
    samples = 0
    wall = time.perf_counter()
    for i in range(1, n + 1):
        t = (k0 + i) * chunk
        samples += len(cyc.advance(t, *fractions(t)))
    wall = time.perf_counter() - wall
    sim = cyc.t - t0
    note = ''
    if label in BEFORE_STEPPING:
        note = f'  (before {BEFORE_STEPPING[label]:.2f}'
        if label.startswith('dynamic'):
            ok = sim / wall >= GOAL_REALTIME
            note += f'; goal >= {GOAL_REALTIME:.0f}: {"met" if ok else "NOT met"}'
        note += ')'
    print(f'{label:44s} {sim:6.3f} sim s  {wall:7.3f} wall s  {sim / wall:7.2f} sim s/wall s'
          f'  {samples:7d} samples  ({1e6 * wall / n:6.0f} us/call){note}')


def throughput():
    print('\n2. CycleEngine.advance (prb) in 1 ms chunks (node use), default rates')
    c = make_cycle(D, case='with')
    sp = D.actuation.niti
    stepping('quasistatic: S1 at rest', c, 1.0, lambda t: (0.0, 0.0))
    stepping('quasistatic: S1, F1 warming to 0.3 (no snap)', c, 2.0,
             lambda t: (0.3 * (1.0 - math.exp(-(t - 1.0) / sp.heating_time_constant)), 0.0))
    c = make_cycle(D, start='paper', case='with')
    c.release()
    stepping('dynamic: paper-mode snap + 30 ms', c, 0.03, lambda t: (0.0, 0.0))
    stepping('dynamic: flight', c, 0.40, lambda t: (0.0, 0.0))
    stepping('dynamic: landing, hops, settling (1 s)', c, 1.40, lambda t: (0.0, 0.0))

    # the node's whole cycle: thermal law per 1 ms chunk, same schedule as run_full_cycle
    c = make_cycle(D, case='with')
    xi = [0.0, 0.0]
    stage = ['wait']

    def drive(t):
        heat1 = stage[0] == 'heat_f1'
        heat2 = stage[0] == 'heat_f2'
        xi[0] = niti.advance_fraction(xi[0], heat1, 1e-3, sp)
        xi[1] = niti.advance_fraction(xi[1], heat2, 1e-3, sp)
        if stage[0] == 'wait' and t >= 0.1:
            stage[0] = 'heat_f1'
        elif stage[0] == 'heat_f1' and c.phase == 'S2':
            stage[0] = 'cool_f1'
        elif stage[0] == 'cool_f1' and xi[0] < 0.05:
            stage[0] = 'heat_f2'
        elif stage[0] == 'heat_f2' and c.phase == 'S1':
            stage[0] = 'cool_f2'
        return tuple(xi)
    stepping('node cycle, 1 ms chunks, to the end of the reset', c, 16.0, drive)
    print(f'{"":44s} phases {"-".join(p for p, _ in c.phase_log)}')


if __name__ == '__main__':
    full_cycles()
    throughput()
