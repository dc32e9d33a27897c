"""The search of ``optimize`` (no rclpy): pymoo's NSGA-II (two or more objectives) or its
genetic algorithm (one objective) over the variables' box, each generation's whole
population evaluated as one batch by :func:`jumper_analysis.design.sweep.evaluate` (the
sweep's vectorised PRB code, not a copy).

Feasibility is one pymoo inequality, the total violation ``G <= 0``: the user's constraints
(relative violations, :class:`~jumper_analysis.design.optimize_spec.Constraint`) plus
:data:`BUILT_IN_VIOLATION` for a design the batch cannot run (no S1 or S2, also with the
cold actuators in either case, as the cycle engine needs them; no liftoff; an invalid
geometry: the sweep's ``reason``, kept with the design). NSGA-II ranks feasible
designs by non-domination and crowding and infeasible ones by their violation, so a search
that starts among infeasible designs is led towards the feasible ones.

Every evaluated design is kept (:class:`Archive`): the front is taken from all of them, not
only the last population. The random generator is pymoo's, seeded by ``seed``, and the
evaluation is deterministic, so a run is bit-reproducible.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from jumper_analysis.design import sweep
from jumper_analysis.design.optimize_spec import OptimizeError

#: the violation of a design the batch cannot run (far above any constraint's)
BUILT_IN_VIOLATION = 1e3
#: a design must be bistable with its cold actuators in both cases: report computes both,
#: and the graph runs either (-p case:=...), from the cycle engine's S1 and S2
BISTABLE_IN = ('with', 'without')
#: default number of generations, and the bounds of the default population (budget /
#: generations). A batch call costs ~0.15-0.3 s whatever its size up to ~1000 designs (the
#: fixed-step march runs as long as its slowest design) plus ~0.1 ms a design, so the cost
#: of a run is about its number of generations. 40 keeps the front good: on the 6-variable
#: problem of bench_optimize with 10,000 evaluations, over seeds 1-5, a uniform random
#: search of the same budget dominated no front point by more than 1 % in both objectives
#: with 40 generations of 250, one point at one seed with 20 of 500, and more with 10 of
#: 1000 (docs/optimize.md)
DEFAULT_GENERATIONS = 40
POPULATION_RANGE = (50, 1000)


def default_population(evaluations: int) -> int:
    lo, hi = POPULATION_RANGE
    return int(min(hi, max(lo, evaluations // DEFAULT_GENERATIONS)))


@dataclass
class Archive:
    """Every evaluated design: the variables' values (rounded where integer), sweep's
    columns, the total violation and the generation (0 = the initial population)."""

    rows: dict              # column -> (N,) array
    violation: np.ndarray   # (N,)
    generation: np.ndarray  # (N,) int

    @property
    def size(self) -> int:
        return int(self.violation.size)

    @property
    def feasible(self) -> np.ndarray:
        return self.violation <= 0.0

    def take(self, idx) -> dict:
        return {k: v[idx] for k, v in self.rows.items()}


def violations(rows: dict, constraints) -> tuple:
    """(total violation (N,), per-constraint violations {text: (N,)}): built-in failures
    add BUILT_IN_VIOLATION; a constraint on a NaN column adds nothing (the built-in counts)."""
    failed = rows['reason'] != ''
    total = np.where(failed, BUILT_IN_VIOLATION, 0.0)
    each = {}
    for c in constraints:
        v = c.violation(rows[c.column])
        each[c.text] = v
        total = total + np.where(np.isfinite(v), v, 0.0)
    return total, each


class Evaluator:
    """The designs of an (N, n_var) array through sweep.evaluate; collects the archive."""

    def __init__(self, desc, variables, objectives, constraints, *, case='with',
                 gravity=0.0):
        self.desc, self.variables = desc, list(variables)
        self.objectives, self.constraints = list(objectives), list(constraints)
        self.case, self.gravity = case, gravity
        self._parts: list = []
        self.generation = 0
        self.seconds = 0.0          # wall time inside the batch evaluation

    def values(self, x: np.ndarray) -> dict:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        out = {}
        for j, v in enumerate(self.variables):
            col = np.clip(x[:, j], v.lo, v.hi)
            out[v.name] = np.round(col) if v.integer else col
        return out

    def __call__(self, x: np.ndarray) -> tuple:
        """(F (N, n_obj) to minimise, G (N, 1), rows) of the designs ``x``."""
        t0 = time.perf_counter()
        rows = sweep.evaluate(self.desc, self.values(x), case=self.case, gravity=self.gravity,
                              bistable_in=BISTABLE_IN)
        self.seconds += time.perf_counter() - t0
        total, _ = violations(rows, self.constraints)
        f = np.column_stack([o.minimised(rows[o.column]) for o in self.objectives])
        f = np.where(np.isfinite(f), f, 0.0)     # unused: infeasible ranks by violation
        self._parts.append((rows, total, np.full(total.size, self.generation)))
        self.generation += 1
        return f, total[:, None], rows

    def archive(self) -> Archive:
        keys = list(self._parts[0][0])
        rows = {k: np.concatenate([p[0][k] for p in self._parts]) for k in keys}
        return Archive(rows, np.concatenate([p[1] for p in self._parts]),
                       np.concatenate([p[2] for p in self._parts]))


def run_search(evaluator: Evaluator, *, evaluations: int, population: int, seed: int,
               progress=None) -> Archive:
    """pymoo's NSGA-II (or GA for one objective) for ``evaluations // population``
    generations of ``population`` designs. ``progress(generation, generations, archive
    summary dict)`` after each generation."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    if population < 2:
        raise OptimizeError(f'--population must be >= 2, got {population}')
    if evaluations < population:
        raise OptimizeError(f'--evaluations {evaluations} is below one population '
                            f'({population})')
    generations = evaluations // population
    xl = np.array([v.lo for v in evaluator.variables])
    xu = np.array([v.hi for v in evaluator.variables])
    n_obj = len(evaluator.objectives)
    state = {'best': None, 'feasible': 0, 'n': 0}

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=xl.size, n_obj=n_obj, n_ieq_constr=1, xl=xl, xu=xu)

        def _evaluate(self, x, out, *args, **kwargs):
            f, g, _rows = evaluator(x)
            out['F'], out['G'] = f, g
            if progress is not None:
                _progress_state(state, f, g[:, 0])
                progress(evaluator.generation, generations, state)

    algorithm = (NSGA2(pop_size=population) if n_obj > 1
                 else GA(pop_size=population, eliminate_duplicates=True))
    minimize(_Problem(), algorithm, ('n_gen', generations), seed=seed, verbose=False)
    return evaluator.archive()


def _progress_state(state: dict, f, g) -> None:
    ok = g <= 0.0
    state['n'] += g.size
    state['feasible'] += int(ok.sum())
    if ok.any():
        best = float(np.min(f[ok, 0]))
        state['best'] = best if state['best'] is None else min(state['best'], best)


def progress_bar(objective, stream=None, enabled=True):
    """progress(generation, generations, state) drawing one line on stderr: the
    generations, the best value of the first objective so far and the feasible share.
    Drawn only when ``enabled`` and the stream is a terminal."""
    import sys

    from jumper_description.console import on_terminal

    def show(gen, total, state):
        out = sys.stderr if stream is None else stream
        if not enabled or not on_terminal(out):
            return
        width = 24
        k = int(width * gen / total) if total else width
        best = ('-' if state['best'] is None
                else f'{-objective.sense * state["best"]:.6g}')
        share = 100.0 * state['feasible'] / max(state['n'], 1)
        out.write(f'\roptimize [{"#" * k}{"." * (width - k)}] generation {gen}/{total}, '
                  f'best {objective.column} {best}, feasible {share:.0f} %')
        if gen >= total:
            out.write('\n')
        out.flush()
    return show


__all__ = [
    'BISTABLE_IN',
    'BUILT_IN_VIOLATION',
    'DEFAULT_GENERATIONS',
    'POPULATION_RANGE',
    'Archive',
    'Evaluator',
    'default_population',
    'progress_bar',
    'run_search',
    'violations',
]
