"""``report [--description FILE] [--set k=v ...] [--json] [--out DIR] [--sample-rate HZ]``:
Table 1 of the paper beside what the models give, the reset margin, and the figures.

Rows (each for the cases 'without' and 'with' reset actuation):

* ``perfect transfer``: the upper bound of Eq. 3 (energy_bound, default actuator counting
  'snap'); no transition time, no centre-of-mass height.
* ``analytic model``: the paper's 1-DOF snap, Eq. 4 (gravity 0), RK4 with the liftoff
  located inside the step (``prb_snap.simulate_snap(...).liftoff``).
* ``analytic model + gravity (the twin)``: the same snap with the description's gravity,
  SAMPLED at ``--sample-rate`` (default 20000 Hz, the simulator node's snap publish rate) and
  analysed by ``jump_metrics``. The node-graph test compares /jumper/jump with this row. The
  row also carries ``event_located`` (the integrator's own liftoff) and the sampled-vs-event
  relative errors, and ``main_flight``: the jump (jumper_sim_node.cycle.flights, the snap's
  flight with the highest apex) of the paper-mode snap on the cycle engine to its landing
  (``jumper_sim_node.cycle.runner.run_paper_snap``, analysed by ``snap_jump`` as the live
  node does).
* the beam model's rows (``jumper_analysis.design.beam_report``, hook below).

Every Table 1 row keeps the paper's liftoff (the first vanishing of the foot reaction after
the release), so it stays comparable with the paper; where the jump's flight is another one
(a precursor hop came first) the text report prints the main flight's figures beside it.
The rows at gravity 0 (Eq. 4) have no main flight: without gravity no flight lands. The
relative differences to the paper are given only for the paper's design (no ``--set``, no
``--description``); the report's first line names the design it ran.

JSON (``--json``): ``{"description": ..., "sample_rate_hz": ..., "rows": [row, ...],
"reset": {...}, "equilibria": {...}, "one_tape_bent": {...}, "upper_bound_countings": [...],
"figures": [...], "notes": [...]}`` with each row
``{"row": name, "source": text, "cases": {"without": CASE, "with": CASE}}`` and
``CASE = {"vertical_ke_j", "jump_height_eq17_m", "jump_height_com_m", "transition_time_s",
"paper": {same four keys or null}, "rel_diff": {same keys: model / paper - 1 or null}}``
(null where a quantity does not apply). Units: J, m, s.

Beam hook (``jumper_analysis.design.beam_report``, another module): ``rows(desc, sample_rate_hz)``
returns a list of row dicts in the format above (``row``, ``source``, ``cases`` with the four
keys per case; ``paper`` and ``rel_diff`` are filled in here from the row name when it is a
Table 1 row, e.g. 'simplified FEA', 'full FEA'); ``figures(desc, out_dir)`` returns a list of
PNG paths it wrote. A design the beam model cannot run (``beam_report.BeamRowError``: no
liftoff, the feet off the ground) is refused as any impossible design is (exit 2, one line
naming the design's keys); any other failure inside them fails the report (our own model).

Figures go to ``--out`` (default ``reports/latest``, ignored by git): fig1a_moment_rotation.png,
fig5a_contact_force.png, fig8_reset.png, full_cycle.png (unless ``--no-cycle`` is given;
the full cycle takes seconds), plus the beam figures.
Bad input or an impossible design (no S2, no liftoff): one line on stderr, exit 2.

Its parts: :mod:`jumper_analysis.design.report_figures` (the PNGs) and
:mod:`jumper_analysis.design.report_text` (the text table); this module holds the paper's
Table 1, computes the rows and runs the command line.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from jumper_analysis.design.options import add_design_options, add_executor_options
from jumper_description.console import out_dir_problem, quiet_pipe
from jumper_description.design.description import (
    Description,
    DescriptionError,
    design_label,
    differences,
    load_description,
)

# The analysis modules (scipy, the simulator's PRB model) are imported where they are used:
# main refuses a bad command line before the numeric stack is loaded.

DEFAULT_OUT = 'reports/latest'
DEFAULT_SAMPLE_RATE_HZ = 20000.0

CASES = ('without', 'with')
KEYS = ('vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s')

#: Table 1 of the paper: (vertical KE J, s m, t s) per row and case; None = not given.
PAPER_TABLE1 = {
    'perfect transfer': {'without': (0.382, 0.556, None), 'with': (0.219, 0.319, None)},
    'analytic model': {'without': (0.174, 0.254, 0.0061), 'with': (0.100, 0.146, 0.0072)},
    'simplified FEA': {'without': (0.132, 0.193, 0.0064), 'with': (0.074, 0.107, 0.0074)},
    'full FEA': {'without': (0.237, 0.345, 0.0068), 'with': (0.153, 0.222, 0.0078)},
    'physical model': {'without': (None, 0.163, None), 'with': (None, 0.145, None)},
}
#: rows compared with another Table 1 row's values
PAPER_ALIAS = {'analytic model + gravity (the twin)': 'analytic model',
               'distributed mass': 'full FEA',
               'beam + gravity (the twin), paper mode': 'simplified FEA'}


#: prefix of the rows of one loss calibrated on the physical row (compared with it)
CALIBRATED = 'with losses (calibrated'


def _paper(row_name: str, case: str) -> dict | None:
    """The paper's figures for a row of the report and a case (None: no Table 1 row)."""
    name = 'physical model' if row_name.startswith(CALIBRATED) else row_name
    ref = PAPER_TABLE1.get(PAPER_ALIAS.get(name, name))
    if ref is None:
        return None
    ke, s, t = ref[case]
    return {'vertical_ke_j': ke, 'jump_height_eq17_m': s, 'jump_height_com_m': None,
            'transition_time_s': t}


def _finish(row: dict) -> dict:
    """Fill paper values and relative differences into a row dict."""
    for case, vals in row['cases'].items():
        for k in KEYS:
            vals.setdefault(k, None)
        paper = _paper(row['row'], case)
        vals['paper'] = paper
        vals['rel_diff'] = None if paper is None else {
            k: (vals[k] / paper[k] - 1.0 if vals.get(k) is not None and paper[k] else None)
            for k in KEYS}
    return row


class ReportError(ValueError):
    """An impossible design or request (one line)."""


def _clean(x):
    """JSON-safe: numpy scalars to float, NaN to None."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _snap_module():
    from jumper_sim_node.models.prb import (
        snap as prb_snap,  # here, not at import: a bad --set refuses fast
    )
    return prb_snap


def _simulate(desc, case, **kw):
    prb_snap = _snap_module()
    try:
        return prb_snap.simulate_snap(desc, case, **kw)
    except prb_snap.SnapError as exc:
        raise ReportError(f'{case} reset actuation: {exc}') from None


def upper_bound_row(desc: Description) -> dict:
    from jumper_analysis.design import energy_bound as eb
    cases = {}
    for case in CASES:
        b = eb.energy_bound(desc, case)
        cases[case] = {'vertical_ke_j': b.energy, 'jump_height_eq17_m': b.height,
                       'u_eps_j': b.u_eps, 'u_act_j': b.u_act}
    return _finish({'row': 'perfect transfer',
                   'source': "Eq. 3, U_act counted from the snap start to S2 (counting "
                             "'snap'), 2 F2 springs", 'cases': cases})


def analytic_row(desc: Description, snaps: dict | None = None) -> dict:
    g = desc.environment.gravity
    cases = {}
    for case in CASES:
        res = snaps[case] if snaps else _simulate(desc, case, gravity=0.0)
        lo = res.liftoff
        cases[case] = {'vertical_ke_j': lo.ke_vertical, 'jump_height_eq17_m': lo.eq17_height(g),
                       'jump_height_com_m': lo.com_height(g), 'transition_time_s': lo.t}
    return _finish({'row': 'analytic model',
                   'source': 'prb_snap.simulate_snap, Eq. 4 (gravity 0), RK4, liftoff '
                             'located in the step', 'cases': cases})


def _main_flight(desc, model, case, sample_rate_hz) -> dict:
    from jumper_analysis.design.paper_snap import PaperSnapError, main_flight
    try:
        return main_flight(desc, model, case, sample_rate_hz)
    except PaperSnapError as exc:
        raise ReportError(str(exc)) from None


def twin_row(desc: Description, sample_rate_hz: float = DEFAULT_SAMPLE_RATE_HZ,
             main_flight: bool = True) -> dict:
    """The twin row; ``main_flight``: with the paper-mode snap on the cycle engine to its
    landing (``--cycle``; a second or so)."""
    from jumper_analysis.metrics.jump import jump_metrics
    g = desc.environment.gravity
    cases = {}
    for case in CASES:
        res = _simulate(desc, case, gravity=g, sample_rate_hz=sample_rate_hz)
        r = jump_metrics(res.trajectory, g=g)
        if r is None:
            raise ReportError(f'{case} reset actuation: the sampled twin trajectory has no '
                              'liftoff')
        lo = res.liftoff
        ev = {'vertical_ke_j': lo.ke_vertical, 'jump_height_eq17_m': lo.eq17_height(g),
              'jump_height_com_m': lo.com_height(g), 'transition_time_s': lo.t}
        vals = {'vertical_ke_j': r.vertical_ke_j, 'jump_height_eq17_m': r.jump_height_eq17_m,
                'jump_height_com_m': r.jump_height_com_m,
                'transition_time_s': r.transition_time_s,
                'peak_contact_force_n': r.peak_contact_force_n, 'event_located': ev,
                'sampled_vs_event': {k: (vals_k / ev[k] - 1.0) for k, vals_k in (
                    ('vertical_ke_j', r.vertical_ke_j),
                    ('transition_time_s', r.transition_time_s))}}
        if main_flight:
            vals['main_flight'] = _main_flight(desc, 'prb', case, sample_rate_hz)
        cases[case] = vals
    return _finish({'row': 'analytic model + gravity (the twin)',
                   'source': f'prb_snap.simulate_snap with g = {g:g} m/s^2, sampled at '
                             f'{sample_rate_hz:g} Hz, jump_metrics', 'cases': cases})


def _group_beam_rows(flat) -> list:
    """beam_report.rows gives one flat dict per (row name, case) (keys ``name``, ``case``,
    ``model``, the four metrics, paper values and diagnostics); the report's rows hold both
    cases under ``cases``. Rows already in the report's format pass through."""
    grouped: dict = {}
    for r in flat:
        if 'cases' in r:
            grouped[r['row']] = dict(r, cases={c: dict(v) for c, v in r['cases'].items()})
            continue
        row = grouped.setdefault(r['name'], {
            'row': r['name'], 'cases': {},
            'source': (f"beam model ({r.get('model', 'beam')}, {r.get('n_elements')} elements,"
                       f" HHT alpha {r.get('hht_alpha')}), jump_metrics")})
        row['cases'][r['case']] = {k: r[k] for k in KEYS}
        row['cases'][r['case']].update(
            {k: r[k] for k in ('peak_contact_force_n', 'ke_vertical_top_j',
                               'ke_vertical_bottom_j', 'steps') if k in r})
    return list(grouped.values())


def beam_hook(desc: Description, sample_rate_hz: float, out_dir, twin: bool = True):
    """(rows, figures) of the beam model (jumper_analysis.design.beam_report; ``twin``: with its
    paper-mode snap with gravity to the landing). A failure of the beam model is a failure
    of the report, not a note."""
    from jumper_analysis.design import beam_report
    try:
        rows = [_finish(r) for r in _group_beam_rows(beam_report.rows(desc, sample_rate_hz))]
    except beam_report.BeamRowError as exc:
        raise ReportError(str(exc)) from None
    if twin:
        from jumper_analysis.design.paper_snap import PaperSnapError
        try:
            rows.append(_finish(beam_report.twin_row(desc, sample_rate_hz)))
        except PaperSnapError as exc:
            raise ReportError(str(exc)) from None
    figs = [] if out_dir is None else [str(p) for p in beam_report.figures(desc, out_dir,
                                                                          sample_rate_hz)]
    return rows, figs


def calibrated_rows(desc: Description, workers: int | None = 1,
                    scheduler: str | None = None) -> tuple:
    """(rows, calibrations): each loss alone fitted on the physical row's 'without'
    (0.163 m, Eq. 17 height of the snap with gravity: the PRB's, and the beam's for the
    losses it has) and 'with' predicted (jumper_analysis.design.calibration, one calibration a
    point on the executor of ``workers`` / ``scheduler``); a row for every loss that can
    reach the fit."""
    from jumper_analysis.design import calibration as cal
    from jumper_analysis.design.parallel import progress_bar
    cals = cal.calibrate_all(desc, workers=workers, scheduler=scheduler,
                             progress=progress_bar('report', 'calibrations'))
    rows = []
    for c in cals:
        if c.value is None:
            continue
        beam = c.model == 'beam'
        snap = ('beam_snap.simulate_beam_snap (simplified mass)' if beam
                else 'prb_snap.simulate_snap')
        name = f'{c.loss}, beam' if beam else c.loss
        cases = {c.fitted_case: {'jump_height_eq17_m': c.fitted_height_m, 'fitted': True},
                 c.predicted_case: {'jump_height_eq17_m': c.predicted_height_m,
                                    'fitted': False,
                                    'predicted_error_m': c.predicted_error_m}}
        rows.append(_finish({'row': f'{CALIBRATED}: {name})',
                            'source': f'{snap} with g and {c.key} = '
                                      f'{c.value:.4g} {c.unit}'.rstrip()
                                      + f' fitted on {c.fitted_case!r}; {c.plausibility}',
                            'cases': cases}))
    return rows, [c.as_dict() for c in cals]


def check_sample_rate(sample_rate_hz: float) -> None:
    """ReportError unless the twin row's sample rate is a positive number."""
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ReportError(f'--sample-rate must be a positive number, got {sample_rate_hz!r}')


#: what the default report leaves out, and the flag that adds it
SKIPPED = {
    'cycle': "the cycle engine's paper-mode snaps to their landing (the twin rows' main "
             "flights, the beam's twin row) and the full-cycle figure: --cycle (about 30 s)",
    'losses': 'the single-loss calibrations on the physical row and their figures: --losses '
              '(about 10 s)',
}


def feasibility_check(desc: Description) -> None:
    """ReportError with the reason the design batch gives (sweep, optimize, both models)
    when the design cannot be run in either case (the report computes both)."""
    from jumper_analysis.design.feasibility import reason_of
    why = reason_of(desc, CASES[0], bistable_in=CASES)
    if why:
        raise ReportError(f'cannot be run: {why}')


def build_report(desc: Description, *, sample_rate_hz: float = DEFAULT_SAMPLE_RATE_HZ,
                 out_dir=DEFAULT_OUT, plots: bool = True, cycle: bool = False,
                 losses: bool = False, workers: int | None = 1,
                 scheduler: str | None = None) -> dict:
    """Everything the CLI prints, as a JSON-safe dict. ``cycle``, ``losses``: the opt-in
    parts (:data:`SKIPPED`). Raises ReportError / EquilibriumError for an impossible
    design."""
    from jumper_analysis.design import energy_bound as eb
    from jumper_analysis.design import equilibria as eqm
    from jumper_analysis.design import reset as rs
    check_sample_rate(sample_rate_hz)
    feasibility_check(desc)
    notes: list = []
    eq = eqm.equilibria(desc)
    snaps = {case: _simulate(desc, case, gravity=0.0) for case in CASES}
    rows = [upper_bound_row(desc), analytic_row(desc, snaps),
            twin_row(desc, sample_rate_hz, main_flight=cycle)]
    beam_rows, beam_figs = beam_hook(desc, sample_rate_hz, out_dir if plots else None,
                                     twin=cycle)
    rows += beam_rows
    calibrations: list = []
    if losses:
        cal_rows, calibrations = calibrated_rows(desc, workers, scheduler)
        rows += cal_rows
    resets = [rs.reset_analysis(desc, reading=r) for r in rs.READINGS]
    figs = []
    if plots:
        from jumper_analysis.design.report_figures import calibration_figures, figures
        figs = figures(desc, out_dir, snaps, resets, eq, cycle) + beam_figs
        if losses:
            figs += calibration_figures(desc, out_dir, calibrations, CASES)
    notes += [f'skipped: {text}' for part, text in SKIPPED.items()
              if not {'cycle': cycle, 'losses': losses}[part]]
    paper_design = is_paper_design(desc)
    if not paper_design:
        for row in rows:
            for vals in row['cases'].values():
                vals['rel_diff'] = None           # the paper's numbers are another design's
    return _clean({
        'description': desc.source, 'overrides': overrides_of(desc),
        'paper_design': paper_design, 'sample_rate_hz': sample_rate_hz, 'rows': rows,
        'reset': {r.reading: r.as_dict() for r in resets},
        'equilibria': eq.as_dict(), 'one_tape_bent': eqm.one_tape_bent_check(desc).as_dict(),
        'upper_bound_countings': eb.counting_table(desc), 'calibration': calibrations,
        'figures': figs, 'notes': notes})


def is_paper_design(desc: Description) -> bool:
    """Whether ``desc`` is the paper's design (the default description, nothing changed)."""
    return desc.raw == load_description().raw


def overrides_of(desc: Description) -> list:
    """The key = value pairs where ``desc`` differs from the default description."""
    return differences(desc)


def design_named(desc: Description) -> str:
    """The design a refusal is about, by the keys where it differs from the paper's."""
    return design_label(desc)


def _refused(why) -> int:
    """Bad input or an impossible design: one line on stderr, exit code 2."""
    print(f'report: error: {why}', file=sys.stderr)
    return 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='report', description='Table 1 of Santer (2010) beside the models, the reset '
                                   'margin and the figures (PNG), in a few seconds; the '
                                   'slow parts are opt-in (--cycle, --losses).')
    add_design_options(parser, description_help='partial or full description YAML on top of '
                                                'santer2010.yaml',
                       set_help='override one description key (repeatable)')
    parser.add_argument('--json', action='store_true', help='print JSON instead of a table')
    parser.add_argument('--out', default=DEFAULT_OUT, metavar='DIR',
                        help=f'directory for the PNG figures (default {DEFAULT_OUT})')
    parser.add_argument('--no-plots', action='store_true', help='write no figures')
    parser.add_argument('--cycle', action='store_true',
                        help="add the cycle engine's paper-mode snaps to their landing (the "
                             "twin rows' main flights, the beam's twin row) and the "
                             'full-cycle figure (about 30 s)')
    parser.add_argument('--no-cycle', action='store_true',
                        help='the default (without --cycle); accepted for old command lines')
    parser.add_argument('--losses', action='store_true',
                        help='add the single-loss calibrations on the physical row and their '
                             'figures (about 10 s)')
    parser.add_argument('--no-cache', action='store_true',
                        help='compute afresh and keep nothing (default: a report of the same '
                             'description, options and code is read from ~/.cache/jumper)')
    parser.add_argument('--sample-rate', type=float, default=DEFAULT_SAMPLE_RATE_HZ,
                        metavar='HZ', help='sample rate of the twin row (default 20000 Hz, '
                                           'the simulator node\'s snap publish rate)')
    add_executor_options(parser, scope='--losses, one calibration a process',
                         workers_default='1: in this process')
    return parser


def request(args) -> Description:
    """The description of a report command line, every flag checked first (no numeric
    stack is loaded for a refusal)."""
    desc = load_description(args.description, args.overrides or None)
    check_sample_rate(args.sample_rate)
    if args.cycle and args.no_cycle:
        raise ReportError('--cycle and --no-cycle: give one')
    for flag, value in (('--workers', args.workers), ('--scheduler', args.scheduler)):
        if value is not None and not args.losses:
            raise ReportError(f'{flag}: only with --losses (the calibrations are the '
                              "report's only parallel part)")
    if args.workers is not None and args.workers < 1:
        raise ReportError(f'--workers must be >= 1, got {args.workers}')
    if not args.no_plots:
        problem = out_dir_problem(args.out)
        if problem:
            raise ReportError(f'--out {args.out}: cannot write: {problem}')
    return desc


def cached_report(desc: Description, args) -> dict:
    """build_report of the command line, read from the user's cache when the same
    description, options and code made it before (jumper_analysis.design.report_cache),
    else computed and kept there (unless --no-cache)."""
    from jumper_analysis.design import report_cache
    from jumper_analysis.design.parallel import ParallelError
    options = {'sample_rate_hz': args.sample_rate, 'plots': not args.no_plots,
               'cycle': args.cycle, 'losses': args.losses}
    key = report_cache.key_of(desc, options)
    rep = None if args.no_cache else report_cache.load(key, args.out)
    if rep is not None:
        return rep
    from jumper_analysis.design.equilibria import EquilibriumError
    try:
        rep = build_report(desc, sample_rate_hz=args.sample_rate, out_dir=args.out,
                           plots=not args.no_plots, cycle=args.cycle, losses=args.losses,
                           workers=args.workers or 1, scheduler=args.scheduler)
    except ParallelError as exc:
        raise ReportError(str(exc)) from None
    except (EquilibriumError, ReportError) as exc:      # the design's: name its keys
        raise ReportError(f'{design_named(desc)}: {exc}') from None
    rep['notes'].append(f'reports are kept in {report_cache.cache_root()} by a hash of the '
                        'description, the options and the code (--no-cache: computed '
                        'afresh, nothing kept)')
    if not args.no_cache:
        report_cache.store(key, rep, args.out)
    return rep


@quiet_pipe
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:        # the request first: description (YAML + numpy only) and options
        desc = request(args)
    except (DescriptionError, ReportError) as exc:
        return _refused(exc)
    try:
        rep = cached_report(desc, args)
    except OSError as exc:
        return _refused(f'--out {args.out}: cannot write figures: {exc.strerror or exc}')
    except ReportError as exc:
        return _refused(exc)
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        from jumper_analysis.design.report_text import format_report
        print(format_report(rep, CASES, KEYS))
    return 0


if __name__ == '__main__':
    sys.exit(main())
