"""Beam rows for the report: jump_metrics on the beam Trajectory, paper values beside them."""
from __future__ import annotations

import pytest
from figure_check import assert_figure

from jumper_analysis.design import beam_report
from jumper_description import load_description
from jumper_sim_node.models.beam.snap import simulate_beam_snap

D = load_description()


KEYS = {'name', 'case', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'transition_time_s', 'paper_vertical_ke_j', 'paper_jump_height_m',
        'paper_transition_time_s', 'paper_simplified_fea', 'paper_full_fea'}


@pytest.fixture(scope='module')
def rows():
    return beam_report.rows(D)


def test_rows_cover_both_models_and_cases(rows):
    assert [(r['name'], r['case']) for r in rows] == [
        ('simplified FEA', 'without'), ('simplified FEA', 'with'),
        ('distributed mass', 'without'), ('distributed mass', 'with')]
    for r in rows:
        assert set(r) >= KEYS
        assert r['vertical_ke_j'] / (D.masses.total * 9.81) == pytest.approx(
            r['jump_height_eq17_m'], rel=1e-12)
        assert r['jump_height_com_m'] < r['jump_height_eq17_m']
    by = {(r['name'], r['case']): r for r in rows}
    # the paper's simplified-FEA transition times within 3 %
    assert by[('simplified FEA', 'without')]['transition_time_s'] == pytest.approx(6.4e-3, rel=0.03)
    assert by[('simplified FEA', 'with')]['transition_time_s'] == pytest.approx(7.4e-3, rel=0.03)
    assert by[('simplified FEA', 'with')]['paper_jump_height_m'] == 0.107
    assert by[('distributed mass', 'without')]['paper_row'] == 'full FEA'
    # reset actuation costs energy and time in both models
    for name in ('simplified FEA', 'distributed mass'):
        assert by[(name, 'with')]['vertical_ke_j'] < by[(name, 'without')]['vertical_ke_j']
        assert by[(name, 'with')]['transition_time_s'] > by[(name, 'without')]['transition_time_s']


@pytest.mark.parametrize('index', range(4))
def test_rows_agree_with_the_beam_integrators_own_liftoff(rows, index):
    """Independent of jump_metrics (which finds liftoff as the zero of the momentum-balance
    force on the sampled trajectory): the beam integrator locates liftoff as the zero of
    the foot's Lagrange multiplier (the constraint force itself). Both are the same
    physical instant, so they agree within the two integrator steps around liftoff (measured
    2.4-4.2 us for steps of 24-64 us). The vertical KE of the lumped-mass rows lies between
    Eq. 16 computed from the corner velocities, m (v_b^2 + v_t^2), at the two samples that
    bracket the liftoff (the row interpolates within that step), not from the
    trajectory's ke_vertical series."""
    import numpy as np
    r = rows[index]
    mass_model = r['model'].split('-', 1)[1]
    res = simulate_beam_snap(D, r['case'], mass_model=mass_model)
    t = np.asarray(res.trajectory.t) - res.trajectory.release_time
    t_lift = r['transition_time_s']
    i = int(np.searchsorted(t, t_lift))
    step = max(t[min(i + 1, len(t) - 1)] - t[i - 1], 1e-12)
    assert abs(t_lift - res.reaction_liftoff_time) <= step, (t_lift, res, step)
    assert r['steps'] == res.steps
    if mass_model == 'simplified':
        tr = res.trajectory
        ke = tr.corner_mass * (np.asarray(tr.v_bottom) ** 2 + np.asarray(tr.v_top) ** 2)
        j = int(np.searchsorted(t, t_lift, 'right'))     # samples j-1, j bracket liftoff
        lo, hi = sorted((ke[j - 1], ke[j]))
        assert t[j - 1] <= t_lift <= t[j]
        assert lo * (1 - 1e-12) <= r['vertical_ke_j'] <= hi * (1 + 1e-12), (lo, hi, r)


def test_figures_are_written(tmp_path, rows):
    paths = beam_report.figures(D, tmp_path)
    assert len(paths) == 2
    for p in paths:
        assert p.suffix == '.png'
        assert_figure(p)
