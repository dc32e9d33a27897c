"""The beam model on the cycle engine under run_full_cycle's schedule (the real Sequencer):
S1 -> F1 heat -> snap -> flight -> landing and hops -> S2 (the dynamic part of the cycle).

A design with fast actuators and the settling damping of the node-graph tests (FAST: the
snap at 0.23 s, S2 at 1.4 s) keeps the run lean. With the leaf held circular the beam is the
PRB model (test_beam_model holds their equations, equilibria, energies and damping equal),
so the two must agree (tolerances in the test). The ledger of the beam run closes to 1e-6 of
the S1 strain energy: HHT's numerical dissipation is booked with the damping (beam.model)
and bounded in test_beam_model. The whole cycle, reset included, is bench/bench_beam.py's.
"""
from __future__ import annotations

import pytest

from jumper_description import load_description
from jumper_sim_node.cycle.engine import CycleEngine
from jumper_sim_node.cycle.runner import run_full_cycle
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.prb.model import PrbModel

FAST = load_description(overrides={'actuators.heating_time_constant_s': 0.2,
                                   'actuators.cooling_time_constant_s': 0.3,
                                   'full_cycle.structural_damping_ratio': 0.2})


@pytest.mark.slow
def test_circular_beam_cycle_to_s2_equals_the_prb_cycle_and_its_ledger_closes():
    """S1 -> F1 heat -> snap -> flight -> landing and hops -> S2 (the dynamic part of the
    cycle; the reset's reverse snap is the same machinery, run in bench/bench_beam.py).
    Every phase time (S2 included), the jump and the landing's hop to 0.5 %; the ledger to
    1e-6. The beam runs at HHT tolerance 1e-7: the settling into S2 (calm for 0.1 s after
    the last touchdown) comes after a 0.44 s hop that the landing bounces into, and HHT's
    error at that impact moves the hop's touchdown and so S2. Measured against the PRB's S2
    (1.4226 s): +0.70 % at the default tolerance 1e-6, +0.39 % at 3e-7, +0.22 % at 1e-7
    (converging; the element count makes no difference to a circular leaf)."""
    runs = {}
    for name, model in (('beam', BeamModel(FAST, 'with', circular=True, tol=1e-7)),
                        ('prb', PrbModel(FAST, 'with'))):
        eng = CycleEngine(model, FAST, start='s1')
        r = run_full_cycle(FAST, cycle=eng, stop_at_phase='S2')
        assert r.failure is None, r.failure
        runs[name] = eng
    b, p = runs['beam'], runs['prb']
    assert [ph for ph, _ in b.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2']
    assert [ph for ph, _ in p.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2']
    for (ph, tb), (_, tp) in zip(b.phase_log[1:], p.phase_log[1:]):
        assert tb == pytest.approx(tp, rel=5e-3), ph
    hops = [[e['t'] for e in eng.events if e['name'] in ('hop', 'touchdown')][:4]
            for eng in (b, p)]
    assert len(hops[0]) == len(hops[1]) == 4, hops       # landing, hop, touchdown, hop
    hop_b, hop_p = hops[0][2] - hops[0][1], hops[1][2] - hops[1][1]
    assert hop_b == pytest.approx(hop_p, rel=5e-3), hops  # the 0.44 s hop after landing
    assert b.liftoff.t - b.snap_onset_time == pytest.approx(p.liftoff.t - p.snap_onset_time,
                                                            rel=5e-3)
    assert b.liftoff.ke_vertical == pytest.approx(p.liftoff.ke_vertical, rel=5e-3)
    assert b.liftoff.v_com == pytest.approx(p.liftoff.v_com, rel=5e-3)
    assert b.touchdown.t - b.liftoff.t == pytest.approx(p.touchdown.t - p.liftoff.t, rel=5e-3)
    assert b.ledger['relative_residual'] <= 1e-6


@pytest.mark.slow
def test_free_leaf_default_design_runs_the_whole_cycle():
    """The real beam (free leaf, default design, 'with', gravity): S1 -> snap -> flight ->
    landing -> S2 -> reset -> S1 under the real Sequencer (about 45 s wall). Its top tape
    unlocks first: the snap starts there ('first_unlock'), before theta's (the trailing
    corner's) own unlock. The feet leave the ground three times before the jump (the
    flights of jumper_sim_node.cycle.flights, all physical, docs/models.md "The jump"): a
    sub-micrometre hop at 0.18 ms and a 0.78 ms hop before the tapes are buckled, and,
    after the buckling, a 0.21 ms flight of the feet (the bottom corners swing the foot
    tips back onto the ground while the centre of mass still rises: AIRBORNE -> SNAPPING),
    after which the ground pushes for 0.76 ms more; the jump is the flight that follows,
    8.209 ms after the onset (measured 2026-12-23), and F1 stays slack from the buckling to
    its landing. The flight lasts 0.446 s, the reset rings down with S1's damping (back in
    S1 at 13.96 s), and the ledger closes to 1e-6 of the S1 strain energy."""
    d = load_description()
    eng = CycleEngine(BeamModel(d, 'with'), d, start='s1', sample_rate_hz=2000.0)
    r = run_full_cycle(d, cycle=eng)
    assert r.completed, r.failure
    assert [ph for ph, _ in eng.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE', 'SNAPPING',
                                               'AIRBORNE', 'LANDED', 'S2', 'RESETTING', 'S1']
    names = [(e['name'], e['phase']) for e in eng.events]
    onset = names.index(('snap_onset', 'SNAPPING'))
    unlock = next(i for i, (n, ph) in enumerate(names) if n == 'tape_unlock')
    assert onset < unlock and names[unlock][1] == 'SNAPPING'
    j = r.jump
    assert j['transition_time'] == pytest.approx(8.209e-3, rel=1e-3)
    assert j['ke_vertical'] == pytest.approx(0.18472, rel=1e-3)
    assert j['precursor_flights'] == 3
    assert eng.liftoff.t == eng.phase_log[4][1]          # the last AIRBORNE is the jump's
    slack = names.index(('f1_slack', 'SNAPPING'))
    taut = next(i for i, n in enumerate(names) if n[0] == 'f1_taut')
    landing = names.index(('touchdown', 'LANDED'))
    assert slack < names.index(('liftoff', 'AIRBORNE')) < landing == taut - 1
    assert j['flight_time'] == pytest.approx(0.4461, rel=1e-3)
    assert j['com_rise'] == pytest.approx(j['com_ballistic_height'], rel=1e-4)
    assert eng.phase_log[-1][1] == pytest.approx(13.956, rel=1e-3)
    assert eng.ledger['relative_residual'] <= 1e-6
