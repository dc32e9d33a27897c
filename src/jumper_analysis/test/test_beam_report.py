"""Beam rows for the report: jump_metrics on the beam Trajectory, paper values beside them."""
from __future__ import annotations

import pytest

from jumper_analysis import beam_report
from jumper_analysis.jump_metrics import jump_metrics
from jumper_description import load_description
from jumper_sim_node.beam import simulate_beam_snap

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
        assert KEYS <= set(r)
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


def test_rows_are_jump_metrics_of_the_simulation(rows):
    j = jump_metrics(simulate_beam_snap(D, 'with').trajectory)
    r = rows[1]
    assert r['vertical_ke_j'] == pytest.approx(j.vertical_ke_j, rel=1e-12)
    assert r['transition_time_s'] == pytest.approx(j.transition_time_s, rel=1e-12)


def test_figures_are_written(tmp_path, rows):
    paths = beam_report.figures(D, tmp_path)
    assert len(paths) == 2
    for p in paths:
        assert p.suffix == '.png' and p.stat().st_size > 10_000
