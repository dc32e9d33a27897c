"""The deterministic coupling (issue 10): the live graph's /jumper/jump equals
``cycle_runner.run_full_cycle``'s for the same design and the same command time, to 1e-6
relative on every key (transition_time_s included), at realtime_factor 0 and 1, over
repeated runs, and with 4 busy CPU processes beside the graph (docs/coupling.md). Every
run of the module starts a fresh graph; their heights must agree with each other too.

The reference is the analysis function (snap_jump, what the analysis node computes online)
on run_full_cycle's trajectory with the snap requested at the sim time the graph's F1
heater switched on (the sequencer's stamped /jumper/f1/command)."""
from __future__ import annotations

import math

import graph as G
import pytest

pytestmark = pytest.mark.integration

NUMERIC = ('liftoff_time_s', 'transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m',
           'jump_height_com_m', 'peak_contact_force_n', 'release_time_s')
RATE = 20000.0
_REFERENCES: dict = {}


def reference_jump(desc_file, t_heat: float) -> dict:
    """snap_jump of run_full_cycle(heat_f1_at=t_heat), stopped once landed."""
    key = (str(desc_file), t_heat)
    if key not in _REFERENCES:
        from jumper_analysis.metrics.jump import snap_jump
        from jumper_description.design.description import load_description
        from jumper_sim_node.cycle.runner import run_full_cycle
        desc = load_description(str(desc_file))
        res = run_full_cycle(desc, heat_f1_at=t_heat, sample_rate_hz=RATE,
                             stop_at_phase='LANDED')
        jm = snap_jump(res.trajectory(), g=desc.environment.gravity)
        assert jm is not None, 'run_full_cycle did not jump'
        out = jm.as_dict()
        out['release_time_s'] = res.jump['snap_onset_time']
        _REFERENCES[key] = out
    return _REFERENCES[key]


def heat_on_time(commands) -> float | None:
    """Sim time of the sequencer's first F1 'heating on' command (the time it takes effect,
    which the driver stamps its state with), on the sample grid. The command topic keeps
    every message (depth 10); the driver's latched state keeps only the latest, so a probe
    on a loaded machine may see 'on' replaced by 'off' before it was delivered."""
    for values in commands:
        if values.get('heating') == 'on':
            return round(float(values['t_s']) * RATE) / RATE
    return None


def snap_once(graph, probe, desc_file, rtf: float) -> tuple:
    """Start the graph, snap, wait for /jumper/jump: (jump, F1 heat time, states)."""
    from diagnostic_msgs.msg import DiagnosticStatus
    seen = G.watch(probe)
    f1 = probe.collect('/jumper/f1/command', DiagnosticStatus, 10,
                       lambda m: {kv.key: kv.value for kv in m.values})
    G.start_jumper(graph, desc_file, start='s1', case='with', realtime_factor=rtf)
    G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
    ans = probe.trigger('/jumper/snap', timeout=30.0)
    assert ans.success, ans.message
    probe.wait_for(lambda: seen['jump'], 120.0, '/jumper/jump')
    probe.wait_for(lambda: heat_on_time(f1) is not None, 30.0, 'F1 heating command')
    t_heat = heat_on_time(f1)
    assert 'FAULT' not in seen['state'], seen['status']
    return seen['jump'][-1], t_heat


def assert_same_jump(jump: dict, ref: dict):
    for k in NUMERIC:
        assert math.isclose(jump[k], ref[k], rel_tol=1e-6), (k, jump[k], ref[k])
    assert jump['model'] == ref['model'] and jump['case'] == ref['case']
    assert jump['snap_samples_received'] == jump['snap_samples_expected']


@pytest.fixture
def design(tmp_path):
    return G.write_description(tmp_path / 'fast.yaml')


_HEIGHTS: list = []          # Eq. 17 heights of every run of this module (repeated runs)


@pytest.mark.parametrize('rtf', [0.0, 1.0])
def test_graph_jump_equals_run_full_cycle(ros_env, tmp_path, design, rtf):
    with G.Graph(tmp_path / 'run') as graph, G.Probe('probe') as probe:
        jump, t_heat = snap_once(graph, probe, design, rtf)
    assert_same_jump(jump, reference_jump(design, t_heat))
    _HEIGHTS.append(jump['jump_height_eq17_m'])
    assert max(_HEIGHTS) - min(_HEIGHTS) < 1e-6 * _HEIGHTS[0]      # the same in every run


def test_graph_jump_under_cpu_load_equals_run_full_cycle(ros_env, tmp_path, design,
                                                         cpu_hogs):
    assert all(p.poll() is None for p in cpu_hogs)
    with G.Graph(tmp_path / 'hog') as graph, G.Probe('probe_hog') as probe:
        jump, t_heat = snap_once(graph, probe, design, 0.0)
    assert all(p.poll() is None for p in cpu_hogs)       # the load lasted the whole run
    assert_same_jump(jump, reference_jump(design, t_heat))
    _HEIGHTS.append(jump['jump_height_eq17_m'])
    assert max(_HEIGHTS) - min(_HEIGHTS) < 1e-6 * _HEIGHTS[0]
