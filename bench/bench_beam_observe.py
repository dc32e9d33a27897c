#!/usr/bin/env python3
"""The cost of observing a state of the beam cycle model (jumper_sim_node.models.beam):
one sample row (BeamModel.sample_values, the cycle engine asks it at every recorded
state), the energies by part (BeamModel.energies) and the half model's energy
(BeamRig.energy_half: the stepper's numerical-dissipation ledger, twice per step), each
the best of N timings of a loop (us per call), on a state of a step of the default design
('with', S1 at xi1 = 0.5: an exact state and a dense-output one inside the step).

    python bench/bench_beam_observe.py [N]
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ('jumper_description', 'jumper_actuation', 'jumper_sim_node', 'jumper_analysis'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from jumper_description import load_description
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.structure import Mode

LOOP = 200


def best_us(fn, n):
    """Best over n loops of LOOP calls of fn, us per call."""
    best = float('inf')
    for _ in range(n):
        t0 = time.perf_counter()
        for _ in range(LOOP):
            fn()
        best = min(best, time.perf_counter() - t0)
    return best / LOOP * 1e6


def main(n: int = 20) -> None:
    model = BeamModel(load_description(), 'with')
    mode = Mode(contact=True, f1_slack=False, xi1=0.5, xi2=0.0)
    step = model.step(0.0, model.equilibrium('s1'), 1e-5, 1e-3, mode, 1e-6)
    step = model.step(step.t, step.y, step.h_next, 1e-3, mode, 1e-6)
    y, u, v = step.y, step.y.hs.u, step.y.hs.v
    dense = step(0.5 * (step.t_old + step.t))
    model.sample_values(dense, mode, False)            # its refinements, once
    rows = (('sample_values, exact state', lambda: model.sample_values(y, mode, False)),
            ('sample_values, dense state', lambda: model.sample_values(dense, mode, False)),
            ('sample_values, at rest', lambda: model.sample_values(y, mode, True)),
            ('energies', lambda: model.energies(y, mode)),
            ('energy_half', lambda: model.rig.energy_half(u, v)))
    print(f'beam observation cost, best of {n} x {LOOP} calls (us per call):')
    for label, fn in rows:
        fn()
        print(f'   {label:28s} {best_us(fn, n):8.2f}')


if __name__ == '__main__':
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
