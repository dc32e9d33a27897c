"""(1) Paper-mode snap through the node graph: /jumper/jump equals `report --json`'s
"analytic model + gravity" row (same function, same 20 kHz grid) to 0.1 %."""
from __future__ import annotations

import pytest

import graph as G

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
    probe.wait_for(lambda: seen['jump'], 20.0, '/jumper/jump')
    jump = seen['jump'][-1]
    ref = G.reference_jump(desc, 'with')
    for key in KEYS:
        assert jump[key] == pytest.approx(ref[key], rel=1e-3), key
    assert jump['model'] == 'prb'
    # the analysis received every sample of the snap
    assert jump['snap_samples_received'] == jump['snap_samples_expected']
    G.wait_state(probe, seen, 'READY_S2', 20.0, graph)
    assert seen['state'][-4:] == ['READY_S1', 'SNAPPING', 'COOLING_F1', 'READY_S2']


def test_beam_model_paper_mode_through_the_graph(graph, probe, tmp_path):
    """model=beam replays the beam snap; /jumper/jump equals jump_metrics on the same
    trajectory (the beam rows' function) to 0.1 %."""
    from jumper_analysis.jump_metrics import jump_metrics
    from jumper_description.description import load_description
    from jumper_sim_node.beam import simulate_beam_snap
    desc = G.write_description(tmp_path / 'fast.yaml')
    d = load_description(str(desc))
    # no guard: a beam model that fails on this design is a failure of our code
    traj = simulate_beam_snap(d, 'with', gravity=d.environment.gravity,
                              sample_rate_hz=20000.0).trajectory
    ref = jump_metrics(traj, g=d.environment.gravity).as_dict()
    seen = G.watch(probe)
    G.start_jumper(graph, desc, start='paper', case='with', model='beam')
    G.wait_state(probe, seen, 'READY_S1', 30.0, graph)
    answer = probe.trigger('/jumper/snap')
    assert answer.success, answer.message
    probe.wait_for(lambda: seen['jump'], 20.0, '/jumper/jump')
    jump = seen['jump'][-1]
    for key in KEYS:
        assert jump[key] == pytest.approx(ref[key], rel=1e-3), key
    assert jump['model'] == 'beam'
    assert jump['snap_samples_received'] == jump['snap_samples_expected']
