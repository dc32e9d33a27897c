"""The beam core's compiled kernels (models.beam: kernels, assembly_kernel, newton,
saddle_kernel, band_solve, observe) into the JIT cache: ``make build`` runs ``python -m
jumper_sim_node.models.beam.warm`` for the installed and for the source tree (numba keys
its cache by the source's path), so that neither a user's beam run nor a test pays the
cold compile (~40 s CPU: the assembly and the Newton iterations as whole compiled calls;
loaded from the cache, the first snap costs ~0.1 s). It runs what calls every kernel: a
paper-mode snap (the assembly, HHT's and the static Newton iterations, the saddle-point
solves, its energy series) and two steps of the cycle model with their books, their dense
output, the samples of a step and its event values, the ledger's energies, then what a
state shows (models.beam.observe): a sample in motion and at rest and the energies by
part."""
from __future__ import annotations

import sys

from jumper_description import load_description
from jumper_sim_node.integrators import jit
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.beam.snap import simulate_beam_snap
from jumper_sim_node.models.structure import Mode


def warm_cache() -> str:
    """Run every kernel once on the default design. Returns the cache's root."""
    d = load_description()
    simulate_beam_snap(d, 'with')
    model = BeamModel(d, 'with')
    mode = Mode(contact=True, f1_slack=False, xi1=0.5, xi2=0.0)
    y = model.equilibrium('s1')
    step = model.step(0.0, y, 1e-5, 1e-3, mode, 1e-6)
    step = model.step(step.t, step.y, step.h_next, 1e-3, mode, 1e-6)
    model.sample_values(step(0.5 * (step.t_old + step.t)), mode, False)
    model.samples_in(step, [0.5 * (step.t_old + step.t)], mode, False)
    model.event_values(step.y, mode, True)
    model.sample_values(step.y, mode, True)
    model.energies(step.y, mode)
    model.outputs.vertical(step.y.hs.u, step.y.hs.v, step.y.hs.a)
    return str(jit.ROOT)


if __name__ == '__main__':
    print(f'models.beam: the compiled kernels are cached in {warm_cache()}', file=sys.stderr)
