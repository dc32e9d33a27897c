"""The commander's pure parts: the client's view of the graph (a state entered after a mark,
never an earlier visit; a snap's jump, never an older one), the CLI's usage handling, the
domain id rules and the graph starter's processes (no ROS: plain Python processes)."""
from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from jumper_actuation.commander import cli, launch, run_graph
from jumper_actuation.commander.view import GraphView, key_values
from jumper_actuation.sequencing.sequencer import STATES

# ------------------------------------------------------------------------------------------
# The view
# ------------------------------------------------------------------------------------------
events = st.lists(st.one_of(
    st.tuples(st.just('transition'), st.sampled_from(STATES)),
    st.tuples(st.just('status'), st.sampled_from(STATES)),
    st.tuples(st.just('jump'), st.integers(0, 5)),
    st.tuples(st.just('info'), st.integers(0, 5)),
    st.tuples(st.just('mark'), st.none())), max_size=40)


def replay(view: GraphView, seq):
    """Feed events; the marks taken (with the jump count at each)."""
    marks = []
    for kind, x in seq:
        if kind == 'transition':
            view.on_transition(x, f'into {x}', {'seq': float(len(view.history) + 1), 'from': ''})
        elif kind == 'status':
            view.on_status(x, f'now {x}')
        elif kind == 'jump':
            view.on_jump({'snap': float(x), 'jump_height_eq17_m': 0.2})
        elif kind == 'info':
            view.on_info(f'{{"snap_count": {x}}}')
        else:
            marks.append((view.mark(), view.snap_count()))
    return marks


@settings(max_examples=300, deadline=None)
@given(events, st.sampled_from(STATES))
def test_a_state_is_entered_after_its_mark_and_first(seq, state):
    view = GraphView()
    for mark, _ in replay(view, seq):
        got = view.entered(state, mark)
        later = [t for t in view.history[mark.history:] if t.state == state]
        shown = [s for s, _ in view.statuses[mark.status:] if s == state]
        if later:
            assert got == later[0] and got.index >= mark.history
        elif shown:
            assert got.index == -1 and got.state == state
        else:
            assert got is None
        fault = view.fault(mark)
        assert fault is None or fault.state == 'FAULT'


@settings(max_examples=300, deadline=None)
@given(events)
def test_a_snaps_jump_is_never_an_older_one(seq):
    view = GraphView()
    for _mark, count in replay(view, seq):
        got = view.jump_after(count)
        assert got is None or got['snap'] > count
    latest = [int(view.jump['snap'])] if view.jump else []
    latest += [view.info['snap_count']] if view.info else []
    assert view.snap_count() == max([0] + latest)


def test_a_mark_excludes_every_earlier_visit_of_a_state():
    view = GraphView()
    for state in ('WAITING', 'READY_S1', 'SNAPPING', 'READY_S2'):
        view.on_transition(state, state.lower(), {})
        view.on_status(state, state.lower())
    view.on_transition('RESETTING', 'reset requested', {'from': 'READY_S2'})
    assert view.state() == 'READY_S2'            # the current state is the status
    mark = view.mark()
    assert view.entered('READY_S2', mark) is None and view.entered('RESETTING', mark) is None
    view.on_transition('SNAPPING', 'snap requested', {'from': 'READY_S1', 'seq': 7.0})
    got = view.entered('SNAPPING', mark, 'READY_S1')
    assert got.seq == 7 and got.came_from == 'READY_S1' and got.index == mark.history
    assert view.entered('SNAPPING', mark, 'READY_S2') is None


def test_a_state_only_the_status_showed_counts_after_the_mark():
    """A transition the history reader missed (matched late): the status shows the state
    the sequencer rests in."""
    view = GraphView()
    view.on_status('READY_S1', 'structure in S1')
    mark = view.mark()
    view.on_status('READY_S2', 'structure in S2, F1 cold')
    got = view.entered('READY_S2', mark)
    assert (got.index, got.state, got.reason) == (-1, 'READY_S2', 'structure in S2, F1 cold')
    assert view.entered('READY_S2', mark, 'COOLING_F1') is None   # no origin in a status
    view.on_status('FAULT', 'driver(s) f1 missing')
    assert view.fault(mark).reason == 'driver(s) f1 missing'


def test_snap_count_from_info_or_jump_and_garbage_info_kept_out():
    view = GraphView()
    assert view.snap_count() == 0 and view.jump_after(0) is None
    assert not view.on_info('null') and not view.on_info('{bad') and view.info is None
    assert view.on_info('{"snap_count": 2}') and view.snap_count() == 2
    view.on_jump({'snap': 3.0})
    assert view.snap_count() == 3 and view.jump_after(2) == {'snap': 3.0}
    assert view.jump_after(3) is None
    view.on_jump({'snap': 'x'})                            # no count: never a new result
    assert view.jump_after(0) is None


def test_key_values_floats_where_they_parse():
    assert key_values([('a', '0.5'), ('b', 'prb'), ('c', 'nan'), ('d', '')]) == \
        pytest.approx({'a': 0.5, 'b': 'prb', 'c': float('nan'), 'd': ''}, nan_ok=True)


# ------------------------------------------------------------------------------------------
# The CLI's arguments (no ROS is started by parsing)
# ------------------------------------------------------------------------------------------
WORDS = ['graph', 'snap', 'reset', 'abort', 'clear-fault', 'state', 'jump', 'record', 'wait',
         'start', 'stop', '--wait', '--json', '--watch', '--rate', '0', '-1', 'x', '--model',
         'beam', 'bogus', '--start', 'paper', '--record', '--timeout', 'READY_S1', '--label']


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(WORDS), max_size=6))
def test_any_arguments_parse_or_are_one_usage_line(argv):
    try:
        args = cli.build_parser().parse_args(argv)
    except cli.UsageError as exc:
        assert '\n' not in str(exc) and 'jumper' in str(exc)
        return
    assert args.command in ('graph', 'snap', 'reset', 'abort', 'clear-fault', 'state', 'jump',
                            'record', 'wait')


@pytest.mark.parametrize('argv,env,needle', [
    (['snap', '--bogus'], {}, 'unrecognized arguments: --bogus'),
    ([], {}, 'required: COMMAND'),
    (['wait', 'NOWHERE'], {}, "invalid choice: 'NOWHERE'"),
    (['state'], {'ROS_DOMAIN_ID': 'abc'}, "ROS_DOMAIN_ID 'abc' is not an integer in 0-232"),
    (['state'], {'ROS_DOMAIN_ID': '233'}, "ROS_DOMAIN_ID '233'"),
])
def test_usage_errors_exit_2_with_one_line(capsys, monkeypatch, argv, env, needle):
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count('\n') == 1 and 'Traceback' not in err


def test_help_exits_0_and_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(['--help'])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for word in ('graph', 'snap', 'reset', 'abort', 'clear-fault', 'state', 'jump', 'record',
                 'Exit codes: 0 done; 1 refused'):
        assert word in out


@pytest.mark.parametrize('argv,bad', [
    (['graph', '--design', '/nonexistent.yaml'], '--design /nonexistent.yaml: no such file'),
    (['graph', '--rate', '-1'], '--rate -1 is not in 0-1000'),
    (['graph', '--design', '{tmp}/bad.yaml'],
     '--design {tmp}/bad.yaml: corner.alpha_deg: must be > 0, got -400'),
    (['graph', '--design', '{tmp}/good.yaml', '--rate', '0'], ''),
    (['graph'], ''),
])
def test_graph_arguments_are_checked_before_anything_starts(tmp_path, argv, bad):
    (tmp_path / 'bad.yaml').write_text('corner:\n  alpha_deg: -400\n')
    (tmp_path / 'good.yaml').write_text('corner:\n  alpha_deg: 50\n')
    args = cli.build_parser().parse_args([a.format(tmp=tmp_path) for a in argv])
    assert run_graph._check(args) == bad.format(tmp=tmp_path)


# ------------------------------------------------------------------------------------------
# Domain ids and parameters
# ------------------------------------------------------------------------------------------
@given(st.text(max_size=6))
@example('²')       # found by hypothesis in CI: str.isdigit() takes superscripts, int() does not
@example('٣')       # int() takes Arabic-Indic digits, rcl does not
@example(' 7 ')
def test_ros_domain_id_is_an_integer_in_range_or_one_clear_error(text):
    try:
        got = launch.ros_domain_id({'ROS_DOMAIN_ID': text})
    except ValueError as exc:
        assert 'ROS_DOMAIN_ID' in str(exc) and text.strip()
        return
    assert 0 <= got <= launch.DOMAIN_ID_MAX
    assert got == (int(text) if text.strip() else 0)
    assert text.strip().isascii()


def test_jumper_params_give_every_node_the_design():
    p = launch.jumper_params('d.yaml', start='paper', model='beam', realtime_factor=0.5)
    assert set(p) == set(launch.NODES)
    assert p['sim'] == {'description_file': 'd.yaml', 'model': 'beam', 'start': 'paper',
                        'case': 'with', 'realtime_factor': 0.5}
    assert all(p[k] == {'description_file': 'd.yaml'} for k in ('f1', 'f2_left', 'analysis'))
    assert p['sequencer'] == {}
    assert [launch.param_text(v) for v in (True, '', 'x', 0.0)] == ['true', "''", 'x', '0.0']


def test_executables_are_found_on_the_ament_prefix_path(tmp_path, monkeypatch):
    exe = tmp_path / 'b' / 'lib' / 'pkg' / 'tool'
    exe.parent.mkdir(parents=True)
    exe.write_text('#!/bin/sh\n')
    exe.chmod(0o755)
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{tmp_path / "a"}{os.pathsep}{tmp_path / "b"}')
    assert launch.executable('pkg', 'tool') == exe
    assert launch.executable('pkg', 'tool', tmp_path) == tmp_path / 'pkg' / 'lib' / 'pkg' / 'tool'
    with pytest.raises(launch.LaunchError, match='executable other of package pkg not found'):
        launch.executable('pkg', 'other')


HOLDER = textwrap.dedent('''
    import sys, time
    from jumper_actuation.commander import launch
    launch.claim_graph_domain(int(sys.argv[1]))
    print('claimed', flush=True)
    time.sleep(60)
''')


def _free_pair() -> int:
    """An id d where d and d + 1 are free now: no session and no graph holds either (a
    fixed 230 failed while another checkout's tests ran this test beside it)."""
    def free(d):
        if launch.graph_running(d):
            return False
        with open(launch.DOMAIN_LOCK_DIR / f'{d}.lock', 'a+') as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return False
        return True
    return next(d for d in range(200, 232, 2) if free(d) and free(d + 1))


def test_a_graph_domain_is_refused_while_its_holder_lives_and_skipped_by_the_allocator():
    domain = _free_pair()
    holder = subprocess.Popen([sys.executable, '-c', HOLDER, str(domain)], text=True,
                              stdout=subprocess.PIPE, env={**os.environ, 'PYTHONPATH':
                                                           os.pathsep.join(sys.path)})
    try:
        assert holder.stdout.readline().strip() == 'claimed'
        assert launch.graph_running(domain)
        with pytest.raises(launch.LaunchError, match=f'already runs on ROS_DOMAIN_ID {domain} '
                                                     f'\\(pid {holder.pid}\\)'):
            launch.claim_graph_domain(domain)
        assert launch.session_domain_id(domain, domain + 1) == domain + 1
    finally:
        holder.kill()
        holder.wait(10.0)
    assert not launch.graph_running(domain)                 # the kernel dropped the lock


# ------------------------------------------------------------------------------------------
# Processes
# ------------------------------------------------------------------------------------------
#: a stand-in node: records when it got SIGINT; 'stubborn' ignores it (SIGTERM ends it)
NODE = textwrap.dedent('''
    import signal, sys, time
    def stop(signum, frame):
        with open(sys.argv[1], 'a') as f:
            f.write(f'{time.monotonic()!r} {sys.argv[2]}\\n')
        sys.exit(0)
    signal.signal(signal.SIGINT, signal.SIG_IGN if sys.argv[2] == 'stubborn' else stop)
    print('up', flush=True)
    while True:
        time.sleep(1)
''')


def _start(graph, key, log, mode='plain'):
    proc = launch.Proc(key, [sys.executable, '-c', NODE, str(log), key if mode == 'plain'
                             else mode], graph.log_dir / f'{key}.log')
    graph.procs[key] = proc
    return proc


def _up(graph):
    deadline = time.monotonic() + 30.0
    while not all('up' in p.output() for p in graph.procs.values()):
        assert time.monotonic() < deadline, {k: p.output() for k, p in graph.procs.items()}
        time.sleep(0.02)                     # polling the children's output, not a sync


def test_stop_all_stops_the_watchers_before_the_nodes_they_watch(tmp_path):
    log = tmp_path / 'stops.txt'
    graph = launch.Graph(tmp_path / 'nodes')
    for key in ('sim', 'f1', 'sequencer', 'analysis', 'recorder'):
        _start(graph, key, log)
    _up(graph)
    codes = graph.stop_all(timeout=5.0)
    assert list(codes) == ['recorder', 'analysis', 'sequencer', 'f1', 'sim']
    assert set(codes.values()) == {0} and graph.procs == {}
    stops = dict(line.split()[::-1] for line in log.read_text().splitlines())
    watchers = [float(stops[k]) for k in ('recorder', 'analysis', 'sequencer')]
    sources = [float(stops[k]) for k in ('f1', 'sim')]
    assert max(watchers) < min(sources), stops


def test_a_process_that_ignores_sigint_is_stopped_by_sigterm(tmp_path):
    graph = launch.Graph(tmp_path / 'nodes')
    proc = _start(graph, 'sequencer', tmp_path / 'stops.txt', 'stubborn')
    _up(graph)
    codes = graph.stop_all(timeout=0.5)
    assert codes == {'sequencer': -signal.SIGTERM}
    assert not proc.alive()
