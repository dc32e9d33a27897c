"""(5) Out-of-range parameters are refused: at start-up with one line and exit code 2
(``-p`` and ``--params-file``), at run time by set_parameters with successful=false and a
reason (and the value is kept)."""
from __future__ import annotations

import subprocess

import graph as G
import pytest

pytestmark = pytest.mark.integration

BAD_STARTUP = [
    ('sim', ['-p', 'realtime_factor:=-1.0'], 'realtime_factor'),
    ('sim', ['-p', 'publish_rate_hz:=5000.0'], 'publish_rate_hz'),
    ('sim', ['-p', 'model:=fem'], 'model'),
    ('sim', ['-p', 'start:=s3'], 'start'),
    ('f1', ['-p', 'initial_fraction:=1.5'], 'initial_fraction'),
    ('sequencer', ['-p', 'cool_fraction:=2.0'], 'cool_fraction'),
    ('analysis', ['-p', 'force_rate_hz:=0.0'], 'force_rate_hz'),
    ('analysis', ['-p', 'description_file:=/nonexistent/x.yaml'], 'description_file'),
]


def _run(key, extra, ros_env, timeout=30):
    pkg, exe, base = G.NODES[key]
    argv = [str(G.executable(pkg, exe)), '--ros-args', *base, *extra]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize('key,extra,word', BAD_STARTUP)
def test_startup_refusal_one_line_exit_2(ros_env, key, extra, word):
    proc = _run(key, extra, ros_env)
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and word in lines[0] and 'Traceback' not in proc.stderr, \
        proc.stderr


def test_params_file_refusal(ros_env, tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('/**:\n  ros__parameters:\n    heartbeat_rate_hz: 0.0\n')
    proc = _run('f1', ['--params-file', str(path)], ros_env)
    assert proc.returncode == 2 and 'heartbeat_rate_hz' in proc.stderr, proc.stderr


def test_params_file_accepted_and_runtime_refusal(graph, probe, tmp_path):
    path = tmp_path / 'ok.yaml'
    path.write_text('/**:\n  ros__parameters:\n    cool_fraction: 0.1\n'
                    '    snap_timeout_s: 5.0\n')
    graph.start('sequencer', params_file=path)
    from rcl_interfaces.srv import GetParameters
    req = GetParameters.Request(names=['cool_fraction', 'snap_timeout_s'])
    res = probe.call(GetParameters, '/jumper/sequencer/get_parameters', req, timeout=10.0)
    assert [v.double_value for v in res.values] == [0.1, 5.0]
    results = probe.set_parameters('/jumper/sequencer', {'cool_fraction': 1.5})
    assert not results[0].successful and results[0].reason
    results = probe.set_parameters('/jumper/sequencer', {'mode': 'fast'})
    assert not results[0].successful and 'mode' in results[0].reason
    res = probe.call(GetParameters, '/jumper/sequencer/get_parameters', req, timeout=10.0)
    assert res.values[0].double_value == 0.1          # refused change kept nothing
    results = probe.set_parameters('/jumper/sequencer', {'cool_fraction': 0.2})
    assert results[0].successful


#: Run-time set_parameters cases per node: (name, value, accepted, word in the reason).
#: Integer literals for float parameters are accepted (ROS users write `realtime_factor:=0`).
RUNTIME = {
    '/jumper/sim': [
        ('realtime_factor', -1.0, False, 'realtime_factor'),
        ('realtime_factor', 2000.0, False, 'realtime_factor'),
        ('realtime_factor', 'fast', False, 'DOUBLE'),
        ('model', 'beam', False, 'read-only'),
        ('publish_rate_hz', 40000.0, False, 'read-only'),
        ('marker_rate_hz', -5.0, False, 'marker_rate_hz'),
        ('realtime_factor', 2, True, ''),
        ('marker_rate_hz', 5.0, True, ''),
        ('extension_rate_hz', 0.0, False, 'extension_rate_hz'),
        ('extension_rate_hz', 250, True, ''),
    ],
    '/jumper/f1': [
        ('heartbeat_rate_hz', 0.0, False, 'heartbeat_rate_hz'),
        ('initial_fraction', 1.5, False, 'initial_fraction'),
        ('publish_rate_hz', 1e5, False, 'publish_rate_hz'),
        ('description_file', 'x.yaml', False, 'read-only'),
        ('publish_rate_hz', 200, True, ''),
    ],
    '/jumper/analysis': [
        ('force_rate_hz', 0.0, False, 'force_rate_hz'),
        ('force_rate_hz', True, False, 'DOUBLE'),
        ('buffer_samples', 5000, False, 'read-only'),
        ('force_rate_hz', 1000, True, ''),
    ],
}


def _get(probe, node, names):
    from rcl_interfaces.srv import GetParameters
    # resent after 2 s: a loaded machine can match the service's response writer after
    # the request arrived, and the response is dropped (Session.call); a get is idempotent
    res = probe.call(GetParameters, f'{node}/get_parameters',
                     GetParameters.Request(names=list(names)), timeout=20.0, resend_after=2.0)
    return dict(zip(names, res.values))


def _plain(value_msg):
    """The Python value of an rcl_interfaces ParameterValue and its type id."""
    from rclpy.parameter import parameter_value_to_python
    return parameter_value_to_python(value_msg), value_msg.type


def test_runtime_refusals_on_sim_driver_and_analysis(graph, probe, tmp_path):
    """Every refused set_parameters answers successful=false with a reason and keeps the
    value; accepted ones (integer literals for floats included) are stored as doubles.
    The sim also starts with the README's `-p realtime_factor:=0` (an integer literal)."""
    from rcl_interfaces.msg import ParameterType
    desc = G.write_description(tmp_path / 'fast.yaml')
    graph.start('sim', {'description_file': str(desc), 'start': 'paper',
                        'realtime_factor': 0, 'marker_rate_hz': 0})
    graph.start('f1', {'description_file': str(desc)})
    graph.start('analysis', {'description_file': str(desc)})
    value, kind = _plain(_get(probe, '/jumper/sim', ['realtime_factor'])['realtime_factor'])
    assert (value, kind) == (0.0, ParameterType.PARAMETER_DOUBLE)
    for node, cases in RUNTIME.items():
        for name, new, accepted, word in cases:
            before = _plain(_get(probe, node, [name])[name])
            result = probe.set_parameters(node, {name: new}, timeout=20.0,
                                          resend_after=2.0)[0]     # the same value again
            after = _plain(_get(probe, node, [name])[name])
            where = f'{node} {name}={new!r}: {result.reason!r}'
            assert not graph.dead(), graph.dead()
            if accepted:
                assert result.successful, where
                if before[1] == ParameterType.PARAMETER_DOUBLE:
                    assert after == (float(new), ParameterType.PARAMETER_DOUBLE), where
                else:
                    assert after == (new, before[1]), where
            else:
                assert not result.successful and word in result.reason, where
                assert after == before, where


def test_runtime_marker_and_extension_rates_take_effect(graph, probe, tmp_path):
    """marker_rate_hz and extension_rate_hz set at run time change what the simulator
    publishes: started without markers and with extensions at 100 Hz, then set to 4000 Hz
    and 1e6 Hz, the paper-mode snap's first 5 ms carry markers and an extension on every
    sample of the 0.25 ms visualisation grid (1 at 100 Hz)."""
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    def stamp(m):
        return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec

    seen = G.watch(probe)
    ext = probe.collect('/jumper/f1/extension', JointState, 1000, stamp)
    marks = probe.collect('/jumper/markers', MarkerArray, 1000, lambda m: stamp(m.markers[0]))
    desc = G.write_description(tmp_path / 'fast.yaml')
    graph.start('sim', {'description_file': str(desc), 'start': 'paper',
                        'realtime_factor': 0, 'marker_rate_hz': 0})
    probe.wait_for(lambda: seen['info'], 60.0, '/jumper/sim/info')
    results = probe.set_parameters('/jumper/sim', {'marker_rate_hz': 4000.0,
                                                   'extension_rate_hz': 1e6}, timeout=20.0)
    assert all(r.successful for r in results), [r.reason for r in results]
    assert probe.trigger('/jumper/sim/release', timeout=20.0).success

    def release():         # (t,): an idle graph at r = 0 releases at sim time 0.0
        times = [i.get('release_time_s') for i in seen['info']]
        return next(((t,) for t in reversed(times) if t is not None), None)
    (t0,) = probe.wait_for(release, 60.0, 'release_time_s in /jumper/sim/info')

    def in_snap(times):
        return sum(t0 - 1e-9 <= t < t0 + 5e-3 for t in times)
    probe.wait_for(lambda: in_snap(ext) >= 20, 60.0, 'an extension every 0.25 ms')
    probe.wait_for(lambda: in_snap(marks) >= 1, 60.0, 'markers in the snap')
    assert not graph.dead(), graph.dead()
