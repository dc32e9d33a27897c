"""Two cycles in one engine: the second snap is the first one again (F1 goes slack at the
tape's drop, the same liftoff), not a snap with F1 pulling through (the soak's second jump
was 390 mm against 202 mm before the engine forgot the first snap on its way back to S1)."""
from __future__ import annotations

import pytest

from jumper_actuation.laws.heater import TimeConstants
from jumper_description.design.description import load_description
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.runner import CycleRunner

FAST = {'actuators.heating_time_constant_s': 0.2, 'actuators.cooling_time_constant_s': 0.3,
        'full_cycle.structural_damping_ratio': 0.2}
D = load_description(overrides=FAST)


def _until(r, cond, limit_s=60.0):
    t_end = r.t + limit_s
    while not cond():
        assert r.t < t_end, f'condition not reached within {limit_s} s (phase {r.cycle.phase})'
        r.step(r.next_chunk_end())


def _snap_and_reset(r):
    n0 = len(r.cycle.events)
    r.command('f1', True)
    _until(r, lambda: r.cycle.phase == 'S2')
    r.command('f1', False)
    lift = r.cycle.liftoff
    names = [e['name'] for e in r.cycle.events[n0:]]
    _until(r, lambda: r.fraction('f1', r.t) < 0.05)
    for d in ('f2_left', 'f2_right'):
        r.command(d, True)
    _until(r, lambda: r.cycle.phase == 'S1')
    for d in ('f2_left', 'f2_right'):
        r.command(d, False)
    _until(r, lambda: r.fraction('f2_left', r.t) < 1e-6 and r.cycle.quasistatic)
    return names, lift


def test_the_second_snap_repeats_the_first():
    cyc = make_cycle(D, model='prb', start='s1', case='with', sample_rate_hz=5000.0,
                     quasistatic_rate_hz=200.0)
    r = CycleRunner(cyc, TimeConstants.of(D.actuation.niti))
    first, lift1 = _snap_and_reset(r)
    second, lift2 = _snap_and_reset(r)
    for names in (first, second):
        assert names.index('f1_slack') < names.index('liftoff')
    # the structure is back on the cold S1 equilibrium, so the jump is the same up to
    # the few-ppm difference of the heating onset's place on the chunk grid
    assert lift2.ke_vertical == pytest.approx(lift1.ke_vertical, rel=1e-3)
    assert lift2.t > lift1.t
