"""One ``optimize`` run once its request is checked (no rclpy): the search, the front, the
confirmations, the files and the summary on stdout. The CLI is jumper_analysis.design.optimize.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from jumper_analysis.design import optimize_front as fr
from jumper_analysis.design import sweep
from jumper_analysis.design.beam_sweep import design_overrides
from jumper_analysis.design.optimize_search import (
    BISTABLE_IN,
    Evaluator,
    progress_bar,
    run_search,
    violations,
)
from jumper_analysis.design.optimize_spec import base_values


def run(args, base, variables, objectives, constraints, population: int) -> int:
    """Search, write the outputs into ``args.out``, print the summary; the exit status."""
    t0 = time.perf_counter()
    ev = Evaluator(base, variables, objectives, constraints, case=args.case,
                   gravity=args.gravity)
    archive = run_search(ev, evaluations=args.evaluations, population=population,
                         seed=args.seed,
                         progress=progress_bar(objectives[0], enabled=not args.quiet))
    search_s = time.perf_counter() - t0
    base_row = base_design(base, variables, constraints, args)
    f_all = fr.minimised(archive.rows, objectives)
    feasible = np.flatnonzero(archive.feasible)
    doc = {'status': 'ok' if feasible.size else 'infeasible'}
    if feasible.size:
        full = feasible[fr.non_dominated(f_all[feasible])]
        f_base = fr.minimised({k: np.array([v]) for k, v in base_row.items()
                               if k != 'reason'}, objectives)[0]
        vs = fr.versus_base(f_all[full], f_base)
        pick = fr.spread(f_all[full], args.front_size, [vs['index']] if vs else [])
        chosen = full[pick]
        ref = fr.reference_point(f_all[feasible])
        doc['hypervolume'] = {
            'value': fr.hypervolume(f_all[full], ref), 'front_designs': int(full.size),
            'reference_point': {o.column: float(-o.sense * r) for o, r in zip(objectives, ref)},
            'reference': "each objective's worst value over the feasible designs evaluated"}
        doc['base_design'] = dict(base_row, versus_front=_versus(vs, full, chosen, objectives,
                                                                  f_all))
    else:
        chosen, name, why = fr.least_violating(archive, constraints, args.front_size)
        full = chosen
        doc['infeasible'] = {'binding_constraint': name, 'why': why}
        doc['base_design'] = base_row
    rows = front_rows(archive, chosen, variables)
    overrides = [design_overrides({v.name: archive.rows[v.name] for v in variables}, int(i),
                                  sweep.KEYS) for i in chosen]
    if feasible.size:
        doc['binding'] = fr.binding(archive.take(full), variables, constraints)
        doc['confirm'] = confirm_rows(args, rows, overrides, objectives)
    wall = time.perf_counter() - t0
    problem = (variables, objectives, constraints)
    doc['run'] = run_record(args, problem, archive, population=population, search_s=search_s,
                            wall=wall, batch_s=ev.seconds)
    files = write_outputs(args, problem, base, rows, overrides, doc=doc, archive=archive,
                          full=full)
    print_summary(doc, rows, variables, objectives, constraints, files, args)
    return 0 if feasible.size else 1


def base_design(base, variables, constraints, args) -> dict:
    """The base description's own design (by default the paper's) through the same batch."""
    rows = sweep.evaluate(base, {}, case=args.case, gravity=args.gravity,
                          bistable_in=BISTABLE_IN)
    rows |= {k: np.array([v]) for k, v in base_values(base, variables).items()}
    total, _ = violations(rows, constraints)
    out = {k: (v[0] if k == 'reason' else float(v[0])) for k, v in rows.items()}
    return out | {'violation': float(total[0]), 'feasible': bool(total[0] <= 0.0)}


def _versus(vs, full, chosen, objectives, f_all) -> dict | None:
    if vs is None:
        return None
    i = full[vs['index']]
    return {'design': f'{int(np.flatnonzero(chosen == i)[0]):02d}',
            'objective': objectives[0].column, 'gain_relative': vs['gain'],
            'at_least_as_good_in': [o.column for o in objectives[1:]],
            'value': float(-objectives[0].sense * f_all[i, 0])}


def front_rows(archive, chosen, variables) -> list:
    """One dict per written design, in front order: its variables, sweep's columns, rank,
    feasibility and violation."""
    width = max(2, len(str(len(chosen) - 1)))
    rows = []
    for k, i in enumerate(chosen):
        row = {'design': f'{k:0{width}d}', 'rank': k + 1,
               'feasible': bool(archive.violation[i] <= 0.0),
               'violation': float(archive.violation[i])}
        row |= {v.name: float(archive.rows[v.name][i]) for v in variables}
        row |= {c: (archive.rows[c][i] if c == 'reason' else float(archive.rows[c][i]))
                for c in sweep.COLUMNS}
        rows.append(row)
    return rows


def confirm_rows(args, rows, overrides, objectives) -> dict:
    """The twin figure of the first design and the confirmed ones, the beam's for
    ``--confirm`` designs spread along the front; written into ``rows``."""
    from jumper_analysis.design.beam_sweep import METRICS
    from jumper_analysis.design.optimize_confirm import (
        TWIN_KEYS,
        beam_rank_column,
        beam_ranks,
        confirm,
    )
    from jumper_analysis.design.parallel import progress_bar as bar
    k = min(args.confirm, len(rows))
    f = fr.minimised({o.column: np.array([r[o.column] for r in rows]) for o in objectives},
                     objectives)
    beam_rows = [int(i) for i in fr.spread(f, k)] if k else []
    twin_rows = sorted({0, *beam_rows})
    res = confirm(args.description, args.overrides, overrides, beam_rows=beam_rows,
                  twin_rows=twin_rows, case=args.case, gravity=args.gravity,
                  workers=args.workers, scheduler=args.scheduler,
                  progress=None if args.quiet else bar('confirm', 'designs'))
    for i, t in res['twin'].items():
        rows[i] |= {f'twin_{key}': t[key] for key in TWIN_KEYS} | {'twin_reason': t['reason']}
    column, sense = beam_rank_column(objectives)
    ranks = beam_ranks(res['beam'], column, sense)
    for i, b in res['beam'].items():
        rows[i] |= {f'beam_{key}': b[key] for key in METRICS} | {'beam_reason': b['reason'],
                                                                  'beam_rank': ranks.get(i)}
    return {'designs': [rows[i]['design'] for i in beam_rows],
            'twin_designs': [rows[i]['design'] for i in twin_rows],
            'beam_rank_by': column, 'wall_time_s': res['wall_time_s']}


def run_record(args, problem, archive, *, population, search_s, wall, batch_s) -> dict:
    """front.json's record of the run (``problem``: its variables, objectives and
    constraints)."""
    variables, objectives, constraints = problem
    return {
        'variables': [{'name': v.name, 'key': v.key, 'lo': v.lo, 'hi': v.hi,
                       'integer': v.integer} for v in variables],
        'objectives': [{'column': o.column, 'sense': 'maximize' if o.sense > 0 else 'minimize'}
                       for o in objectives],
        'constraints': [c.text for c in constraints],
        'built_in_constraints': 'S1 and S2 exist, liftoff occurs, the geometry is valid',
        'case': args.case, 'gravity_in_dynamics_m_s2': args.gravity, 'seed': args.seed,
        'description': args.description, 'overrides': list(args.overrides),
        'evaluations_asked': args.evaluations, 'evaluations': archive.size,
        'population': population, 'generations': int(archive.generation.max()) + 1,
        'feasible_evaluations': int(archive.feasible.sum()),
        'search_wall_time_s': search_s, 'batch_wall_time_s': batch_s,
        'evaluations_per_s': archive.size / search_s if search_s > 0 else None,
        'wall_time_s': wall,
    }


def write_outputs(args, problem, base, rows, overrides, *, doc, archive, full) -> dict:
    variables, objectives, constraints = problem
    from jumper_analysis.design.optimize_output import (
        design_tree,
        write_csv,
        write_design,
        write_json,
    )
    from jumper_analysis.design.optimize_plot import front_png
    out = Path(args.out)
    designs = []
    for row, ov in zip(rows, overrides):
        tree = design_tree(args.description, list(args.overrides) + list(ov),
                           f'{base.name} optimize {row["design"]}')
        header = (f'optimize front design {row["design"]} (rank {row["rank"]}): a partial '
                  'description, applied on top of the default one:\n'
                  f'  describe FILE | report --description FILE | -p description_file:=FILE\n'
                  + ', '.join(f'{o.column} = {row[o.column]:.6g}' for o in objectives))
        designs.append(write_design(out / 'designs' / f'{row["design"]}.yaml', tree, header))
    columns = output_columns(variables, bool(doc.get('confirm', {}).get('designs')))
    doc['rows'] = [{c: row.get(c) for c in columns} for row in rows]
    files = {'csv': write_csv(out / 'front.csv', columns, rows),
             'json': write_json(out / 'front.json', doc), 'designs': designs}
    beam_cols = {c for c in sweep.NUMERIC if f'beam_{c}' in columns}
    title = (f'optimize: {archive.size} designs, {doc["run"]["feasible_evaluations"]} '
             f'feasible, {len(full)} on the front ({args.case} reset actuation)'
             if doc['status'] == 'ok' else
             f'optimize: no feasible design in {archive.size}; binding '
             f'{doc["infeasible"]["binding_constraint"]}')
    front = full if doc['status'] == 'ok' else np.zeros(0, dtype=int)   # none: no front
    files['png'] = front_png(out / 'front.png', objectives, {
        'archive_rows': archive.rows, 'feasible': archive.feasible,
        'full_front': archive.take(front), 'front_rows': rows, 'beam_columns': beam_cols,
        'base': doc['base_design'], 'constraints': constraints}, title)
    return files


def output_columns(variables, confirmed: bool) -> list:
    from jumper_analysis.design.beam_sweep import METRICS
    from jumper_analysis.design.optimize_confirm import TWIN_KEYS
    cols = ['design'] + [v.name for v in variables] + list(sweep.COLUMNS)
    cols += ['rank', 'feasible', 'violation']
    cols += [f'twin_{k}' for k in TWIN_KEYS] + ['twin_reason']
    if confirmed:
        cols += [f'beam_{k}' for k in METRICS] + ['beam_reason', 'beam_rank']
    return cols


def print_summary(doc, rows, variables, objectives, constraints, files, args) -> None:
    r = doc['run']
    print(f'optimize: {r["evaluations"]} designs in {r["search_wall_time_s"]:.2f} s '
          f'({r["evaluations_per_s"]:.0f} designs/s; {r["generations"]} generations of '
          f'{r["population"]}), {r["feasible_evaluations"]} feasible')
    cols = list(dict.fromkeys([v.name for v in variables] + [o.column for o in objectives]
                              + [c.column for c in constraints]))
    extra = [c for c in ('twin_jump_height_eq17_m', 'beam_jump_height_eq17_m', 'beam_rank')
             if any(c in row for row in rows)]
    print('  '.join(['NN'] + [f'{c:>14.14s}' for c in cols + extra]))
    for row in rows:
        cells = [f'{_num(row.get(c)):>14s}' for c in cols + extra]
        print('  '.join([row['design']] + cells) + ('' if row['feasible'] else
                                                    f'  infeasible: {row["reason"]}'))
    if doc['status'] == 'ok':
        hv = doc['hypervolume']
        ref = ', '.join(f'{k} {v:.6g}' for k, v in hv['reference_point'].items())
        print(f'front: {hv["front_designs"]} non-dominated designs, {len(rows)} written; '
              f'hypervolume {hv["value"]:.6g} (reference {ref})')
        _print_base(doc['base_design'], objectives)
        for line in fr.binding_words(doc['binding'], variables):
            print(f'binding: {line}')
    else:
        inf = doc['infeasible']
        line = (f'no feasible design in {r["evaluations"]}: the binding constraint is '
                f'{inf["binding_constraint"]} ({inf["why"]}); the {len(rows)} '
                'least-violating designs are written')
        print(line)
        print(f'optimize: {line}', file=sys.stderr)
    print(f'files: {files["csv"]}, {files["json"]}, {files["png"]}, '
          f'{len(files["designs"])} designs in {Path(args.out) / "designs"}')


def _print_base(b, objectives) -> None:
    figs = ', '.join(f'{o.column} {b[o.column]:.6g}' for o in objectives)
    state = 'feasible' if b['feasible'] else f'infeasible ({b["reason"] or "constraints"})'
    print(f'base design: {figs} ({state})')
    vs = b.get('versus_front')
    if vs:
        others = ', '.join(vs['at_least_as_good_in']) or 'nothing else'
        print(f'  front design {vs["design"]}: {vs["objective"]} {vs["value"]:.6g} '
              f'({100 * vs["gain_relative"]:+.1f} %) at an equal or better {others}')


def _num(v) -> str:
    if v is None:
        return '-'
    if isinstance(v, str):
        return v or '-'
    return f'{v:.6g}'


__all__ = ['base_design', 'front_rows', 'output_columns', 'run']
