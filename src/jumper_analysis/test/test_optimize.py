"""optimize: the request, the search on the sweep's batch, the front and its files, the
beam and twin confirmations, and the refusals (jumper_analysis.design.optimize*)."""
from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_sweep import assert_figure

from jumper_analysis.design import optimize, sweep
from jumper_analysis.design import optimize_front as fr
from jumper_analysis.design import optimize_spec as spec
from jumper_analysis.design.beam_sweep import beam_point
from jumper_analysis.design.optimize_confirm import TWIN_KEYS, twin_point
from jumper_analysis.design.optimize_search import (
    BUILT_IN_VIOLATION,
    Evaluator,
    progress_bar,
    run_search,
)
from jumper_description.design.description import load_description

#: every option of optimize (the issue's list and the executor's)
OPTIONS = ('--vary', '--maximize', '--minimize', '--constraint', '--description', '--set',
           '--case', '--gravity', '--evaluations', '--population', '--seed', '--front-size',
           '--confirm', '--workers', '--scheduler', '--out', '--quiet')
#: a small two-objective run shared by the tests of the outputs
SMALL = ['--vary', 'alpha_deg=45:65', '--vary', 'corner.foot_length_L2_mm=15:35',
         '--vary', 'l1_mm=10:25', '--maximize', 'jump_height_eq17_m',
         '--maximize', 'reset_min_margin_n', '--constraint', 'f2_stroke_mm<=110',
         '--evaluations', '600', '--population', '60', '--seed', '3', '--front-size', '8',
         '--confirm', '2', '--workers', '1', '--quiet']


@pytest.fixture(scope='module')
def desc():
    return load_description()


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp('optimize') / 'run'
    rc = optimize.main(SMALL + ['--out', str(out)])
    assert rc == 0
    with open(out / 'front.csv') as f:
        rows = list(csv.DictReader(f))
    return out, rows, json.loads((out / 'front.json').read_text())


# ---------------------------------------------------------------------------- the request
def test_variables_by_short_name_or_description_key():
    a = spec.parse_variable('alpha_deg=40:70')
    b = spec.parse_variable('corner.alpha_deg=40:70')
    assert a == b == spec.Variable('alpha_deg', 40.0, 70.0)
    assert a.key == 'corner.alpha_deg' and not a.integer
    assert spec.parse_variable('f2_per_half=1:2').integer
    with pytest.raises(spec.OptimizeError, match='LO 0 is outside'):
        spec.parse_variable('f2_per_half=0:2')      # no F2 spring: no reset (issue 24)


@given(lo=st.floats(0.01, 89.0), width=st.floats(0.001, 80.0))
@settings(max_examples=60, deadline=None)
def test_bounds_inside_the_schema_parse_and_outside_refuse(lo, width):
    hi = lo + width
    if hi < 90.0:
        v = spec.parse_variable(f'alpha_deg={lo!r}:{hi!r}')
        assert (v.lo, v.hi) == (lo, hi)
    else:
        with pytest.raises(spec.OptimizeError, match='outside the valid range'):
            spec.parse_variable(f'alpha_deg={lo!r}:{hi!r}')


@given(value=st.floats(-1e6, 1e6, allow_nan=False), op=st.sampled_from(['<=', '>=']),
       x=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=20))
@settings(max_examples=80, deadline=None)
def test_constraint_violation_is_zero_exactly_where_it_holds(value, op, x):
    c = spec.parse_constraint(f'reset_min_margin_n{op}{value!r}', [])
    assert (c.column, c.op, c.value) == ('reset_min_margin_n', op, value)
    v = c.violation(x)
    holds = np.array(x) <= value if op == '<=' else np.array(x) >= value
    assert np.all(v >= 0.0) and np.array_equal(v == 0.0, holds)
    assert np.allclose(v * c.scale, np.abs(np.array(x) - value) * ~holds)


@given(text=st.text(max_size=30))
@settings(max_examples=100, deadline=None)
def test_any_constraint_text_parses_or_is_one_line_refusal(text):
    try:
        c = spec.parse_constraint(text, [])
    except spec.OptimizeError as exc:
        assert '\n' not in str(exc) and str(exc).startswith('--constraint')
    else:
        assert c.column in spec.columns_of([]) and math.isfinite(c.value)


def test_the_box_is_checked_at_its_corners(desc):
    ok = [spec.parse_variable('l1_mm=10:40'), spec.parse_variable('b_mm=90:150')]
    spec.check_box(desc, ok)
    bad = [spec.parse_variable('l1_mm=10:50'), spec.parse_variable('b_mm=90:150')]
    with pytest.raises(spec.OptimizeError, match='corner l1_mm=50, b_mm=90'):
        spec.check_box(desc, bad)


# ---------------------------------------------------------------------------- the front
@given(f=st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1,
                  max_size=40))
@settings(max_examples=80, deadline=None)
def test_non_dominated_rows_are_the_pareto_set(f):
    f = np.array(f)
    nd = fr.non_dominated(f)
    dominated = np.array([np.any(np.all(f <= p, axis=1) & np.any(f < p, axis=1)) for p in f])
    assert set(map(tuple, f[nd])) == set(map(tuple, f[~dominated]))
    assert np.all(np.diff(f[nd, 0]) >= 0)           # ordered by the first objective
    pick = fr.spread(f[nd], 5)
    assert len(pick) == min(5, len(nd)) and 0 in pick and len(nd) - 1 in pick


def test_hypervolume_of_a_staircase():
    front = np.array([[0.0, 2.0], [1.0, 1.0], [2.0, 0.0]])
    assert fr.hypervolume(front, np.array([3.0, 3.0])) == pytest.approx(6.0)
    assert fr.hypervolume(np.array([[1.0]]), np.array([4.0])) == 3.0


# ---------------------------------------------------------------------------- search quality
def test_single_objective_equals_the_best_of_a_dense_sweep(desc):
    """Two variables, one objective (the Eq. 17 height over EI and the leaf length, whose
    best lies inside the bounds): the GA's best with 2,000 evaluations equals the best of a
    101 x 101 sweep grid (10,201 designs) over the same bounds to 0.5 % (measured: +0.15 %,
    the GA's continuous design beats the grid's)."""
    grid = sweep.run_sweep(desc, [sweep.parse_vary('ei_nmm2=30000:70000:101'),
                                  sweep.parse_vary('a_mm=90:150:101')])
    best_grid = np.nanmax(grid['jump_height_eq17_m'])
    variables = [spec.parse_variable('ei_nmm2=30000:70000'), spec.parse_variable('a_mm=90:150')]
    ev = Evaluator(desc, variables, [spec.Objective('jump_height_eq17_m', 1)], [])
    archive = run_search(ev, evaluations=2000, population=100, seed=1)
    best = np.max(np.where(archive.feasible, archive.rows['jump_height_eq17_m'], -np.inf))
    assert best == pytest.approx(best_grid, rel=5e-3)
    assert archive.size == 2000


@pytest.mark.slow
def test_random_search_with_the_same_budget_dominates_no_front_point(desc):
    """bench_optimize's problem (6 variables, 2 objectives, 2 constraints) with 10,000
    evaluations at the default 40 generations: no feasible design of 10,000 uniform random
    ones dominates a front point by more than 1 % in both objectives; the front's
    hypervolume is the larger (measured 4.31 against 3.34 at seed 2, reference the worse
    nadir of the two; with 20 generations of 500 one point at this seed was dominated)."""
    variables = [spec.parse_variable(t) for t in (
        'alpha_deg=40:70', 'l1_mm=5:30', 'l2_mm=10:40', 'ei_nmm2=30000:70000', 'a_mm=90:150',
        'b_mm=90:150')]
    objectives = [spec.Objective('jump_height_eq17_m', 1), spec.Objective('reset_min_margin_n', 1)]
    constraints = [spec.parse_constraint('reset_min_margin_n>=1', variables),
                   spec.parse_constraint('f2_stroke_mm<=110', variables)]
    ev = Evaluator(desc, variables, objectives, constraints)
    archive = run_search(ev, evaluations=10000, population=250, seed=2)
    f = fr.minimised(archive.rows, objectives)
    ok = np.flatnonzero(archive.feasible)
    front = f[ok[fr.non_dominated(f[ok])]]
    rng = np.random.default_rng(102)
    x = np.column_stack([rng.uniform(v.lo, v.hi, 10000) for v in variables])
    rand = Evaluator(desc, variables, objectives, constraints)
    rand(x)
    ra = rand.archive()
    fr_ = fr.minimised(ra.rows, objectives)[ra.feasible]
    u_r, u_p = -fr_, -front                              # the user's sense: larger is better
    beats = np.all(u_r[:, None, :] > u_p[None, :, :] + 0.01 * np.abs(u_p[None, :, :]), axis=2)
    assert not beats.any(), u_p[beats.any(axis=0)]
    ref = np.maximum(fr.reference_point(f[ok]), fr.reference_point(fr_))
    hv_opt = fr.hypervolume(front, ref)
    hv_rand = fr.hypervolume(fr_[fr.non_dominated(fr_)], ref)
    assert hv_opt > hv_rand


def test_a_seed_makes_the_run_bit_reproducible(tmp_path, small):
    out, _, _ = small
    again = tmp_path / 'again'
    assert optimize.main(SMALL + ['--out', str(again)]) == 0
    assert (again / 'front.csv').read_bytes() == (out / 'front.csv').read_bytes()
    for f in sorted((out / 'designs').iterdir()):
        assert (again / 'designs' / f.name).read_bytes() == f.read_bytes()
    other = tmp_path / 'other'
    seed4 = [('4' if SMALL[i - 1] == '--seed' else a) for i, a in enumerate(SMALL)]
    assert optimize.main(seed4 + ['--out', str(other)]) == 0
    assert (other / 'front.csv').read_bytes() != (out / 'front.csv').read_bytes()


# ---------------------------------------------------------------------------- the outputs
def test_front_csv_json_and_designs(small, desc):
    out, rows, doc = small
    assert doc['status'] == 'ok' and len(rows) == len(doc['rows']) <= 8
    cols = list(rows[0])
    for c in ['alpha_deg', 'l2_mm', 'l1_mm', *sweep.COLUMNS, 'rank', 'feasible', 'violation',
              'beam_jump_height_eq17_m', 'beam_rank', 'twin_jump_height_eq17_m']:
        assert c in cols, c
    assert [int(r['rank']) for r in rows] == list(range(1, len(rows) + 1))
    h = [float(r['jump_height_eq17_m']) for r in rows]
    m = [float(r['reset_min_margin_n']) for r in rows]
    assert h == sorted(h, reverse=True) and m == sorted(m)        # a front of two maxima
    assert all(r['feasible'] == 'true' and float(r['violation']) == 0 for r in rows)
    assert all(float(r['f2_stroke_mm']) <= 110 for r in rows)
    run = doc['run']
    assert run['evaluations'] == 600 and run['seed'] == 3 and run['generations'] == 10
    assert [v['name'] for v in run['variables']] == ['alpha_deg', 'l2_mm', 'l1_mm']
    assert run['constraints'] == ['f2_stroke_mm<=110']
    assert doc['hypervolume']['value'] > 0 and set(doc['hypervolume']['reference_point']) == {
        'jump_height_eq17_m', 'reset_min_margin_n'}
    # each YAML is the design the batch evaluated, bit for bit (front.json keeps repr floats)
    for row in doc['rows']:
        d = load_description(str(out / 'designs' / f'{row["design"]}.yaml'))
        again = sweep.evaluate(d, {})
        for c in sweep.NUMERIC:
            assert again[c][0] == row[c] or (math.isnan(again[c][0]) and row[c] is None), c
        assert d.corner.alpha == pytest.approx(math.radians(row['alpha_deg']), rel=1e-15)


@pytest.mark.slow
def test_every_tool_accepts_a_design_as_it_is(small, tmp_path, capsys):
    """describe, report --description (Table 1: both cases) and the cycle engine the nodes
    run, in either case, take each designs/NN.yaml unchanged."""
    from jumper_analysis.design import report
    from jumper_description.cli import main as describe
    from jumper_sim_node.cycle.engine import make_cycle
    out, rows, _ = small
    for r in rows:
        path = str(out / 'designs' / f'{r["design"]}.yaml')
        d = load_description(path)
        for case in ('with', 'without'):
            make_cycle(d, model='prb', start='s1', case=case, sample_rate_hz=20000.0)
    path = str(out / 'designs' / '00.yaml')
    assert describe([path]) == 0
    assert report.main(['--description', path, '--no-cycle', '--no-plots', '--out',
                        str(tmp_path / 'report')]) == 0
    assert 'santer2010 optimize 00' in capsys.readouterr().out


def test_the_base_design_against_the_front(small):
    """The paper's design (the base) through the same batch, and the front design that
    beats its height at an equal or better reset margin."""
    _, _, doc = small
    base = doc['base_design']
    assert base['alpha_deg'] == 55.0 and base['l2_mm'] == 25.0 and base['l1_mm'] == 17.0
    assert base['jump_height_eq17_m'] == pytest.approx(0.16235, abs=1e-5)   # README, g = 0
    vs = base['versus_front']
    row = next(r for r in doc['rows'] if r['design'] == vs['design'])
    assert row['reset_min_margin_n'] >= base['reset_min_margin_n']
    assert vs['gain_relative'] == pytest.approx(
        row['jump_height_eq17_m'] / base['jump_height_eq17_m'] - 1.0, rel=1e-12)
    assert vs['gain_relative'] > 0


def test_beam_and_twin_confirm_the_rows(small):
    """--confirm 2: the front's two ends through beam_point (sweep --model beam's worker) on
    each design's YAML, ranked by the beam; the first row (and the confirmed ones) carry the
    live graph's paper-mode figure (twin_point)."""
    out, rows, doc = small
    confirmed = [r for r in rows if r['beam_jump_height_eq17_m'] != '']    # empty: not run
    assert [r['design'] for r in confirmed] == doc['confirm']['designs'] == [
        rows[0]['design'], rows[-1]['design']]
    for r in confirmed:
        b = beam_point(str(out / 'designs' / f'{r["design"]}.yaml'), (), 'with', 0.0)
        assert float(r['beam_jump_height_eq17_m']) == pytest.approx(b['jump_height_eq17_m'],
                                                                    rel=1e-9)
    assert sorted(int(r['beam_rank']) for r in confirmed) == [1, 2]
    assert doc['confirm']['beam_rank_by'] == 'jump_height_eq17_m'
    t = twin_point(str(out / 'designs' / f'{rows[0]["design"]}.yaml'), (), 'with')
    for k in TWIN_KEYS:
        assert float(rows[0][f'twin_{k}']) == pytest.approx(t[k], rel=1e-9), k
    for r in rows:
        twin = r['design'] in doc['confirm']['twin_designs']
        assert (r['twin_reason'] == '' and r['twin_jump_height_eq17_m'] != '') == twin


def test_front_png_is_a_figure(small, tmp_path):
    out, _, _ = small
    assert_figure(out / 'front.png')
    three = tmp_path / 'three'
    assert optimize.main(['--vary', 'alpha_deg=45:65', '--vary', 'l2_mm=15:35',
                          '--maximize', 'jump_height_eq17_m', '--maximize',
                          'reset_min_margin_n', '--minimize', 'transition_time_s',
                          '--evaluations', '200', '--population', '50', '--quiet',
                          '--out', str(three)]) == 0
    assert_figure(three / 'front.png', min_size=(900, 300))
    one = tmp_path / 'one'
    assert optimize.main(['--vary', 'alpha_deg=45:65', '--minimize', 'transition_time_s',
                          '--evaluations', '200', '--population', '50', '--quiet',
                          '--out', str(one)]) == 0
    assert_figure(one / 'front.png')
    with open(one / 'front.csv') as f:
        assert len(list(csv.DictReader(f))) == 1


# ---------------------------------------------------------------------------- refusals
@pytest.mark.parametrize('argv, needle', [
    (['--vary', 'colour=1:2', '--maximize', 'jump_height_eq17_m'], 'not a sweepable key'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'height'], 'unknown column'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--constraint',
      'colour<=1'], 'unknown column'),
    (['--vary', 'alpha_deg=60:50', '--maximize', 'jump_height_eq17_m'], 'LO must be below HI'),
    (['--vary', 'alpha_deg=55:55', '--maximize', 'jump_height_eq17_m'], 'LO must be below HI'),
    (['--vary', 'alpha_deg=50:95', '--maximize', 'jump_height_eq17_m'], 'outside the valid'),
    (['--vary', 'l1_mm=10:70', '--maximize', 'jump_height_eq17_m'], 'not a valid design'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--constraint',
      'reset_min_margin_n<5'], 'expected COLUMN<=V'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--constraint',
      'reset_min_margin_n>=big'], 'expected COLUMN<=V'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--evaluations', '99',
      '--population', '100'], 'below one population'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--evaluations',
      '20'], 'below one population'),
    (['--vary', 'alpha_deg=50:60:3', '--maximize', 'jump_height_eq17_m'], 'KEY=LO:HI'),
    (['--vary', 'alpha_deg=50:60'], '--maximize'),
    (['--maximize', 'jump_height_eq17_m'], '--vary'),
    (['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m', '--set',
      'corner.alpha_deg=100'], 'corner.alpha_deg'),
])
def test_bad_requests_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, argv, needle):
    out = tmp_path / 'out'
    assert optimize.main(argv + ['--out', str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and err.startswith('optimize: error')
    assert not out.exists()


def test_no_feasible_design_exits_1_with_the_least_violating(tmp_path, capsys):
    out = tmp_path / 'out'
    rc = optimize.main(['--vary', 'alpha_deg=50:60', '--vary', 'l2_mm=20:30', '--maximize',
                        'jump_height_eq17_m', '--constraint', 'reset_min_margin_n>=30',
                        '--evaluations', '200', '--population', '50', '--front-size', '5',
                        '--out', str(out)])
    assert rc == 1
    err = capsys.readouterr().err
    assert 'binding constraint is reset_min_margin_n>=30' in err
    doc = json.loads((out / 'front.json').read_text())
    assert doc['status'] == 'infeasible'
    assert doc['infeasible']['binding_constraint'] == 'reset_min_margin_n>=30'
    rows = doc['rows']
    assert len(rows) == 5 and not any(r['feasible'] for r in rows)
    v = [r['violation'] for r in rows]
    assert v == sorted(v) and v[0] == pytest.approx((30 - rows[0]['reset_min_margin_n']) / 30)
    assert sorted(p.name for p in (out / 'designs').iterdir()) == [f'0{i}.yaml' for i in range(5)]
    assert (out / 'front.png').is_file()


def test_a_design_the_batch_cannot_run_keeps_its_reason(desc):
    """The built-in constraint: a design without S2 is infeasible with the sweep's reason."""
    variables = [spec.parse_variable('ei_nmm2=3000:47000')]
    ev = Evaluator(desc, variables, [spec.Objective('jump_height_eq17_m', 1)], [])
    _f, g, rows = ev(np.array([[3000.0], [47000.0]]))
    assert g[0, 0] == BUILT_IN_VIOLATION and 'no S2' in rows['reason'][0]
    assert g[1, 0] == 0.0 and rows['reason'][1] == ''


# ---------------------------------------------------------------------------- the shell
class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal_and_not_quiet():
    state = {'best': -0.25, 'feasible': 30, 'n': 40}
    objective = spec.Objective('jump_height_eq17_m', 1)
    tty, pipe, quiet = _Tty(), io.StringIO(), _Tty()
    for stream, enabled in ((tty, True), (pipe, True), (quiet, False)):
        bar = progress_bar(objective, stream=stream, enabled=enabled)
        bar(1, 2, state)
        bar(2, 2, state)
    assert 'generation 2/2' in tty.getvalue() and 'best jump_height_eq17_m 0.25' in tty.getvalue()
    assert 'feasible 75 %' in tty.getvalue() and tty.getvalue().endswith('\n')
    assert pipe.getvalue() == '' and quiet.getvalue() == ''


def test_a_run_into_a_pipe_writes_nothing_on_stderr(tmp_path, capsys):
    assert optimize.main(['--vary', 'alpha_deg=45:65', '--maximize', 'jump_height_eq17_m',
                          '--evaluations', '100', '--population', '50',
                          '--out', str(tmp_path / 'o')]) == 0
    cap = capsys.readouterr()
    assert cap.err == '' and 'hypervolume' in cap.out


def test_help_lists_every_option(capsys):
    with pytest.raises(SystemExit) as exc:
        optimize.main(['--help'])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for opt in OPTIONS:
        assert opt in text, opt


def test_objectives_and_constraints_on_varied_keys(tmp_path):
    """A varied key is a column too (as in sweep.csv), named by its short name or its
    description key; the base design is checked against it like every design."""
    out = tmp_path / 'o'
    assert optimize.main(['--vary', 'alpha_deg=45:65', '--vary', 'l2_mm=15:35',
                          '--maximize', 'jump_height_eq17_m', '--minimize', 'l2_mm',
                          '--constraint', 'corner.alpha_deg<=60', '--evaluations', '200',
                          '--population', '50', '--quiet', '--out', str(out)]) == 0
    doc = json.loads((out / 'front.json').read_text())
    assert doc['run']['constraints'] == ['alpha_deg<=60']
    assert all(r['alpha_deg'] <= 60 for r in doc['rows'])
    assert doc['base_design']['feasible'] and doc['base_design']['l2_mm'] == 25.0
    assert [r['l2_mm'] for r in doc['rows']] == sorted(r['l2_mm'] for r in doc['rows'])[::-1]
