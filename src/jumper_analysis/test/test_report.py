"""report CLI: Table 1 rows, JSON keys, figures, one-line errors with exit 2; the default
report and its opt-in parts (--losses here; --cycle's rows in test_report_cycle.py)."""
import contextlib
import io
import json

import pytest
from figure_check import assert_figure

from jumper_analysis.design import report

KEYS = ('vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s')


def _report_json(out, *flags):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = report.main(['--json', '--no-cache', '--out', str(out), *flags])
    assert rc == 0
    return json.loads(buf.getvalue())


@pytest.fixture(scope='module')
def rep_json(tmp_path_factory):
    """The default report: Table 1's rows, figures; no calibrations, no cycle."""
    out = tmp_path_factory.mktemp('report')
    return _report_json(out), out


@pytest.fixture(scope='module')
def rep_losses(tmp_path_factory):
    """report --losses (the calibrations and their figures, about 10 s)."""
    out = tmp_path_factory.mktemp('report_losses')
    return _report_json(out, '--losses'), out


def test_json_rows_and_keys(rep_json):
    rep, _ = rep_json
    rows = {r['row']: r for r in rep['rows']}
    for name in ('perfect transfer', 'analytic model', 'analytic model + gravity (the twin)'):
        for case in ('without', 'with'):
            vals = rows[name]['cases'][case]
            for key in KEYS:
                assert key in vals and key in vals['paper'] and key in vals['rel_diff']
    pt = rows['perfect transfer']['cases']
    assert pt['without']['jump_height_eq17_m'] == pytest.approx(0.556, rel=0.02)
    assert pt['with']['jump_height_eq17_m'] == pytest.approx(0.319, rel=0.02)
    assert pt['without']['transition_time_s'] is None
    an = rows['analytic model']['cases']
    # the paper's analytic model: 6.1 ms / 7.2 ms, 0.254 m / 0.146 m. The model's own
    # values are checked against an independent solution of Eq. 4 below
    # (test_analytic_rows_equal_the_energy_quadrature_of_eq4); against the paper, the
    # documented differences (README Table 1: +2.7 % / +11.2 % on s Eq. 17, +3.0 % / +11.5 %
    # on KE, -1.0 % / -2.8 % on t) hold to the README's printed 0.1 %: a change of the
    # gap is a change of the model, not noise.
    gaps = {('without', 'jump_height_eq17_m'): 0.027, ('with', 'jump_height_eq17_m'): 0.112,
            ('without', 'vertical_ke_j'): 0.030, ('with', 'vertical_ke_j'): 0.115,
            ('without', 'transition_time_s'): -0.010, ('with', 'transition_time_s'): -0.028}
    for (case, key), gap in gaps.items():
        rel = an[case]['rel_diff'][key]
        assert rel == pytest.approx(an[case][key] / an[case]['paper'][key] - 1.0, rel=1e-12)
        assert abs(rel - gap) <= 0.0005 + 1e-12, (case, key, rel, gap)
    # reset actuation makes the jump lower and the snap slower
    assert an['with']['jump_height_eq17_m'] < an['without']['jump_height_eq17_m']
    assert an['with']['transition_time_s'] > an['without']['transition_time_s']
    tw = rows['analytic model + gravity (the twin)']['cases']
    for case in ('without', 'with'):
        # sampled at 20 kHz vs event-located: within 0.1 %
        for k, err in tw[case]['sampled_vs_event'].items():
            assert abs(err) < 1e-3, (case, k, err)
        assert tw[case]['jump_height_com_m'] < tw[case]['jump_height_eq17_m']
    assert rep['reset']['consistent']['possible']
    assert rep['reset']['consistent']['min_margin_n'] > 0
    assert rep['one_tape_bent']['passes']


def _eq4_reference(case):
    """The paper's analytic model (Eq. 4: 1-DOF, gravity 0, F1 slack, release at rest from
    the snap start angle) solved without time stepping: energy conservation gives
    theta_dot(theta) = sqrt(2 (V(theta0) - V(theta)) / A(theta)), the ground force per
    foot lam = m ((xb' + xt') theta_ddot + (xb'' + xt'') theta_dot^2) locates liftoff
    (Brent), and t = integral of dtheta / theta_dot (substitution theta = theta0 + u^2 for
    the 1/sqrt start). Returns (t, vertical KE, s Eq. 17, s com)."""
    import math

    import numpy as np
    from scipy.integrate import quad
    from scipy.optimize import brentq

    from jumper_description.design.description import load_description
    from jumper_sim_node.models.prb.dynamics import (
        PrbParameters,
        generalized_force,
        potential_energy,
    )
    from jumper_sim_node.models.prb.kinematics import generalized_mass, kinematics
    d = load_description()
    p = PrbParameters.from_description(d, case=case, gravity=0.0)
    geo, m, th0 = p.geometry, p.geometry.m, d.snap.start_angle

    def pot(th):
        return float(potential_energy(p, th, 0.0, 0.0, 0.0, f1_active=False))

    v0 = pot(th0)

    def rate(th):
        a_mass, _ = generalized_mass(geo, kinematics(geo, th))
        return math.sqrt(max(2.0 * (v0 - pot(th)) / a_mass, 0.0))

    def lam(th):
        k = kinematics(geo, th)
        a_mass, b_mass = generalized_mass(geo, k)
        w = rate(th)
        q = float(generalized_force(p, k, w, 0.0, 0.0, f1_active=False))
        thdd = (q - b_mass * w * w) / a_mass
        return m * ((k.xb_d + k.xt_d) * thdd + (k.xb_dd + k.xt_dd) * w * w)

    grid = th0 + np.linspace(0.0, math.radians(30.0), 3001)
    vals = [lam(th) for th in grid]
    i = next(i for i in range(len(vals) - 1) if vals[i] > 0.0 >= vals[i + 1])
    th_l = brentq(lam, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15)
    k = kinematics(geo, th_l)
    w = rate(th_l)
    ke = m * ((k.xb_d * w) ** 2 + (k.xt_d * w) ** 2)     # four corners, Eq. 16
    v_com = 0.5 * (k.xb_d + k.xt_d) * w
    g = d.environment.gravity
    t = quad(lambda u: 2.0 * u / rate(th0 + u * u), 0.0, math.sqrt(th_l - th0),
             epsabs=0.0, epsrel=1e-13, limit=200)[0]
    return t, ke, ke / (4.0 * m * g), v_com ** 2 / (2.0 * g)


@pytest.mark.parametrize('case', ['with', 'without'])
def test_analytic_rows_equal_the_energy_quadrature_of_eq4(rep_json, case):
    """The report's 'analytic model' row (RK4 at dt = 50 us, liftoff located in the step)
    against the time-step-free solution of the same equations. Tolerance 1e-8 relative:
    100 x the RK4 error at 50 us measured against DOP853 at rtol 1e-12 (README: 5e-11 in
    t, 9e-11 in KE); the quadratures run at 1e-13. Measured agreement: 4e-11 to 9e-11."""
    rep, _ = rep_json
    row = {r['row']: r for r in rep['rows']}['analytic model']['cases'][case]
    t, ke, s17, s_com = _eq4_reference(case)
    assert row['transition_time_s'] == pytest.approx(t, rel=1e-8)
    assert row['vertical_ke_j'] == pytest.approx(ke, rel=1e-8)
    assert row['jump_height_eq17_m'] == pytest.approx(s17, rel=1e-8)
    assert row['jump_height_com_m'] == pytest.approx(s_com, rel=1e-8)


def test_beam_rows_in_the_report(rep_json):
    """The beam model's Table 1 rows reach the report through its hook (a format mismatch
    there once turned them into a 'beam rows failed' note)."""
    rep, _ = rep_json
    assert not [n for n in rep['notes'] if n.startswith('beam')], rep['notes']
    rows = {r['row']: r for r in rep['rows']}
    for name in ('simplified FEA', 'distributed mass'):
        for case in ('without', 'with'):
            vals = rows[name]['cases'][case]
            for key in KEYS:
                assert vals[key] is not None and key in vals['paper']
    # the simplified FEA transition times: within 3 % of the paper's 6.4 and 7.4 ms
    sf = rows['simplified FEA']['cases']
    assert sf['without']['transition_time_s'] == pytest.approx(0.0064, rel=0.03)
    assert sf['with']['transition_time_s'] == pytest.approx(0.0074, rel=0.03)
    assert sf['without']['rel_diff']['transition_time_s'] == pytest.approx(
        sf['without']['transition_time_s'] / 0.0064 - 1.0)


def test_calibrated_rows_fit_one_case_and_predict_the_other(rep_losses):
    """Issue 12: each loss alone fitted on the physical 'without' (0.163 m); its row has the
    fit at 0.163 m and the 'with' prediction with its error against 0.145 m; the calibration
    list names every loss, also those that cannot reach 0.163 m alone. The lossless rows
    are the ones checked above (losses off by default)."""
    rep, _ = rep_losses
    rows = {r['row']: r for r in rep['rows']}
    cals = {(c['loss'], c['model']): c for c in rep['calibration']}
    assert set(cals) == {(loss, model) for model in ('prb', 'beam')
                         for loss in ('friction', 'parasitic_mass', 'fold_damping',
                                      'spring_mass')}
    fitted = [c for c in cals.values() if c['value'] is not None]
    assert {(c['loss'], c['model']) for c in fitted} >= {('friction', 'prb'),
                                                          ('fold_damping', 'prb'),
                                                          ('parasitic_mass', 'beam'),
                                                          ('fold_damping', 'beam')}
    for c in fitted:
        name = c['loss'] + (', beam' if c['model'] == 'beam' else '')
        row = rows[f'with losses (calibrated: {name})']['cases']
        assert row['without']['jump_height_eq17_m'] == pytest.approx(0.163, abs=1e-6)
        assert row['without']['paper']['jump_height_eq17_m'] == 0.163
        pred = row['with']['jump_height_eq17_m']
        assert row['with']['predicted_error_m'] == pytest.approx(pred - 0.145, abs=1e-12)
        assert c['plausibility'].startswith(('plausible', 'NOT plausible'))
        # a loss only takes energy: the fitted 'with' is below its lossless height
        assert pred < c['lossless_heights_m']['with']
    for c in cals.values():
        if c['value'] is None:
            assert c['plausibility'].startswith(('cannot reach', 'no continuous fit'))


FIGURES = {'fig1a_moment_rotation.png', 'fig5a_contact_force.png', 'fig8_reset.png',
           'beam_fig5b_contact_force.png', 'beam_fig6_liftoff_shapes.png'}


def test_figures_written(rep_json):
    rep, _out = rep_json
    assert {p.split('/')[-1] for p in rep['figures']} == FIGURES
    for p in rep['figures']:
        assert_figure(p)


def test_losses_add_their_figures(rep_losses):
    rep, _out = rep_losses
    names = {p.split('/')[-1] for p in rep['figures']}
    assert names == FIGURES | {'calibration_heights.png', 'calibration_ledger.png'}
    for p in rep['figures']:
        assert_figure(p)
    assert not [n for n in rep['notes'] if '--losses' in n]
    assert [n for n in rep['notes'] if n.startswith('skipped:') and '--cycle' in n]


def test_text_table(capsys, tmp_path):
    assert report.main(['--no-plots', '--out', str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("design: the paper's")
    assert 'perfect transfer' in text and 'reset (consistent' in text
    assert 'calibration (' not in text
    assert 'note: skipped: the single-loss calibrations' in text and '--losses' in text
    assert "note: skipped: the cycle engine's paper-mode snaps" in text and '--cycle' in text


def test_text_table_of_the_calibrations(rep_losses):
    from jumper_analysis.design.report_text import format_report
    text = format_report(rep_losses[0], report.CASES, report.KEYS)
    assert 'calibration (prb model), friction alone' in text
    assert 'calibration (beam model), fold_damping alone' in text


@pytest.fixture(scope='module')
def twin_with_main_flight():
    """The twin row with its main flights (what --cycle adds to it)."""
    from jumper_description.design.description import load_description
    return report.twin_row(load_description(), main_flight=True)


def test_default_twin_rows_have_no_main_flight(rep_json):
    rep, _ = rep_json
    tw = {r['row']: r for r in rep['rows']}['analytic model + gravity (the twin)']['cases']
    assert all('main_flight' not in tw[case] for case in ('without', 'with'))


def test_twin_rows_main_flight_is_the_paper_liftoff_for_the_paper_design(
        rep_json, twin_with_main_flight):
    """The paper-mode snap with gravity has one flight for the PRB: the jump's liftoff is
    the paper's (the cycle engine's event-located one, against the RK4 snap's)."""
    rep, _ = rep_json
    tw = twin_with_main_flight['cases']
    for case in ('without', 'with'):
        mf = tw[case]['main_flight']
        assert not mf['differs'] and mf['precursor_flights'] == 0 and mf['warning'] == ''
        for key in ('transition_time_s', 'vertical_ke_j'):
            assert mf[key] == pytest.approx(tw[case]['event_located'][key], rel=1e-5), key
    assert rep['paper_design'] and rep['overrides'] == []


def test_a_changed_design_is_named_and_not_compared_with_the_paper(capsys, tmp_path):
    argv = ['--no-plots', '--out', str(tmp_path), '--set',
            'corner.alpha_deg=57']
    assert report.main(argv + ['--json']) == 0
    rep = json.loads(capsys.readouterr().out)
    assert not rep['paper_design'] and rep['overrides'] == ['corner.alpha_deg=57.0']
    assert all(v['rel_diff'] is None for r in rep['rows'] for v in r['cases'].values())
    assert report.main(argv) == 0
    text = capsys.readouterr().out
    assert "differs from the paper's in: corner.alpha_deg=57.0" in text
    table = text.split('reset (')[0]
    assert '%)' not in table and 'no comparison' in table


@pytest.mark.parametrize('argv, needle', [
    (['--set', 'corner.alpha_deg=120'], 'corner.alpha_deg'),
    (['--description', '/nonexistent/x.yaml'], 'cannot read'),
    (['--set', 'leaf_spring.bending_stiffness_Nmm2=3000'], 'no S2'),
    (['--sample-rate', '-5'], 'sample-rate'),
    (['--losses', '--workers', '0'], '--workers must be >= 1'),
    (['--losses', '--scheduler', 'tcp://127.0.0.1:1'], 'cannot reach the Dask scheduler'),
    (['--scheduler', 'tcp://127.0.0.1:1'], '--scheduler: only with --losses'),
    (['--workers', '2'], '--workers: only with --losses'),
    (['--cycle', '--no-cycle'], '--cycle and --no-cycle'),
    # NiTi cold force so strong that the snap never starts: no liftoff
    (['--set', 'actuators.cold_plateau_N=400'], 'with reset actuation'),
])
def test_errors_exit_2_with_one_line(capsys, tmp_path, argv, needle):
    assert report.main(argv + ['--no-plots', '--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and 'Traceback' not in err


def test_full_cycle_plot_from_a_trajectory(tmp_path):
    from jumper_analysis.plots import figures as plots
    from jumper_description.design.description import load_description
    from jumper_sim_node.models.prb import snap as prb_snap
    traj = prb_snap.simulate_snap(load_description(), 'with', gravity=9.81,
                                  sample_rate_hz=5000.0).trajectory
    path = plots.full_cycle(tmp_path / 'cycle.png', traj)
    assert_figure(path)
