"""sweep: vectorised grid equals the scalar analyses; NaN + reason for impossible designs."""
import csv
import math

import numpy as np
import pytest
from figure_check import assert_figure
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_analysis.design import equilibria as eqm
from jumper_analysis.design import reset as rs
from jumper_analysis.design import sweep
from jumper_description.design.description import load_description
from jumper_sim_node.models.prb import snap as prb_snap


@pytest.fixture(scope='module')
def desc():
    return load_description()


def test_grid_point_equals_the_scalar_models(desc):
    axes = [sweep.parse_vary('alpha_deg=50,55,60'), sweep.parse_vary('corner.foot_length_L2_mm=25')]
    out = sweep.run_sweep(desc, axes, case='with')
    assert out['shape'] == (3, 1)
    i = 1                                   # alpha 55, L2 25: the paper's design
    snap = prb_snap.simulate_snap(desc, 'with', gravity=0.0)
    assert out['transition_time_s'][i] == pytest.approx(snap.liftoff.t, rel=1e-4)
    assert out['vertical_ke_j'][i] == pytest.approx(snap.liftoff.ke_vertical, rel=1e-3)
    assert out['jump_height_eq17_m'][i] == pytest.approx(snap.liftoff.eq17_height(9.81),
                                                          rel=1e-3)
    eq = eqm.equilibria(desc)
    assert out['theta_s1_deg'][i] == pytest.approx(math.degrees(eq.s1.theta), abs=1e-9)
    assert out['theta_s2_deg'][i] == pytest.approx(math.degrees(eq.s2.theta), abs=1e-9)
    r = rs.reset_analysis(desc)
    assert out['reset_min_margin_n'][i] == pytest.approx(r.min_margin, rel=1e-6)
    # other points: the scalar models on the overridden description
    d60 = desc.with_overrides({'corner.alpha_deg': 60})
    s60 = prb_snap.simulate_snap(d60, 'with', gravity=0.0)
    assert out['transition_time_s'][2] == pytest.approx(s60.liftoff.t, rel=1e-4)
    assert out['reset_min_margin_n'][2] == pytest.approx(
        rs.reset_analysis(d60).min_margin, rel=1e-6)


def test_impossible_designs_get_nan_and_a_reason(desc):
    axes = [sweep.parse_vary('ei_nmm2=3000,47000')]
    out = sweep.run_sweep(desc, axes, case='without')
    assert np.isnan(out['jump_height_eq17_m'][0]) and 'no S2' in out['reason'][0]
    assert np.isfinite(out['jump_height_eq17_m'][1]) and out['reason'][1] == ''
    out = sweep.run_sweep(desc, [sweep.parse_vary('start_deg=5.075,40')])
    # the description's own rule and words (jumper_description.design.rules)
    assert np.isnan(out['transition_time_s'][1])
    assert out['reason'][1] == ('snap.start_angle_deg: must be below the straight-leaf angle '
                                '90 - alpha')


def test_cli_writes_csv_and_png(tmp_path, capsys):
    rc = sweep.main(['--vary', 'alpha_deg=50:60:3', '--vary', 'l2_mm=20:30:2', '--out',
                     str(tmp_path)])
    assert rc == 0
    with open(tmp_path / 'sweep.csv') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and 'reason' in rows[0] and 'reset_min_margin_n' in rows[0]
    assert_figure(tmp_path / 'sweep_height.png')
    cap = capsys.readouterr()
    assert '6 designs' in cap.out and cap.err == ''      # no progress bar into a capture


def test_progress_bar_is_drawn_on_a_terminal():
    import io

    from jumper_analysis.design.parallel import progress_bar

    class Terminal(io.StringIO):
        def isatty(self):
            return True
    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        bar = progress_bar('sweep', 'designs', stream=stream)
        bar(3, 6)
        bar(6, 6)
    assert tty.getvalue().endswith('] 6/6 designs\n') and '3/6' in tty.getvalue()
    assert pipe.getvalue() == ''


@pytest.mark.parametrize('argv, needle', [
    ([], '--vary'),
    (['--vary', 'colour=1:2:3'], 'not a sweepable key'),
    (['--vary', 'alpha_deg=1:2'], 'LO:HI:N'),
    (['--vary', 'alpha_deg=50', '--set', 'corner.alpha_deg=100'], 'corner.alpha_deg'),
])
def test_cli_errors_exit_2(tmp_path, capsys, argv, needle):
    assert sweep.main(argv + ['--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def test_actuator_strokes_are_eqs_6_and_7(desc):
    """f2_stroke_mm is Eq. 7's x2 = c + 2 L1 sin(theta) - L0 at S2 (the closed form
    (pi - 2 alpha - M* a / EI) / 2), the largest on a dense reset path; f1_stroke_mm is
    Eq. 6's x1 = c - b sin(theta) - L0 at the release angle (5.075 deg). Paper's design:
    109.60 mm against the springs' 110 mm free stroke."""
    out = sweep.run_sweep(desc, [sweep.parse_vary('alpha_deg=55')])
    a, b, alpha = desc.leaf.length, desc.tape.length, desc.corner.alpha
    l1, l0 = desc.corner.l1, desc.actuation.niti.unstretched_length

    def chord(th):
        phi = math.pi - 2.0 * alpha - 2.0 * th
        return 2.0 * a / phi * np.sin(phi / 2.0)

    s2 = 0.5 * (math.pi - 2 * alpha - desc.tape_law.post_buckled_moment * a
                / desc.leaf.bending_stiffness)
    x2 = chord(s2) + 2 * l1 * math.sin(s2) - l0
    assert out['f2_stroke_mm'][0] == pytest.approx(1e3 * x2, rel=1e-9)
    assert out['f2_stroke_mm'][0] == pytest.approx(109.604, abs=1e-3)
    path = np.linspace(math.radians(out['theta_s1_deg'][0]), s2, 2001)
    assert np.max(chord(path) + 2 * l1 * np.sin(path) - l0) == pytest.approx(x2, rel=1e-12)
    th = desc.snap.start_angle
    assert out['f1_stroke_mm'][0] == pytest.approx(
        1e3 * (chord(th) - b * math.sin(th) - l0), rel=1e-9)


def test_evaluate_is_the_grid_point_by_point(desc):
    """sweep.evaluate on scattered designs (the optimiser's populations) gives each design
    the same figures as the grid, bit for bit: one code path, and the designs the batch
    cannot run skip it without changing the others."""
    axes = [sweep.parse_vary('alpha_deg=40,55,70'), sweep.parse_vary('ei_nmm2=3000,47000')]
    grid = sweep.run_sweep(desc, axes)
    order = np.array([5, 0, 3, 1, 4, 2])
    pts = sweep.evaluate(desc, {k: grid[k][order] for k in ('alpha_deg', 'ei_nmm2')})
    for k in sweep.NUMERIC:
        np.testing.assert_array_equal(pts[k], grid[k][order], err_msg=k)
    assert list(pts['reason']) == list(grid['reason'][order])
    assert (grid['reason'] != '').any() and (grid['reason'] == '').any()


#: a design that the bare structure's S1/S2 (Fig. 1a) accept but that is not bistable with
#: its cold actuators in the 'with' case (an early optimize front point: the cold F2 pulls
#: it back from S2), and its neighbour on that front, which is
NOT_BISTABLE = {'alpha_deg': 40.00200635441971, 'l1_mm': 8.91351008421269,
                'l2_mm': 39.89560192790483, 'ei_nmm2': 31230.556695103478,
                'a_mm': 125.63030116730442, 'b_mm': 90.11715452365223}
BISTABLE = {'alpha_deg': 40.019994067884326, 'l1_mm': 12.187044110463747,
            'l2_mm': 39.97243047395408, 'ei_nmm2': 33018.9715352704,
            'a_mm': 120.98927557037561, 'b_mm': 90.00578779140508}


def _engine_refuses(values: dict, case: str) -> bool:
    from jumper_analysis.design.beam_sweep import design_overrides
    from jumper_sim_node.cycle.engine import CycleError, make_cycle
    d = load_description(None, list(design_overrides({k: [v] for k, v in values.items()}, 0,
                                                     sweep.KEYS)))
    try:
        make_cycle(d, model='prb', start='paper', case=case, sample_rate_hz=20000.0)
    except CycleError as exc:
        assert 'not bistable' in str(exc)
        return True
    return False


def test_cold_bistability_is_the_cycle_engines(desc):
    """A design without a cold S1 or S2 (the cycle engine's equilibria, which the twin and
    the live graph start from) gets NaN and the reason, exactly where make_cycle refuses."""
    for values, refused in ((NOT_BISTABLE, True), (BISTABLE, False)):
        out = sweep.evaluate(desc, {k: [v] for k, v in values.items()}, case='with')
        assert ('not bistable' in out['reason'][0]) == refused == _engine_refuses(values, 'with')
        assert np.isnan(out['jump_height_eq17_m'][0]) == refused
    assert 'no cold S2' in sweep.evaluate(desc, {k: [v] for k, v in NOT_BISTABLE.items()},
                                          case='with')['reason'][0]


@given(x=st.tuples(*[st.floats(0.0, 1.0)] * 6), case=st.sampled_from(['with', 'without']))
@settings(max_examples=25, deadline=None)
def test_cold_bistability_agrees_with_the_engine_anywhere(x, case):
    box = {'alpha_deg': (40, 70), 'l1_mm': (5, 30), 'l2_mm': (10, 40),
           'ei_nmm2': (30000, 70000), 'a_mm': (90, 150), 'b_mm': (90, 150)}
    values = {k: lo + u * (hi - lo) for (k, (lo, hi)), u in zip(box.items(), x)}
    d = load_description()
    reason = sweep.evaluate(d, {k: [v] for k, v in values.items()}, case=case)['reason'][0]
    if reason == '' or 'not bistable' in reason:
        assert ('not bistable' in reason) == _engine_refuses(values, case)
