"""The beam model's answers against the figures its code gave before the compiled core of
issue 23 (data/beam_answers.json, written by this module's ``main`` from main's code at
commit 7210ab4, the numpy core): a faster core must give the same answers, not the same bits.

* Table 1's beam rows (paper-mode snap, g = 0, both mass models, both cases; the reading of
  jumper_analysis.design.beam_report.rows): the transition time and the vertical kinetic
  energy to 0.1 %.
* The beam's whole cycle of the default design ('with', gravity, run_full_cycle), run once
  for the module: the phases through LANDED, the jump and the snap's precursor hops to
  0.1 % (their count exactly); the ledger closing to 1e-6 of the S1 strain energy, as
  before. Two figures are ill-conditioned, and get the spread that any tiny change of the
  arithmetic gives them in the code these figures came from (HHT's Newton tolerance 1e-10
  -> 1.1e-10): the landing's impact loss (0.13 %: the leaf's regularising mass snaps
  through in flight, docs/models.md "Cost of the beam core"), and the later phases (S2
  1.6 %, RESETTING and the final S1 0.5 %: the landing bounces into hops whose last
  touchdown, and so the settling into S2, moves). The count of those later hops is not an
  answer (47 there, 42 under that change of tolerance) and is not asserted.
* The whole cycle of the node-graph tests' fast design (tests/graph.py FAST_CYCLE, damped
  settling): every phase to 0.1 %, the jump, the ledger.

The circular-leaf beam against the PRB cycle (0.5 %) is test_beam_cycle's, unchanged.

``python src/jumper_sim_node/test/test_beam_answers.py`` rewrites the file with the current
code (a deliberate change of the answers; say so in its commit)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from jumper_analysis.metrics.jump import jump_metrics
from jumper_description import load_description
from jumper_sim_node.cycle.runner import run_full_cycle
from jumper_sim_node.models.beam.snap import simulate_beam_snap

FILE = Path(__file__).parent / 'data' / 'beam_answers.json'
REL = 1e-3
#: the spreads under HHT's Newton tolerance 1e-10 -> 1.1e-10 (measured 0.13 %, 1.6 %)
IMPACT_SPREAD = 3e-3
LATER_SPREAD = 3e-2
FAST_CYCLE = {'actuators.heating_time_constant_s': 0.2,
              'actuators.cooling_time_constant_s': 0.3,
              'full_cycle.structural_damping_ratio': 0.2}
JUMP_KEYS = ('snap_onset_time', 'liftoff_time', 'transition_time', 'ke_vertical', 'v_com',
             'touchdown_time', 'flight_time', 'com_rise', 'buckled_time', 'theta_liftoff',
             'precursor_air_time_s', 'precursor_largest_rise_m')
SNAPS = [(m, c) for m in ('simplified', 'distributed') for c in ('without', 'with')]


def _snap_figures(mass_model: str, case: str) -> dict:
    """Table 1's reading of a paper-mode snap (jumper_analysis.design.beam_report.rows)."""
    d = load_description()
    r = simulate_beam_snap(d, case, mass_model=mass_model)
    j = jump_metrics(r.trajectory, model=f'beam-{mass_model}', case=case,
                     g=d.environment.gravity)
    return {'transition_time_s': j.transition_time_s, 'vertical_ke_j': j.vertical_ke_j,
            'liftoff_time': r.liftoff_time, 'reaction_liftoff_time': r.reaction_liftoff_time}


def _cycle_figures(design: str) -> dict:
    d = load_description(overrides=FAST_CYCLE if design == 'fast' else None)
    r = run_full_cycle(d, model='beam', case='with')
    return {'completed': r.completed, 'phases': [[p, t] for p, t in r.phases],
            'jump': {k: float(r.jump[k]) for k in JUMP_KEYS + ('impact_loss',)},
            'precursor_flights': int(r.jump['precursor_flights']),
            'later_flights': int(r.jump['later_flights']),
            'events': {n: sum(e['name'] == n for e in r.events)
                       for n in sorted({e['name'] for e in r.events})},
            'relative_residual': float(r.ledger['relative_residual'])}


def main():
    data = {'snap': {f'{m}/{c}': _snap_figures(m, c) for m, c in SNAPS},
            'cycle': {k: _cycle_figures(k) for k in ('default', 'fast')}}
    FILE.write_text(json.dumps(data, indent=1) + '\n')


@pytest.fixture(scope='module')
def stored():
    return json.loads(FILE.read_text())


@pytest.mark.parametrize('mass_model,case', SNAPS)
def test_table1_beam_rows_hold_the_stored_figures(stored, mass_model, case):
    ref = stored['snap'][f'{mass_model}/{case}']
    got = _snap_figures(mass_model, case)
    for k, v in ref.items():
        assert got[k] == pytest.approx(v, rel=REL), k


@pytest.fixture(scope='module')
def default_cycle():
    return _cycle_figures('default')


@pytest.fixture(scope='module')
def fast_cycle():
    return _cycle_figures('fast')


def _phases_hold(got, ref, rel_after_landing):
    assert got['completed'] and ref['completed']
    assert [p for p, _ in got['phases']] == [p for p, _ in ref['phases']]
    landed = [p for p, _ in ref['phases']].index('LANDED')
    for i, ((p, t), (_, t_ref)) in enumerate(zip(got['phases'], ref['phases'])):
        rel = REL if i <= landed else rel_after_landing
        assert t == pytest.approx(t_ref, rel=rel, abs=1e-12), (p, t, t_ref)


def _jump_holds(got, ref, impact_rel):
    for k in JUMP_KEYS:
        assert got['jump'][k] == pytest.approx(ref['jump'][k], rel=REL), k
    assert got['jump']['impact_loss'] == pytest.approx(ref['jump']['impact_loss'],
                                                       rel=impact_rel)
    assert got['precursor_flights'] == ref['precursor_flights']


@pytest.mark.slow
def test_default_beam_cycle_holds_the_stored_phases(stored, default_cycle):
    _phases_hold(default_cycle, stored['cycle']['default'], LATER_SPREAD)


@pytest.mark.slow
def test_default_beam_cycle_holds_the_stored_jump_and_hops(stored, default_cycle):
    _jump_holds(default_cycle, stored['cycle']['default'], IMPACT_SPREAD)


@pytest.mark.slow
def test_default_beam_cycle_ledger_closes_as_before(stored, default_cycle):
    assert abs(default_cycle['relative_residual']) <= 1e-6
    assert abs(stored['cycle']['default']['relative_residual']) <= 1e-6


@pytest.mark.slow
def test_fast_design_beam_cycle_holds_every_stored_phase_jump_and_ledger(stored, fast_cycle):
    ref = stored['cycle']['fast']
    _phases_hold(fast_cycle, ref, REL)
    _jump_holds(fast_cycle, ref, REL)
    assert abs(fast_cycle['relative_residual']) <= 1e-6


if __name__ == '__main__':
    main()
