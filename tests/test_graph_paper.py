"""(1) Paper-mode snap through the node graph: /jumper/jump equals `report --json`'s
"analytic model + gravity" row (same function, same 20 kHz grid) to 0.1 %."""
from __future__ import annotations

import graph as G
import pytest

pytestmark = pytest.mark.integration

KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'peak_contact_force_n')


def test_paper_mode_snap_matches_report_row(graph, probe, tmp_path):
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    G.start_jumper(graph, desc, start='paper', case='with')
    G.wait_state(probe, seen, 'READY_S1', 20.0, graph)
    answer = probe.trigger('/jumper/snap')
    assert answer.success, answer.message
    probe.wait_for(lambda: seen['jump'], 60.0, '/jumper/jump')     # at the landing
    jump = seen['jump'][-1]
    ref = G.reference_jump(desc, 'with')
    for key in KEYS:
        assert jump[key] == pytest.approx(ref[key], rel=1e-3), key
    assert jump['model'] == 'prb'
    # the analysis received every sample of the snap
    assert jump['snap_samples_received'] == jump['snap_samples_expected']
    G.wait_state(probe, seen, 'READY_S2', 20.0, graph)
    assert seen['state'][-4:] == ['READY_S1', 'SNAPPING', 'COOLING_F1', 'READY_S2']


def _offline_paper_jump(d, model: str) -> dict:
    """The jump (snap_jump, what the analysis node computes) of the cycle engine's
    paper-mode snap run in this process to its landing (cycle_runner.run_paper_snap: the
    simulator node's engine, released at rest, the same 5 ms chunks)."""
    from jumper_analysis.metrics.jump import snap_jump
    from jumper_sim_node.cycle.runner import run_paper_snap
    res = run_paper_snap(d, model=model, case='with', sample_rate_hz=20000.0)
    assert res.completed, res.failure
    return snap_jump(res.trajectory(), g=d.environment.gravity).as_dict()


def test_beam_model_paper_mode_through_the_graph(graph, probe, tmp_path):
    """model=beam, start=paper runs the beam on the cycle engine; /jumper/jump equals
    snap_jump on the same engine's snap run offline to 0.1 %, and the report's beam row
    function (beam_snap.simulate_beam_snap, without the cycle model's regularising leaf mass and
    corner inertia) to 1 % (measured -0.2 % on the transition time, -0.5 % on the KE), the
    peak force to 2 % (measured -1.4 %: the replay's is the nodal sum of HHT's
    accelerations, the engine's the foot's multiplier)."""
    from jumper_analysis.metrics.jump import jump_metrics
    from jumper_description.design.description import load_description
    from jumper_sim_node.models.beam.snap import simulate_beam_snap
    desc = G.write_description(tmp_path / 'fast.yaml')
    d = load_description(str(desc))
    ref = _offline_paper_jump(d, 'beam')
    traj = simulate_beam_snap(d, 'with', gravity=d.environment.gravity,
                              sample_rate_hz=20000.0).trajectory
    table = jump_metrics(traj, g=d.environment.gravity).as_dict()
    seen = G.watch(probe)
    G.start_jumper(graph, desc, start='paper', case='with', model='beam')
    G.wait_state(probe, seen, 'READY_S1', 30.0, graph)
    answer = probe.trigger('/jumper/snap')
    assert answer.success, answer.message
    probe.wait_for(lambda: seen['jump'], 300.0, '/jumper/jump')    # at the landing
    jump = seen['jump'][-1]
    assert jump['release_time_s'] + ref['transition_time_s'] == pytest.approx(
        jump['liftoff_time_s'], abs=1e-9)
    for key in KEYS:
        assert jump[key] == pytest.approx(ref[key], rel=1e-3), key
        assert jump[key] == pytest.approx(
            table[key], rel=2e-2 if key == 'peak_contact_force_n' else 1e-2), key
    assert jump['model'] == 'beam'
    assert jump['snap_samples_received'] == jump['snap_samples_expected']
