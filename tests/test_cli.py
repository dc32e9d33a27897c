"""The `jumper` CLI end to end, launch-free, as a user drives it from a shell (issue 26):
``jumper graph`` in the background, then one `jumper` process per command, then Ctrl-C.

The graph runs at realtime_factor 0 on the fast-cycle design (graph.FAST_CYCLE). There sim
time waits while the graph is idle, so the first snap's F1 heating starts at sim time 0
however long the graph waited: the printed jump must equal the core's
(``run_full_cycle(heat_f1_at=0)``) on every figure, the absolute landing time included.
Refusals (reset in S1, snap in S2, reset during a snap) exit 1 with the sequencer's reason;
a second graph on the same domain is refused; Ctrl-C stops every child (exit 0) and leaves
none behind. The test session's own domain carries the graph (its lock-file id: no other
session's graph is there)."""
from __future__ import annotations

import contextlib
import json
import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import graph as G
import pytest

from conftest import REPO
from jumper_description import load_description

pytestmark = pytest.mark.integration

CORE = {'transition_time_s': 'transition_time', 'vertical_ke_j': 'ke_vertical',
        'jump_height_eq17_m': 'eq17_height', 'landing_time_s': 'touchdown_time'}
LIVE_REL = 1e-6           # live vs core: the deterministic coupling (tests/test_graph_jump.py)
RATE = 20000.0
CALL_S = 180.0            # wall s a CLI process may take (discovery is bounded to 5 s)


def jumper_exe() -> str:
    """What `ros2 run jumper_actuation jumper` runs."""
    return str(G.executable('jumper_actuation', 'jumper'))


def run(*args, timeout: float = CALL_S):
    proc = subprocess.run([jumper_exe(), *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)
    assert 'Traceback' not in proc.stderr, proc.stderr
    return proc


def wait_output(path, pattern: str, proc, timeout: float) -> re.Match:
    """The first match of ``pattern`` in a background command's output file."""
    deadline = time.monotonic() + timeout
    while True:
        text = path.read_text(errors='replace') if path.exists() else ''
        m = re.search(pattern, text, re.M)
        if m:
            return m
        assert proc.poll() is None, f'exited {proc.returncode}:\n{text[-3000:]}'
        assert time.monotonic() < deadline, f'no {pattern!r} after {timeout} s:\n{text[-3000:]}'
        time.sleep(0.05)          # polling a file for a condition, with a deadline


@pytest.fixture(scope='module')
def cli_graph(ros_env, tmp_path_factory):
    """`jumper graph --rate 0 --design fast.yaml` in the background (its own process group,
    like a shell job); (process, output file, design, child pids, domain)."""
    base = tmp_path_factory.mktemp('cli')
    desc = G.write_description(base / 'fast.yaml')
    out = base / 'graph.out'
    with open(out, 'wb') as f:
        proc = subprocess.Popen([jumper_exe(), 'graph', '--rate', '0', '--design', str(desc),
                                 '--out', str(base / 'runs')], stdout=f,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, cwd=base)
    try:
        started = wait_output(out, r'^started: (.+); logs in', proc, 60.0)
        pids = [int(p) for p in re.findall(r'\(pid (\d+)\)', started.group(1))]
        ready = wait_output(out, r'^READY_S1 on ROS_DOMAIN_ID (\d+) ', proc, 120.0)
        yield proc, out, desc, pids, ready.group(1)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(30.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
        for pid in pids if 'pids' in locals() else ():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def _core_jump(desc_file) -> dict:
    from jumper_sim_node.cycle.runner import run_full_cycle
    res = run_full_cycle(load_description(str(desc_file)), model='prb', heat_f1_at=0.0,
                         sample_rate_hz=RATE, stop_at_phase='LANDED')
    assert res.jump['landed'], res.failure
    return res.jump


def test_the_graph_says_its_domain_and_a_second_one_is_refused(cli_graph, ros_env):
    proc, out, _desc, pids, domain = cli_graph
    assert domain == ros_env['ROS_DOMAIN_ID']
    assert len(pids) == 6
    assert re.search(rf'^jumper graph: ROS_DOMAIN_ID {domain}, discovery range LOCALHOST',
                     out.read_text(), re.M)
    second = run('graph', '--rate', '0')
    assert second.returncode == 1, second.stdout + second.stderr
    assert f'a jumper graph already runs on ROS_DOMAIN_ID {domain} (pid {proc.pid})' in \
        second.stderr


def test_a_whole_cycle_through_the_cli(cli_graph, tmp_path):
    _proc, out, desc, _pids, _domain = cli_graph
    ans = run('state')
    assert ans.returncode == 0 and ans.stdout.startswith('READY_S1: '), ans
    ans = run('reset')                                  # refused in S1: exit 1, the reason
    assert ans.returncode == 1, ans
    assert ans.stderr.strip() == 'jumper reset: reset refused: structure is in S1, reset ' \
                                 'needs S2', ans.stderr
    ans = run('snap', '--wait', '--json')
    assert ans.returncode == 0, ans.stderr
    live = json.loads(ans.stdout)
    assert live['snap'] == 1 and live['model'] == 'prb' and not live['warning']
    core = _core_jump(desc)       # heated at sim time 0: the idle graph's sim time waited
    for key, ck in CORE.items():
        assert math.isclose(live[key], core[ck], rel_tol=LIVE_REL), (key, live[key], core[ck])
    assert run('state').stdout.startswith('READY_S2: ')
    ans = run('snap')                                   # refused in S2
    assert ans.returncode == 1
    assert 'snap refused: structure is in S2, snap needs S1' in ans.stderr
    ans = run('jump', '--json')
    assert ans.returncode == 0 and json.loads(ans.stdout) == live
    ans = run('reset', '--wait')
    assert ans.returncode == 0, ans.stderr
    assert ans.stdout.splitlines() == ['reset accepted: heating F2 left and right', 'READY_S1']
    text = out.read_text()                              # the graph printed each transition
    for state in G.CYCLE_STATES[1:]:
        assert re.search(rf'^  {state}: ', text, re.M), (state, text[-2000:])


def test_reset_during_a_snap_is_refused_and_a_recording_holds_the_cycle(cli_graph, probe,
                                                                       tmp_path):
    """The simulator paused right after an accepted snap (through the test's own client):
    the sequencer stays SNAPPING whatever the machine's speed, so the reset meets it."""
    bags = tmp_path / 'bags'
    ans = run('record', 'start', '--label', 'cli', '--output-dir', str(bags))
    assert ans.returncode == 0, ans.stderr
    m = re.match(r'^recording to (\S+) \(recorder pid (\d+), ', ans.stdout)
    bag, recorder = m.group(1), int(m.group(2))
    try:
        _reset_during_a_snap(probe, bags)
        ans = run('record', 'stop')
        assert ans.returncode == 0 and ans.stdout.strip() == f'bag {bag}', ans
        assert re.search(r'message_count: [1-9]', (Path(bag) / 'metadata.yaml').read_text())
        assert run('record', 'stop').returncode == 1    # nothing records any more
    finally:                 # the recorder outlives its `jumper record start`: not a failure
        with contextlib.suppress(ProcessLookupError):
            os.kill(recorder, signal.SIGKILL)


def _reset_during_a_snap(probe, bags):
    assert run('record', 'start', '--output-dir', str(bags)).returncode == 1   # one only
    assert run('state').stdout.startswith('READY_S1: ')
    assert probe.trigger('/jumper/sim/pause').success
    try:
        ans = run('snap')
        assert ans.returncode == 0 and ans.stdout.startswith('snap accepted'), ans
        ans = run('reset')
        assert ans.returncode == 1
        assert 'reset refused: busy in SNAPPING' in ans.stderr, ans.stderr
    finally:
        assert probe.trigger('/jumper/sim/unpause').success
    ans = run('wait', 'READY_S2')
    assert ans.returncode == 0, ans.stderr
    jump = json.loads(run('jump', '--json').stdout)
    assert jump['snap'] == 2
    ans = run('reset', '--wait')
    assert ans.returncode == 0, ans.stderr


def test_abort_and_clear_fault_answer_with_the_reason(cli_graph):
    ans = run('clear-fault')
    assert ans.returncode == 1 and 'not in FAULT (state READY_S1)' in ans.stderr, ans
    ans = run('abort')
    assert ans.returncode == 0 and ans.stdout.startswith('aborted in READY_S1'), ans
    assert run('wait', 'READY_S1').returncode == 0


def test_ctrl_c_stops_every_child_and_exits_0(cli_graph):
    proc, out, _desc, pids, _domain = cli_graph
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)             # what a terminal's Ctrl-C sends the CLI
    assert proc.wait(60.0) == 0, out.read_text()[-3000:]
    print(f'jumper graph: Ctrl-C to exit {time.monotonic() - t0:.2f} s wall')
    text = out.read_text()
    m = re.search(r'^stopped 6 processes in ([\d.]+) s: (.+)$', text, re.M)
    assert m, text[-2000:]
    assert all(code.split()[1] == '0' for code in m.group(2).split(', ')), m.group(2)
    for pid in pids:                                     # no child left
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert 'Traceback' not in text and '[ERROR]' not in text
    logs = sorted(Path(re.search(r'logs in (\S+)', text).group(1)).glob('*.log'))
    assert len(logs) == 6
    for log in logs:
        body = log.read_text()
        assert 'Traceback' not in body and '[ERROR]' not in body, (log.name, body[-1000:])


def test_no_graph_is_exit_3_within_the_discovery_timeout(ros_env, monkeypatch):
    """A domain with nobody on it (a fresh id of the allocator)."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(G.session_domain_id()))
    ans = run('--discovery-timeout', '1', 'state', timeout=60.0)
    assert ans.returncode == 3, ans
    assert 'no jumper graph found on ROS_DOMAIN_ID' in ans.stderr


def test_make_build_puts_jumper_on_the_venv_path(installed):
    """`source .venv/bin/activate` is enough: .venv/bin/jumper runs the installed CLI (of
    whichever checkout last built into this venv, when several share it)."""
    exe = REPO / '.venv' / 'bin' / 'jumper'
    assert exe.is_file() and os.access(exe, os.X_OK)
    env = {'PATH': f'{exe.parent}{os.pathsep}/usr/bin:/bin', 'HOME': os.environ['HOME']}
    proc = subprocess.run(['jumper', '--help'], capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert 'jumper graph' in proc.stdout
