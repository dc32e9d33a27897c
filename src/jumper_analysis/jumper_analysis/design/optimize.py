"""``optimize``: the best buildable jumpers for a designer's objectives and constraints, on
the sweep's vectorised PRB batch (``sweep.evaluate``), with pymoo's NSGA-II; the beam model
and the live graph's own figure confirm them.

    optimize --vary alpha_deg=40:70 --vary l1_mm=5:30 --vary l2_mm=10:40 \\
             --maximize jump_height_eq17_m --maximize reset_min_margin_n \\
             --constraint 'reset_min_margin_n>=1' --constraint 'f2_stroke_mm<=110' \\
             --case with --evaluations 10000 --seed 1 --confirm 5 --out reports/optimize

* ``--vary KEY=LO:HI``: a continuous variable, any key of ``sweep --vary`` (same names);
  other description keys go with ``--set``. ``--maximize`` / ``--minimize COLUMN``: any
  numeric column of ``sweep.csv`` (a varied key or an output), in the order given (the
  first orders the front). ``--constraint 'COLUMN<=V'`` or ``'COLUMN>=V'``; built in and
  always on: S1 and S2 exist, liftoff occurs, the geometry is valid (a design failing one
  keeps the sweep's reason).
* One objective: pymoo's GA, the best design. Two or more: NSGA-II, the Pareto front of
  every design evaluated. Each generation is one batch; ``--seed`` makes the run
  bit-reproducible (everything but the wall times in front.json).
* ``--confirm K``: K designs spread along the front through the beam model, on local
  processes (``--workers``) or a Dask cluster (``--scheduler``), as ``sweep --model beam``.
  The first front design (and every confirmed one) also gets the figure the live graph
  reports in paper mode (``twin_*`` columns; optimize_confirm).
* Outputs in ``--out`` (default reports/optimize): front.csv, front.json, front.png,
  designs/NN.yaml (one partial description per front design, NN in front order).

Exit 0 with a feasible front; 1 when no design is feasible (the least-violating designs are
written, the binding constraint named); 2 on a bad request, with one line on stderr and
nothing written. A progress bar goes to stderr when it is a terminal, unless ``--quiet``.
The modules: optimize_spec (the request), optimize_search (pymoo on the batch),
optimize_front (the front and what is read off it), optimize_confirm (beam, twin),
optimize_output (files) and optimize_plot (front.png); docs/optimize.md.
"""
from __future__ import annotations

import argparse
import math
import sys

from jumper_analysis.design import optimize_spec as spec
from jumper_analysis.design.optimize_spec import OptimizeError
from jumper_analysis.design.options import (
    add_batch_options,
    add_design_options,
    add_executor_options,
)
from jumper_analysis.design.sweep import KEYS, NUMERIC
from jumper_description.console import out_dir_problem, quiet_pipe
from jumper_description.design.description import DescriptionError, load_description

DEFAULT_OUT = 'reports/optimize'
DEFAULT_EVALUATIONS = 10000
DEFAULT_FRONT_SIZE = 20


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='optimize',
        description='The best designs for your objectives and constraints (pymoo NSGA-II on '
                    'the vectorised PRB batch of sweep), confirmed by the beam model.')
    p.add_argument('--vary', action='append', default=[], metavar='KEY=LO:HI',
                   help='a variable with its bounds (repeatable): ' + ', '.join(KEYS))
    p.add_argument('--maximize', dest='objectives', action='append', default=[],
                   type=lambda c: (c, 1), metavar='COLUMN', help='an objective to maximise '
                   '(repeatable; a numeric column of sweep.csv: ' + ', '.join(NUMERIC) + ')')
    p.add_argument('--minimize', dest='objectives', action='append',
                   type=lambda c: (c, -1), metavar='COLUMN', help='an objective to minimise')
    p.add_argument('--constraint', action='append', default=[], metavar="'COLUMN<=V'",
                   help="a constraint COLUMN<=V or COLUMN>=V (repeatable)")
    add_design_options(p, description_help='base description YAML')
    add_batch_options(p)
    p.add_argument('--evaluations', type=int, default=DEFAULT_EVALUATIONS, metavar='N',
                   help=f'designs to evaluate in all (default {DEFAULT_EVALUATIONS})')
    p.add_argument('--population', type=int, default=None, metavar='P',
                   help='designs per generation (default: --evaluations / 40, within '
                        '50-1000)')
    p.add_argument('--seed', type=int, default=1, help='random seed (default 1)')
    p.add_argument('--front-size', type=int, default=DEFAULT_FRONT_SIZE, metavar='N',
                   help=f'front designs written out, spread along the front (default '
                        f'{DEFAULT_FRONT_SIZE})')
    p.add_argument('--confirm', type=int, default=0, metavar='K',
                   help='front designs to run through the beam model (default 0)')
    add_executor_options(p, scope='--confirm', workers_default='one per core')
    p.add_argument('--out', default=DEFAULT_OUT, metavar='DIR',
                   help=f'output directory (default {DEFAULT_OUT})')
    p.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


def request(args):
    """(variables, objectives, constraints, population) of the command line, checked."""
    variables = [spec.parse_variable(t) for t in args.vary]
    objectives = [spec.parse_objective(c, s, variables) for c, s in args.objectives or []]
    constraints = [spec.parse_constraint(t, variables) for t in args.constraint]
    spec.check_request(variables, objectives, constraints)
    if not (math.isfinite(args.gravity) and args.gravity >= 0):
        raise OptimizeError(f'--gravity must be >= 0, got {args.gravity}')
    for name in ('evaluations', 'front_size'):
        if getattr(args, name) < 1:
            raise OptimizeError(f'--{name.replace("_", "-")} must be >= 1, got '
                                f'{getattr(args, name)}')
    if args.confirm < 0:
        raise OptimizeError(f'--confirm must be >= 0, got {args.confirm}')
    if args.workers is not None and args.workers < 1:
        raise OptimizeError(f'--workers must be >= 1, got {args.workers}')
    from jumper_analysis.design.optimize_search import default_population
    population = (default_population(args.evaluations) if args.population is None
                  else args.population)
    if population < 2:
        raise OptimizeError(f'--population must be >= 2, got {population}')
    if args.evaluations < population:
        raise OptimizeError(f'--evaluations {args.evaluations} is below one population '
                            f'({population})')
    check_memory(args.evaluations, population)
    problem = out_dir_problem(args.out)
    if problem:
        raise OptimizeError(f'--out {args.out}: cannot write: {problem}')
    return variables, objectives, constraints, population


#: bytes an evaluated design costs in the archive (every design is kept: its variables,
#: sweep's columns, the violation, the generation and its reason), with a margin
ARCHIVE_BYTES = 400


def check_memory(evaluations: int, population: int) -> None:
    """OptimizeError, with the figures, for a run whose archive and batches would not fit
    in memory (sweep's estimate for one population's batch)."""
    from jumper_analysis.design.sweep import estimate_bytes, memory_budget
    need = evaluations * ARCHIVE_BYTES + estimate_bytes(population)
    have = memory_budget()
    if need > have:
        raise OptimizeError(f'--evaluations {evaluations:,}: the designs kept and the batches '
                            f'need about {need / 1e9:.1f} GB, more than the {have / 1e9:.1f} '
                            'GB a run may take here (half of the free memory); evaluate '
                            'fewer designs')


@quiet_pipe
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        variables, objectives, constraints, population = request(args)
        base = load_description(args.description, args.overrides or None)
        spec.check_box(base, variables)
    except (OptimizeError, DescriptionError) as exc:
        print(f'optimize: error: {exc}', file=sys.stderr)
        return 2
    from jumper_analysis.design.optimize_run import run
    try:
        return run(args, base, variables, objectives, constraints, population)
    except OSError as exc:
        print(f'optimize: error: --out {args.out}: cannot write: {exc.strerror or exc}',
              file=sys.stderr)
        return 2


__all__ = ['DEFAULT_EVALUATIONS', 'DEFAULT_FRONT_SIZE', 'DEFAULT_OUT', 'build_parser',
           'main', 'request']


if __name__ == '__main__':
    sys.exit(main())

