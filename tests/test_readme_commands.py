"""Every shell command of the README's ```bash blocks that uses a project executable runs
as written, so the README cannot drift from the code.

A command uses a project executable when it is ``ros2 run PKG EXE ...`` with (PKG, EXE) a
row of the README's executables table, or starts with one of those executables' names
(``sweep --vary ...``). ``ros2 run`` is not available here (ros2cli is not installed):
``ros2 run PKG EXE`` is replaced by the path it runs, ``install/PKG/lib/PKG/EXE``; the rest
of the line goes to bash unchanged (its quoting, globs and ``# comments``). Other lines
(``make``, ``colcon``, ``source``) are not project executables and are left to make test.

Each block runs in order in a fresh temporary directory (the working directory of its
commands, so relative outputs such as ``reports/sweep``, ``bags`` and ``out/`` land there)
holding a copy of ``bags/reference/`` and the user files the README assumes
(``my_design.yaml``). Placeholders a user fills in are filled the same way: ``<UTC time>``
is the time stamp of the bag an earlier command of the block recorded with that label.

Finite commands must exit 0 within ``TIME_LIMIT_S``. Nodes (long-running until Ctrl-C)
must come up within ``START_LIMIT_S`` (on the ROS graph and answering their parameter
service, i.e. spinning) and then exit 0 on SIGINT. A command the README starts in the
background (``jumper graph ... &``) runs while the rest of its block does (it must be up
first: ``jumper graph`` printing READY_S1), then gets SIGINT and must exit 0 (what the
block's ``kill -INT %1`` line, not a project command, says). For the bag
block a paper-mode simulator runs beside the recorder and an analysis node beside the
player (the README's "with a live analysis_node"), so there is something to record and
replay.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import REPO, executable, readme_executables

pytestmark = pytest.mark.integration

#: Wall-clock limits. Generous for a shared 2-core machine (speed is measured in bench/):
#: the slowest finite command (analyze_bag with plots) takes ~10 s there when idle.
TIME_LIMIT_S = 300.0
START_LIMIT_S = 60.0
STOP_LIMIT_S = 20.0

#: Executables that run until interrupted (nodes).
LONG_RUNNING = {'sim_node', 'sma_driver', 'sequencer', 'analysis_node', 'recorder'}

#: Files the README's commands assume the user has (name -> content).
USER_FILES = {'my_design.yaml': 'corner:\n  alpha_deg: 50\n'}


def _table():
    rows = readme_executables()
    return {exe: pkg for pkg, exe in rows}, set(rows)


def readme_blocks() -> list[list[str]]:
    """The lines of every ```bash block of the README (comment-only lines dropped)."""
    blocks, cur = [], None
    for line in (REPO / 'README.md').read_text().splitlines():
        if line.startswith('```'):
            if cur is None:
                cur = [] if line.strip() == '```bash' else ['<not bash>']
            else:
                if cur and cur[0] != '<not bash>':
                    blocks.append(cur)
                cur = None
            continue
        if cur is not None and line.strip() and not line.strip().startswith('#'):
            cur.append(line.strip())
    return blocks


def background(line: str):
    """The command of a line that starts it in the background (``cmd &  # comment``), or
    None."""
    m = re.match(r'^(.*?)\s*&\s*(#.*)?$', line)
    return m.group(1) if m and not m.group(1).endswith('&') else None


def project_command(line: str):
    """(package, executable, shell line with the installed path) or None; a background
    line (:func:`background`) keeps its ``&`` at the end of the shell line."""
    by_name, rows = _table()
    words = shlex.split(line, comments=True)
    if len(words) >= 4 and words[:2] == ['ros2', 'run']:
        pkg, exe = words[2], words[3]
        assert (pkg, exe) in rows, f'README runs {pkg} {exe}, not in the executables table'
        m = re.match(r'\s*ros2\s+run\s+\S+\s+\S+', line)
        return pkg, exe, shlex.quote(str(executable(pkg, exe))) + line[m.end():]
    if words and words[0] in by_name:
        exe = words[0]
        pkg = by_name[exe]
        return pkg, exe, shlex.quote(str(executable(pkg, exe))) + line[len(exe):]
    return None


def project_blocks() -> list[list[tuple]]:
    out = []
    for block in readme_blocks():
        cmds = [c for c in (project_command(line) for line in block) if c]
        if cmds:
            out.append(cmds)
    return out


BLOCKS = project_blocks()


def test_the_readme_has_project_commands():
    """The parser finds the commands the README shows (guards the parser itself)."""
    exes = [exe for block in BLOCKS for _, exe, _ in block]
    for exe in ('describe', 'sweep', 'sim_node', 'sma_driver', 'sequencer', 'analysis_node',
                'recorder', 'player', 'analyze_bag'):
        assert exe in exes, (exe, exes)


def _fill_placeholders(line: str, cwd: Path) -> str:
    """``<UTC time>_LABEL``: the time stamp of the one bag with that label in ./bags."""
    def bag_time(m):
        label = m.group(1)
        found = sorted((cwd / 'bags').glob(f'*_{label}'))
        assert len(found) == 1, f'no single recorded bag with label {label}: {found}'
        return found[0].name[:-len(label) - 1]
    return re.sub(r'<UTC time>_(\w+)', lambda m: bag_time(m) + '_' + m.group(1), line)


def _workdir(tmp_path: Path) -> Path:
    cwd = tmp_path / 'cwd'
    (cwd / 'bags').mkdir(parents=True)
    shutil.copytree(REPO / 'bags' / 'reference', cwd / 'bags' / 'reference')
    for name, text in USER_FILES.items():
        (cwd / name).write_text(text)
    return cwd


def _run_finite(shell_line: str, cwd: Path):
    proc = subprocess.run(['bash', '-c', shell_line], cwd=cwd, capture_output=True,
                          text=True, timeout=TIME_LIMIT_S, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, (f'{shell_line}\nexit {proc.returncode}\n'
                                  f'{proc.stdout[-1500:]}\n{proc.stderr[-1500:]}')
    return proc


def _jumper_nodes(probe) -> set:
    return {(ns, n) for n, ns in probe.node.get_node_names_and_namespaces()
            if ns.startswith('/jumper')}


def _run_node(shell_line: str, cwd: Path, probe, log: Path, until=None):
    """Start a node, wait until it is up (and ``until(log_text)`` holds), SIGINT, exit 0."""
    before = _jumper_nodes(probe)
    with open(log, 'wb') as out:
        proc = subprocess.Popen(['bash', '-c', 'exec ' + shell_line], cwd=cwd, stdout=out,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    try:
        def started():
            if proc.poll() is not None:
                raise AssertionError(f'{shell_line} exited {proc.returncode} before it was '
                                     f'on the graph:\n{log.read_text()[-2000:]}')
            return _jumper_nodes(probe) - before
        new = probe.wait_for(started, START_LIMIT_S, f'{shell_line} on the graph')
        # on the graph is not yet up (rclpy registers the name first): the node answers a
        # parameter service only once its executor spins, i.e. after its start-up
        from rcl_interfaces.srv import ListParameters
        for ns, name in new:
            probe.call(ListParameters, f'{ns}/{name}/list_parameters',
                       ListParameters.Request(), timeout=START_LIMIT_S)
        if until is not None:
            until(lambda: log.read_text(errors='replace'))
        assert proc.poll() is None, log.read_text()[-2000:]
        os.killpg(proc.pid, signal.SIGINT)
        rc = proc.wait(STOP_LIMIT_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5.0)
    assert rc == 0, f'{shell_line}: exit {rc} on SIGINT\n{log.read_text()[-2000:]}'
    return new, log.read_text()


@pytest.mark.parametrize('block', BLOCKS, ids=[' ; '.join(exe for _, exe, _ in b)
                                                for b in BLOCKS])
def test_readme_block_runs_as_written(block, graph, probe, tmp_path):
    jobs = []
    try:
        _run_block(block, graph, probe, tmp_path, jobs)
    finally:
        _stop_jobs(jobs)


def _start_job(shell_line: str, cwd: Path, log: Path):
    """A background command (its own process group, as a shell job); up once ``jumper
    graph`` says READY_S1."""
    with open(log, 'wb') as out:
        proc = subprocess.Popen(['bash', '-c', 'exec ' + shell_line], cwd=cwd, stdout=out,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    if shell_line.split()[1:2] == ['graph']:
        deadline = time.monotonic() + START_LIMIT_S
        while '\nREADY_S1 on ROS_DOMAIN_ID ' not in log.read_text(errors='replace'):
            assert proc.poll() is None, f'{shell_line}: exit {proc.returncode}\n' \
                                        f'{log.read_text()[-2000:]}'
            assert time.monotonic() < deadline, f'{shell_line}: no READY_S1\n' \
                                                f'{log.read_text()[-2000:]}'
            time.sleep(0.05)               # polling its output for a condition
    return shell_line, proc, log


def _stop_jobs(jobs):
    """SIGINT to each background job (what Ctrl-C or ``kill -INT %1`` sends): exit 0."""
    for shell_line, proc, log in jobs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            rc = proc.wait(STOP_LIMIT_S)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5.0)
            rc = 'killed'
        assert rc == 0, f'{shell_line}: exit {rc} on SIGINT\n{log.read_text()[-2000:]}'


def _run_block(block, graph, probe, tmp_path, jobs):
    cwd = _workdir(tmp_path)
    exes = [exe for _, exe, _ in block]
    for k, (_pkg, exe, shell_line) in enumerate(block):
        shell_line = _fill_placeholders(shell_line, cwd)
        log = tmp_path / f'{k}_{exe}.log'
        if exe == 'recorder' and 'player' in exes:
            # something to record: a paper-mode simulator (held, publishing /clock and
            # the 200 Hz quasistatic stream)
            from rosgraph_msgs.msg import Clock
            clock = probe.collect('/clock', Clock, 10)
            graph.start('sim', {'start': 'paper', 'realtime_factor': 1.0,
                                'marker_rate_hz': 0.0})
            probe.wait_for(lambda: ('/jumper', 'sim') in _jumper_nodes(probe),
                           START_LIMIT_S, 'the simulator on the graph')
        if exe == 'player':
            graph.stop('sim')
            graph.start('analysis', {})
            probe.wait_for(lambda: ('/jumper', 'analysis') in _jumper_nodes(probe),
                           START_LIMIT_S, 'a live analysis node')
        until = None
        if exe == 'recorder' and 'player' in exes:
            def until(text):
                # every topic matched, then /clock messages published after that (the
                # recorder's subscriptions are reliable: it receives them too)
                probe.wait_for(lambda: '\nready: ' in text(), START_LIMIT_S,
                               'the recorder matching the topics')
                n0 = len(clock)
                probe.wait_for(lambda: len(clock) >= n0 + 20, START_LIMIT_S,
                               '20 /clock messages while recording')
        if background(shell_line) is not None:
            jobs.append(_start_job(background(shell_line), cwd, log))
        elif exe in LONG_RUNNING:
            new, text = _run_node(shell_line, cwd, probe, log, until)
            assert new, shell_line
            if exe == 'recorder':
                bag = re.search(r'^bag: (.+)$', text, re.M)
                assert bag, text[-2000:]
                meta = (Path(bag.group(1)) / 'metadata.yaml').read_text()
                counts = [int(c) for c in re.findall(r'message_count: (\d+)', meta)]
                assert counts and max(counts) > 0, meta[:1000]
        else:
            proc = _run_finite(shell_line, cwd)
            if exe == 'player':
                m = re.search(r'(\d+) messages of (\d+) topics replayed', proc.stdout
                              + proc.stderr)
                assert m and int(m.group(1)) > 0, proc.stdout + proc.stderr
        assert not graph.dead(), graph.dead()
    # the outputs the README names exist where it says
    for _, exe, shell_line in block:
        out = re.search(r'--out (\S+)', shell_line)
        if exe == 'sweep' and out:
            assert (cwd / out.group(1) / 'sweep.csv').is_file(), shell_line
        if exe == 'optimize' and out:
            assert (cwd / out.group(1) / 'front.csv').is_file(), shell_line
            assert (cwd / out.group(1) / 'designs' / '00.yaml').is_file(), shell_line
        if exe == 'analyze_bag' and '--plots out/' in shell_line:
            assert sorted(p.name for p in (cwd / 'out').glob('*.png')), \
                list((cwd / 'out').iterdir())
