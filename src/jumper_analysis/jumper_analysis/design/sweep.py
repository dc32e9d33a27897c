"""``sweep --vary alpha_deg=45:65:21 --vary l2_mm=15:35:11 [--set k=v] [--case with|without]
[--gravity G] [--out DIR] [--model prb|beam] [--workers N] [--scheduler tcp://host:8786]``:
jump height (Eq. 17 and centre of mass), transition time and reset margin over a grid of
designs.

``--model beam`` runs the beam model's paper-mode snap, one design per task on local worker
processes (``--workers``, default one per core) or a Dask cluster (``--scheduler``):
jumper_analysis.design.beam_sweep and jumper_analysis.design.parallel. The rest of this page is the
default ``--model prb``.

Vectorised over designs: one ``prb_batch.batch_snap`` call per chunk of designs (a Geometry
with array fields; RK4 over all designs at once) and ``reset.reset_margin_batch`` (the
Eq. 18 reset margin on a (designs x path points) array: 101 points from S1 to S2 plus the
tape law's break points, where the minimum usually sits); S1 and S2 by a vectorised
bisection on the monotone branches of Fig. 1a's residual. No Python loop runs per design.

``--vary KEY=LO:HI:N`` (N points, ends included) or ``KEY=V1,V2,...``; repeat for more axes
(the CSV takes any number; the figure is a line plot for 1 axis, a heat map for 2). KEY is a
short name or the description key it stands for:

===============  =====================================  ===================================
short name       description key                        note
===============  =====================================  ===================================
``alpha_deg``    corner.alpha_deg                       corner angle
``l1_mm``        corner.actuator_offset_L1_mm           F2 attachment offset
``l2_mm``        corner.foot_length_L2_mm               foot length
``a_mm``         leaf_spring.length_mm                  leaf length
``b_mm``         tape_spring.length_mm                  tape length
``ei_nmm2``      leaf_spring.bending_stiffness_Nmm2     EI in use (whatever the source key)
``mass_g``       mass.total_g                           total mass (m = total / 4)
``l0_mm``        actuators.unstretched_length_mm        NiTi L0
``start_deg``    snap.start_angle_deg                   release angle of the snap
``f2_per_half``  actuators.f2_springs_per_half          F2 springs per half model
===============  =====================================  ===================================

Other description keys (tape law, NiTi coefficients) are shared by all designs: change them
with ``--set``. ``--gravity`` is the gravity in the dynamics (default 0, the paper's Eq. 4);
heights always use the description's g. Designs without S1, S2 or liftoff get NaN and a
``reason``; they never stop the sweep. S1 and S2 are checked twice: the bare structure's
(Fig. 1a, the ``theta_s1_deg``/``theta_s2_deg`` columns) and, as the cycle engine requires
before the twin or the live graph can run a design, with the case's cold actuators attached
and the description's gravity (:func:`cold_bistable_batch`: 'not bistable with the cold
actuators'). Besides the jump and the reset margin, each row has
the actuators' strokes: ``f2_stroke_mm``, the largest F2 extension (Eq. 7's x2) on the reset
path from S2 to S1 (at S2: x2 grows with theta there), and ``f1_stroke_mm``, the F1
extension (Eq. 6's x1) at the snap's release angle; compare them with the springs' free
stroke (110 mm). Designs that cannot be run skip the batch. :func:`evaluate` runs any
set of designs (``optimize`` calls it with its populations; it takes the same keys, in
:data:`KEYS`). Output: ``DIR/sweep.csv`` and ``DIR/sweep_height.png``
(default DIR ``reports/sweep``); a progress bar on stderr when it is a terminal.
Every part of the request is checked before any work (:func:`request`): the values of
each ``--vary`` axis against the domain of its description key, the grid's memory
(:func:`check_size`: refused with the figure when it would not fit), ``--out``.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from jumper_analysis.design.options import (
    add_batch_options,
    add_design_options,
    add_executor_options,
)
from jumper_description.console import out_dir_problem, quiet_pipe
from jumper_description.design.description import Description, DescriptionError, load_description
from jumper_description.design.tree import check_value, field_of, out_of_domain

DEFAULT_OUT = 'reports/sweep'
CHUNK = 5000
DEG = math.pi / 180.0

#: short name -> (description key, target, SI factor); target is a Geometry field,
#: 'start' (snap start angle) or 'f2' (F2 springs per half). ``sweep --vary``,
#: ``sweep --model beam`` and ``optimize --vary`` take these names.
KEYS = {
    'alpha_deg': ('corner.alpha_deg', 'alpha', DEG),
    'l1_mm': ('corner.actuator_offset_L1_mm', 'l1', 1e-3),
    'l2_mm': ('corner.foot_length_L2_mm', 'l2', 1e-3),
    'a_mm': ('leaf_spring.length_mm', 'a', 1e-3),
    'b_mm': ('tape_spring.length_mm', 'b', 1e-3),
    'ei_nmm2': ('leaf_spring.bending_stiffness_Nmm2', 'ei', 1e-6),
    'mass_g': ('mass.total_g', 'm', 1e-3 / 4.0),
    'l0_mm': ('actuators.unstretched_length_mm', 'l0', 1e-3),
    'start_deg': ('snap.start_angle_deg', 'start', DEG),
    'f2_per_half': ('actuators.f2_springs_per_half', 'f2', 1.0),
}
#: keys whose description value is an integer
INTEGER_KEYS = frozenset(k for k, v in KEYS.items() if v[1] == 'f2')
BY_PATH = {v[0]: k for k, v in KEYS.items()}
COLUMNS = ('jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s', 'vertical_ke_j',
           'reset_min_margin_n', 'reset_max_required_n', 'f2_stroke_mm', 'f1_stroke_mm',
           'theta_s1_deg', 'theta_s2_deg', 'reason')
#: the numeric output columns (every column but ``reason``)
NUMERIC = tuple(c for c in COLUMNS if c != 'reason')


class SweepError(ValueError):
    """Bad sweep request (one line)."""


class UnknownKey(ValueError):
    """A name that is neither a short name of KEYS nor the description key of one."""


def short_name(key: str) -> str:
    """The short name of a key given by its short name or its description key."""
    key = key.strip()
    short = key if key in KEYS else BY_PATH.get(key)
    if short is None:
        raise UnknownKey(f'{key!r}: not a sweepable key (known: {", ".join(KEYS)}; or their '
                         'description keys)')
    return short


#: memory of a sweep: a working set (one chunk of the march, the cold-bistability slices)
#: plus bytes per design (its columns, values and reason, the Geometry and equilibria
#: arrays). Measured with tracemalloc on random grids of mixed validity: peaks of 82, 132
#: and 162 MB for 10,000, 40,000 and 160,000 designs (about 250 B a design beyond the
#: working set); the estimate bounds them with a margin (test_memory_estimate_bounds_...)
DESIGN_BYTES = {'prb': 1000, 'beam': 6000}
CHUNK_BYTES = {'prb': 200e6, 'beam': 50e6}


def estimate_bytes(n_designs: int, model: str = 'prb') -> float:
    """The memory a sweep of ``n_designs`` needs at its peak, bytes (an upper estimate)."""
    return n_designs * DESIGN_BYTES[model] + CHUNK_BYTES[model]


def memory_budget() -> float:
    """Bytes a sweep may take: half of the memory available now (MemAvailable)."""
    try:
        with open('/proc/meminfo') as fh:
            for line in fh:
                if line.startswith('MemAvailable:'):
                    return 0.5 * float(line.split()[1]) * 1024.0
    except OSError:
        pass
    import os
    return 0.5 * os.sysconf('SC_AVPHYS_PAGES') * os.sysconf('SC_PAGE_SIZE')


def check_size(n_designs: int, model: str = 'prb', what: str = '--vary') -> None:
    """SweepError, with the figures, for a sweep that would not fit in memory: refused
    before any array of that size exists."""
    need, have = estimate_bytes(n_designs, model), memory_budget()
    if need > have:
        raise SweepError(f'{what}: {n_designs:,} designs need about {need / 1e9:.1f} GB, '
                         f'more than the {have / 1e9:.1f} GB a sweep may take here (half of '
                         'the free memory); use fewer points')


def _count(spec: str) -> int | None:
    """N of 'LO:HI:N' (None for a list of values); ValueError if malformed."""
    if ':' not in spec:
        return None
    parts = spec.split(':')
    if len(parts) != 3:
        raise ValueError
    n = int(parts[2])
    if n < 1:
        raise ValueError
    return n


def parse_vary(text: str, model: str = 'prb'):
    """'alpha_deg=45:65:21' or 'alpha_deg=50,55' -> (short name, values array), every value
    in its description key's domain, the axis small enough for memory."""
    if '=' not in text:
        raise SweepError(f'--vary {text!r}: expected KEY=LO:HI:N or KEY=V1,V2,...')
    key, _, spec = text.partition('=')
    try:
        short = short_name(key)
    except UnknownKey as exc:
        raise SweepError(f'--vary {exc}') from None
    try:
        n = _count(spec)
        ends = None if n is None else [float(v) for v in spec.split(':')[:2]]
        values = None if n is not None else np.array([float(v) for v in spec.split(',')])
    except ValueError:
        raise SweepError(f'--vary {text!r}: expected KEY=LO:HI:N (N >= 1 integer) or '
                         'KEY=V1,V2,...') from None
    if values is None:
        check_size(n, model, f'--vary {short}')        # before the array exists
        values = np.linspace(ends[0], ends[1], n)
    if not np.all(np.isfinite(values)) or values.size == 0:
        raise SweepError(f'--vary {text!r}: values must be finite numbers')
    check_domain(short, values)
    return short, values


def check_domain(short: str, values) -> None:
    """SweepError naming the flag and the key for the first value outside the key's domain
    (the description's own check, as a description file's value would get it)."""
    path = KEYS[short][0]
    spec = field_of(path)
    below, above = out_of_domain(spec, values)
    bad = below | above
    if spec.kind == 'int':
        bad |= values != np.round(values)
    if np.any(bad):
        value = float(values[int(np.argmax(bad))])
        try:
            check_value(path, value)
        except DescriptionError as exc:
            raise SweepError(f'--vary {short}: {exc}') from None


def run_sweep(desc: Description, axes, *, case: str = 'with', gravity: float = 0.0,
              chunk: int = CHUNK, progress=None, reset_points: int = 101) -> dict:
    """Evaluate the grid. ``axes`` = [(short name, values), ...]. Returns a dict of (N,)
    arrays: one per axis (in its YAML unit), COLUMNS, and 'shape'."""
    names = [a[0] for a in axes]
    if len(set(names)) != len(names):
        raise SweepError('each --vary key may appear once')
    mesh = np.meshgrid(*[a[1] for a in axes], indexing='ij')
    out = evaluate(desc, {name: m.ravel() for name, m in zip(names, mesh)}, case=case,
                   gravity=gravity, chunk=chunk, progress=progress, reset_points=reset_points)
    out['shape'] = tuple(len(a[1]) for a in axes)
    return out


def evaluate(desc: Description, values: dict, *, case: str = 'with', gravity: float = 0.0,
             chunk: int = CHUNK, progress=None, reset_points: int = 101,
             bistable_in=()) -> dict:
    """Evaluate any set of designs: ``values`` = {short name: (N,) array in YAML units}
    (the same N for every key; keys not named keep the description's value). Returns a
    dict of (N,) arrays: the values and COLUMNS (NaN and a ``reason`` where a design
    cannot be run: jumper_analysis.design.feasibility, the beam sweep's checks too). The
    sweep's grid and the optimiser's populations both come here. ``bistable_in``: other
    cases in which a design must be bistable with its cold actuators too (optimize asks for
    both, so that every tool runs its designs in either case)."""
    from jumper_analysis.design import feasibility
    from jumper_analysis.design.reset import reset_margin_batch
    from jumper_sim_node.models.prb import batch as prb_batch
    from jumper_sim_node.models.prb.kinematics import Geometry, kinematics
    if case not in ('with', 'without'):
        raise SweepError(f"--case must be 'with' or 'without', got {case!r}")
    values = {name: np.asarray(v, dtype=float).ravel() for name, v in values.items()}
    sizes = {v.size for v in values.values()}
    if len(sizes) > 1:
        raise SweepError(f'every key needs the same number of designs, got {sorted(sizes)}')
    n = sizes.pop() if sizes else 1
    d = feasibility.reasons(desc, values, KEYS, case, bistable_in)
    geo, start, f2, s1, s2, reason = d.geometry, d.start, d.f2, d.theta_s1, d.theta_s2, \
        d.reason
    out = {k: np.full(n, np.nan) for k in NUMERIC}
    g = desc.environment.gravity
    run = np.flatnonzero(reason == '')     # the others cannot be run: NaN, their reason
    for j0 in range(0, run.size, chunk):
        sl = run[j0:j0 + chunk]
        gsl = Geometry(**{f: getattr(geo, f)[sl] for f in geo.__dataclass_fields__})
        with np.errstate(all='ignore'):
            res = prb_batch.batch_snap(gsl, desc.tape_law, desc.actuation.niti, case=case,
                                      f2_count=f2[sl], gravity=gravity, start_angle=start[sl])
            mm, _, mr = reset_margin_batch(gsl, desc.tape_law, desc.actuation.niti,
                                           theta_s1=s1[sl], theta_s2=s2[sl], f2_count=f2[sl],
                                           f1_share=desc.actuation.f1_share_per_half,
                                           n=reset_points)
            # the actuators' strokes. F2's largest extension on the reset path is at S2:
            # x2' = c' + 2 L1 cos(theta) > 0 there (the leaf's chord c lengthens as the
            # leaf straightens). F1's at the snap's release angle.
            out['f2_stroke_mm'][sl] = 1e3 * kinematics(gsl, s2[sl]).x2
            out['f1_stroke_mm'][sl] = 1e3 * kinematics(gsl, start[sl]).x1
            out['transition_time_s'][sl] = res.t_liftoff
            out['vertical_ke_j'][sl] = res.ke_vertical
            out['jump_height_eq17_m'][sl] = res.eq17_height(g)
            out['jump_height_com_m'][sl] = res.com_height(g)
        out['reset_min_margin_n'][sl] = mm
        out['reset_max_required_n'][sl] = mr
        fail = ~res.success
        reason[sl[fail]] = [f'no liftoff: {prb_batch.BATCH_STATUS.get(int(c), c)}'
                            for c in res.status[fail]]
        # a liftoff whose figures are not finite is no jump either (a NaN without reason)
        odd = ~fail & ~np.isfinite(out['jump_height_eq17_m'][sl])
        reason[sl[odd]] = 'no liftoff: the figures at liftoff are not finite'
        if progress is not None and j0 + chunk < run.size:
            progress(int(sl[-1]) + 1, n)
    if progress is not None:
        progress(n, n)
    bad = reason != ''
    for column in out.values():
        column[bad] = np.nan
    out['theta_s1_deg'] = np.where(bad, np.nan, np.degrees(s1))
    out['theta_s2_deg'] = np.where(bad, np.nan, np.degrees(s2))
    out['reason'] = reason
    out.update(values)
    return out


def write_csv(path, axes, out) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = [a[0] for a in axes]
    with path.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(names + list(COLUMNS))
        cols = [out[k] for k in names] + [out[k] for k in COLUMNS]
        for row in zip(*cols):
            w.writerow([r if isinstance(r, str) else ('nan' if not np.isfinite(r)
                                                      else f'{r:.9g}') for r in row])
    return str(path)


def request(args) -> tuple:
    """(axes, base description) of a sweep command line, every part checked before any
    work: the flags, each --vary axis (its values in the key's domain), the grid's memory,
    the description and ``--out``."""
    if not args.vary:
        raise SweepError('give at least one --vary KEY=LO:HI:N')
    if not (math.isfinite(args.gravity) and args.gravity >= 0):
        raise SweepError(f'--gravity must be >= 0, got {args.gravity}')
    if args.model == 'prb':
        for flag, value in (('--workers', args.workers), ('--scheduler', args.scheduler)):
            if value is not None:
                raise SweepError(f'{flag}: only with --model beam (the PRB sweep is '
                                 'vectorised in this process)')
    if args.workers is not None and args.workers < 1:
        raise SweepError(f'--workers must be >= 1, got {args.workers}')
    axes = [parse_vary(v, args.model) for v in args.vary]
    check_size(math.prod(len(a[1]) for a in axes), args.model)
    desc = load_description(args.description, args.overrides or None)
    problem = out_dir_problem(args.out)
    if problem:
        raise SweepError(f'--out {args.out}: cannot write: {problem}')
    return axes, desc


@quiet_pipe
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='sweep', description='Jump height, transition time and reset margin over a grid '
                                  'of designs (vectorised PRB snap).')
    parser.add_argument('--vary', action='append', default=[], metavar='KEY=LO:HI:N',
                        help='sweep axis (repeatable): ' + ', '.join(KEYS))
    add_design_options(parser, description_help='description YAML')
    add_batch_options(parser)
    parser.add_argument('--out', default=DEFAULT_OUT, metavar='DIR',
                        help=f'output directory (default {DEFAULT_OUT})')
    parser.add_argument('--no-plot', action='store_true', help='CSV only')
    parser.add_argument('--model', default='prb', choices=('prb', 'beam'),
                        help="'prb': vectorised 1-DOF snap (default); 'beam': the beam model, "
                             'one design per task on parallel workers')
    add_executor_options(parser, scope='--model beam',
                         workers_default='one per core; 1 = serial in this process')
    args = parser.parse_args(argv)
    try:
        axes, desc = request(args)
        from jumper_analysis.design.parallel import progress_bar
        bar = progress_bar('sweep', 'designs')
        if args.model == 'beam':
            from jumper_analysis.design.beam_sweep import run_beam_sweep
            from jumper_analysis.design.parallel import ParallelError
            try:
                out = run_beam_sweep(args.description, args.overrides, axes, KEYS, COLUMNS,
                                     case=args.case, gravity=args.gravity,
                                     workers=args.workers, scheduler=args.scheduler,
                                     progress=bar, desc=desc)
            except ParallelError as exc:
                raise SweepError(str(exc)) from None
        else:
            out = run_sweep(desc, axes, case=args.case, gravity=args.gravity, progress=bar)
        csv_path = write_csv(Path(args.out) / 'sweep.csv', axes, out)
        png = None
        if not args.no_plot and len(axes) in (1, 2):
            from jumper_analysis.plots import figures as plots
            h = out['jump_height_eq17_m'].reshape(out['shape'])
            png = plots.sweep_map(Path(args.out) / 'sweep_height.png', axes, h,
                                  'jump height Eq. 17 (m)',
                                  f'{args.model.upper()} snap, {args.case} reset actuation')
    except (SweepError, DescriptionError) as exc:
        print(f'sweep: error: {exc}', file=sys.stderr)
        return 2
    except OSError as exc:
        print(f'sweep: error: --out {args.out}: cannot write: {exc.strerror or exc}',
              file=sys.stderr)
        return 2
    h = out['jump_height_eq17_m']
    ok = np.isfinite(h)
    print(f'{h.size} designs, {int(ok.sum())} with liftoff; CSV {csv_path}'
          + (f'; figure {png}' if png else ''))
    if ok.any():
        i = int(np.nanargmax(h))
        at = ', '.join(f'{a[0]}={out[a[0]][i]:g}' for a in axes)
        margin = out['reset_min_margin_n'][i]
        print(f'highest jump (Eq. 17): {h[i]:.4f} m at {at} (transition '
              f'{out["transition_time_s"][i] * 1e3:.3f} ms'
              + (f', reset margin {margin:.3f} N)' if math.isfinite(margin) else ')'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
