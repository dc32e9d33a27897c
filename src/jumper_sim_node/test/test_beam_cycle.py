"""The beam model on the cycle engine, driven by niti.advance_fraction: S1 -> F1 heat ->
snap -> flight -> landing and hops -> S2 (the dynamic part of the cycle).

A design with fast actuators and the settling damping of the node-graph tests (FAST: the
snap at 0.23 s, S2 at 1.4 s) keeps the run lean. With the leaf held circular the beam is the
PRB model (test_beam_model holds their equations, equilibria, energies and damping equal),
so the two must agree (tolerances in the test). The ledger of the beam run closes to 1e-6 of
the S1 strain energy: HHT's numerical dissipation is booked with the damping (beam_model)
and bounded in test_beam_model. The whole cycle, reset included, is bench/bench_beam.py's.
"""
from __future__ import annotations

import math

import pytest

from jumper_actuation import niti
from jumper_description import load_description
from jumper_sim_node.beam_model import BeamModel
from jumper_sim_node.cycle_engine import CycleEngine
from jumper_sim_node.prb_model import PrbModel

FAST = load_description(overrides={'actuators.heating_time_constant_s': 0.2,
                                   'actuators.cooling_time_constant_s': 0.3,
                                   'full_cycle.structural_damping_ratio': 0.2})


def drive_cycle(eng, d, heat_f1_at=0.1, dyn=5e-3, qs_max=0.25, max_step=2e-3, t_max=30.0,
                until=None):
    """The built-in schedule (fractions held at each chunk's midpoint by the exact law):
    heat F1 from heat_f1_at until S2, cool it; heat F2 once xi1 < 0.05 until back in S1,
    cool it to xi2 < 0.01 with the structure quasistatic. Chunks: dyn in the dynamic
    phases, while quasistatic as long as a fraction moves by <= max_step. ``until``: stop
    when the engine enters that phase."""
    sp = d.actuation.niti
    rate, nq = eng.sample_rate_hz, eng.quasistatic_ratio
    xi, heat = [0.0, 0.0], [False, False]
    stage, j = 'wait', 0
    while eng.phase != until:
        t = j / rate
        if stage == 'wait' and t >= heat_f1_at - 1e-12:
            heat[0], stage = True, 'snap'
        elif stage == 'snap' and eng.phase == 'S2':
            heat[0], stage = False, 'cool f1'
        elif stage == 'cool f1' and xi[0] < 0.05:
            heat[1], stage = True, 'reset'
        elif stage == 'reset' and eng.phase == 'S1':
            heat[1], stage = False, 'cool f2'
        elif stage == 'cool f2' and xi[1] < 0.01 and eng.quasistatic:
            return
        assert t <= t_max, f'cycle unfinished at {t_max} s ({stage}, {eng.phase})'
        n = int(round(dyn * rate))
        if eng.quasistatic:
            r = max(abs(niti.fraction_rate(x, h, sp)) for x, h in zip(xi, heat))
            n = int(round(qs_max * rate))
            if r > 0.0:
                n = min(n, max(1, math.floor(max_step / r * rate / nq)) * nq)
        if stage == 'wait':
            n = min(n, max(1, math.ceil(heat_f1_at * rate - 1e-6) - j))
        dt = n / rate
        eng.advance((j + n) / rate, *(niti.advance_fraction(x, h, 0.5 * dt, sp)
                                      for x, h in zip(xi, heat)))
        xi = [niti.advance_fraction(x, h, dt, sp) for x, h in zip(xi, heat)]
        j += n


@pytest.mark.slow
def test_circular_beam_cycle_to_s2_equals_the_prb_cycle_and_its_ledger_closes():
    """S1 -> F1 heat -> snap -> flight -> landing and hops -> S2 (the dynamic part of the
    cycle; the reset's reverse snap is the same machinery, run in bench/bench_beam.py).
    Snap onset, liftoff, touchdown (LANDED) and the jump to 0.5 %; the settling into S2
    (calm for 0.1 s after the last hop, a threshold crossing of a decaying vibration) to
    3 % (measured 1.5 % later for the beam: the damping acts through corner rotation
    rates that the beam differentiates numerically); the ledger to 1e-6."""
    runs = {}
    for name, model in (('beam', BeamModel(FAST, 'with', circular=True)),
                        ('prb', PrbModel(FAST, 'with'))):
        eng = CycleEngine(model, FAST, start='s1')
        drive_cycle(eng, FAST, until='S2')
        runs[name] = eng
    b, p = runs['beam'], runs['prb']
    assert [ph for ph, _ in b.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2']
    assert [ph for ph, _ in p.phase_log] == ['S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2']
    for (ph, tb), (_, tp) in zip(b.phase_log[1:4], p.phase_log[1:4]):
        assert tb == pytest.approx(tp, rel=5e-3), ph
    assert b.phase_log[4][1] == pytest.approx(p.phase_log[4][1], rel=3e-2)
    assert b.liftoff.t - b.snap_onset_time == pytest.approx(p.liftoff.t - p.snap_onset_time,
                                                            rel=5e-3)
    assert b.liftoff.ke_vertical == pytest.approx(p.liftoff.ke_vertical, rel=5e-3)
    assert b.liftoff.v_com == pytest.approx(p.liftoff.v_com, rel=5e-3)
    assert b.touchdown.t - b.liftoff.t == pytest.approx(p.touchdown.t - p.liftoff.t, rel=5e-3)
    assert b.ledger['relative_residual'] <= 1e-6
