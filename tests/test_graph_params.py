"""(5) Out-of-range parameters are refused: at start-up with one line and exit code 2
(``-p`` and ``--params-file``), at run time by set_parameters with successful=false and a
reason (and the value is kept)."""
from __future__ import annotations

import subprocess

import pytest

import graph as G

pytestmark = pytest.mark.integration

BAD_STARTUP = [
    ('sim', ['-p', 'realtime_factor:=-1.0'], 'realtime_factor'),
    ('sim', ['-p', 'publish_rate_hz:=5000.0'], 'publish_rate_hz'),
    ('sim', ['-p', 'model:=fem'], 'model'),
    ('sim', ['-p', 'model:=beam', '-p', 'start:=s1'], 'beam'),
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
