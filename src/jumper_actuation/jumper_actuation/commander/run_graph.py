"""``jumper graph``: the six nodes (simulator, three SMA drivers, sequencer, analysis) as
child processes, launch-free (:mod:`jumper_actuation.commander.launch`), until Ctrl-C.

It claims its ROS_DOMAIN_ID first (a lock file: a second graph on the same domain of this
host is refused, and so is one whose nodes are already seen on the domain), writes every
node's output to ``<out>/graph-<time>/nodes/<key>.log`` (and ROS's logs to ``ros_log/``
there unless ROS_LOG_DIR is set), prints READY_S1 with the domain once the sequencer is
ready, then each transition. Ctrl-C or SIGTERM stops every child (the watchers first, then
the simulator and the drivers) and exits 0 when each of them exited 0.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

from jumper_actuation.commander import launch
from jumper_actuation.commander.api import Commander, recorder_ready
from jumper_actuation.commander.errors import CommanderError
from jumper_actuation.sequencing.sequencer import READY_S1

READY_S = 120.0                # wall s for the graph to reach READY_S1
OTHER_GRAPH_S = 2.0            # wall s to look for another graph's nodes on the domain
STOP_S = 1.5                   # wall s per signal (SIGINT, SIGTERM) before the next one
#: topics only a jumper graph publishes: someone else's graph on this domain
GRAPH_TOPICS = ('/jumper/sequencer/status', '/jumper/sim/heartbeat', '/jumper/phase')


def add_parser(sub) -> None:
    p = sub.add_parser('graph', help='start the six nodes (launch-free) until Ctrl-C')
    p.add_argument('--model', choices=('prb', 'beam'), default='prb',
                   help='structure model (default %(default)s)')
    p.add_argument('--start', choices=('s1', 'paper'), default='s1',
                   help="'s1': snap by heating F1; 'paper': held, snap = release "
                        '(default %(default)s)')
    p.add_argument('--case', choices=('with', 'without'), default='with',
                   help='F2 cold force during the snap (default %(default)s)')
    p.add_argument('--rate', type=float, default=1.0, metavar='R',
                   help='realtime factor: sim s per wall s, 0 = as fast as possible '
                        '(default %(default)g)')
    p.add_argument('--design', default='', metavar='FILE',
                   help='partial or full description YAML (default: the paper design)')
    p.add_argument('--record', nargs='?', const='graph', default=None, metavar='LABEL',
                   help='record the run into <bags>/<UTC time>_<LABEL>/ (default label '
                        '%(const)s), closed at Ctrl-C')
    p.add_argument('--bags', default='bags', metavar='DIR',
                   help='folder of --record (default %(default)s)')
    p.add_argument('--out', default='out', metavar='DIR',
                   help='parent of the run folder (default %(default)s)')
    p.add_argument('--ready-timeout', type=float, default=READY_S, metavar='S',
                   help='wall s to reach READY_S1 (default %(default)g)')


def _check(args) -> str:
    """One line saying what is wrong with the arguments, or '' (a design every node would
    refuse is refused here, before anything starts)."""
    if not 0.0 <= args.rate <= 1000.0:
        return f'--rate {args.rate:g} is not in 0-1000'
    if args.design:
        if not Path(args.design).is_file():
            return f'--design {args.design}: no such file'
        from jumper_description.design.description import load_description
        try:
            load_description(args.design)
        except (ValueError, OSError) as exc:
            return f'--design {args.design}: {str(exc).splitlines()[0]}'
    return ''


def _run_dir(out: str) -> Path:
    base = Path(out).resolve() / time.strftime('graph-%Y%m%d-%H%M%S')
    run, k = base, 1
    while run.exists():
        k += 1
        run = base.with_name(f'{base.name}-{k}')
    run.mkdir(parents=True)
    return run


def main(args) -> int:
    bad = _check(args)
    if bad:
        print(f'jumper graph: error: {bad}', file=sys.stderr)
        return 2
    domain = launch.ros_domain_id()
    try:
        launch.claim_graph_domain(domain)
    except launch.LaunchError as exc:
        print(f'jumper graph: refused: {exc}', file=sys.stderr)
        return 1
    run = _run_dir(args.out)
    env = {'PYTHONUNBUFFERED': '1'}
    if not os.environ.get('ROS_LOG_DIR'):
        env['ROS_LOG_DIR'] = str(run / 'ros_log')
    unset = '' if os.environ.get('ROS_DOMAIN_ID', '').strip() else ' (unset: the default)'
    reach = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE') or 'SUBNET (the default)'
    print(f'jumper graph: ROS_DOMAIN_ID {domain}{unset}, discovery range {reach}; run '
          f'folder {run}', flush=True)
    graph = launch.Graph(run / 'nodes', env=env)
    jumper = None
    rc = 0
    try:
        jumper = Commander(discovery_timeout=args.discovery_timeout)
        rc = _run(args, graph, jumper, domain)
    except KeyboardInterrupt:
        rc = 0
    except (CommanderError, launch.LaunchError) as exc:
        print(f'jumper graph: {exc}', file=sys.stderr)
        rc = getattr(exc, 'exit_code', 1)
    finally:
        rc = _stop(graph, rc)
        if jumper is not None:
            jumper.close()
    return rc


def _run(args, graph: launch.Graph, jumper: Commander, domain: int) -> int:
    node = jumper.session.node
    try:
        other = jumper.session.wait_for(
            lambda: [t for t in GRAPH_TOPICS if node.count_publishers(t)], OTHER_GRAPH_S,
            'another graph')
    except CommanderError:
        other = []
    if other:
        print(f'jumper graph: refused: a jumper graph already runs on ROS_DOMAIN_ID {domain} '
              f'(it publishes {other[0]}): stop it, or export another ROS_DOMAIN_ID',
              file=sys.stderr)
        return 1
    graph.start_jumper(launch.jumper_params(
        str(Path(args.design).resolve()) if args.design else '', start=args.start,
        case=args.case, model=args.model, realtime_factor=args.rate))
    print('started: ' + ', '.join(f'{k} (pid {p.pid})' for k, p in graph.procs.items())
          + f'; logs in {graph.log_dir}', flush=True)
    if args.record is not None:
        rec = graph.start('recorder', {'output_dir': str(Path(args.bags).resolve()),
                                       'label': args.record},
                          package=launch.RECORDER[0], exe=launch.RECORDER[1])
        bag = recorder_ready(rec, jumper.session, 60.0)
        print(f'recording to {bag} (closed at Ctrl-C)', flush=True)
    jumper.watchdog = lambda: _dead_node(graph)
    jumper.connect(args.ready_timeout)
    jumper.wait_for(READY_S1, args.ready_timeout)
    mark = jumper.mark().history
    print(f'{READY_S1} on ROS_DOMAIN_ID {domain} (model {args.model}, start {args.start}, '
          f'rate {args.rate:g}): drive it with `jumper snap --wait`, `jumper reset --wait`; '
          'Ctrl-C stops the graph', flush=True)
    while True:                           # until Ctrl-C, SIGTERM or a dead node
        jumper.session.wait_for(lambda mark=mark: _dead_node(graph)
                                or len(jumper.view.history) > mark,
                                3600.0, 'a transition')
        for t in jumper.view.history[mark:]:
            print(f'  {t.state}: {t.reason}', flush=True)
        mark = len(jumper.view.history)


def _dead_node(graph: launch.Graph) -> bool:
    dead = graph.dead()
    if dead:
        key, tail = next(iter(dead.items()))
        lines = tail.strip().splitlines()
        raise launch.LaunchError(f'node {key} exited ({graph.procs[key].popen.returncode}): '
                                 f'{lines[-1] if lines else "no output"} (log '
                                 f'{graph.procs[key].log_path})')
    return False


def _stop(graph: launch.Graph, rc: int) -> int:
    """Stop every child; a second Ctrl-C does not cut the stop short (the escalation to
    SIGKILL bounds it). 1 when a child did not exit 0."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if not graph.procs:
        return rc
    t0 = time.monotonic()
    codes = graph.stop_all(timeout=STOP_S)
    print(f'stopped {len(codes)} processes in {time.monotonic() - t0:.2f} s: '
          + ', '.join(f'{k} {c}' for k, c in codes.items()), flush=True)
    bad = {k: c for k, c in codes.items() if c != 0}
    if bad and rc == 0:
        print(f'jumper graph: {", ".join(bad)} did not exit 0 (logs in {graph.log_dir})',
              file=sys.stderr)
        return 1
    return rc
