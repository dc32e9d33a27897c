"""The beam model through the built node graph (start s1): the three SMA drivers, the
sequencer and the analysis node drive `sim_node -p model:=beam -p start:=s1` through the
whole cycle, S1 -> F1 heat -> snap -> flight -> landing and hops -> S2 -> F2 reset -> S1,
on the cycle engine (the one backend path of both models).

One test on the fast-cycle design (graph.FAST_CYCLE: short thermal time constants, strong
settling damping) to keep its cost low; the beam's full cycle is slower than real time on a
loaded 2-core machine, so the waits are generous (conditions, not timings)."""
from __future__ import annotations

import pytest

import graph as G

pytestmark = pytest.mark.integration

def test_beam_model_runs_the_whole_cycle_through_the_graph(graph, probe, tmp_path):
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    # the simulator's liveness at 30 s: one chunk of the beam's hardest phases (the landing's
    # hops) can take seconds of wall time on the loaded machine; this test is about the cycle
    G.start_jumper(graph, desc, start='s1', case='with', model='beam',
                   sequencer_extra={'sim_timeout_s': 30.0})
    G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
    jump = G.full_cycle(probe, seen, graph, 400.0)
    assert jump['model'] == 'beam' and jump['case'] == 'with'
    assert 0.0 < jump['transition_time_s'] < 0.05
    assert jump['vertical_ke_j'] > 0.0
