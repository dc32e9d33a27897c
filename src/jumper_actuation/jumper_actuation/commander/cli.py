"""jumper: drive the jumper graph without ros2cli.

    jumper graph [--model prb|beam] [--start s1|paper] [--rate R] [--design FILE] [--record [LABEL]]
    jumper snap [--wait] [--json]        jumper reset [--wait]
    jumper abort                         jumper clear-fault
    jumper state [--watch]               jumper jump [--json]
    jumper record start [--label L]      jumper record stop

Exit codes: 0 done; 1 refused (the sequencer's reason, or a FAULT while waiting); 2 usage;
3 no graph found, or a wait that timed out. ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE
are read as every ROS tool reads them; finding the graph takes at most
``--discovery-timeout`` (5 s).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys

from jumper_actuation.commander import launch
from jumper_actuation.commander.api import DISCOVERY_S, SNAP_S, Commander
from jumper_actuation.commander.errors import CommanderError
from jumper_actuation.sequencing.sequencer import STATES

#: The jump's figures `jumper snap --wait` and `jumper jump` print (all of them: --json).
SUMMARY_KEYS = ('snap', 'transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m',
                'jump_height_com_m', 'peak_contact_force_n', 'liftoff_time_s',
                'landing_time_s', 'model', 'case')


class UsageError(Exception):
    """Bad arguments or environment: one line, exit 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f'{message} (see `{self.prog} --help`)')


def build_parser() -> Parser:
    ap = Parser(prog='jumper', description=__doc__.split('\n\n')[0],
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--discovery-timeout', type=float, default=DISCOVERY_S, metavar='S',
                    help='wall s to find the graph (default %(default)g)')
    sub = ap.add_subparsers(dest='command', metavar='COMMAND', parser_class=Parser)
    sub.required = True
    from jumper_actuation.commander import run_graph
    run_graph.add_parser(sub)
    p = sub.add_parser('snap', help='snap (READY_S1 -> S2); --wait prints its jump')
    p.add_argument('--wait', action='store_true', help="wait for this snap's jump and READY_S2")
    p.add_argument('--json', action='store_true', help='print the jump as JSON (with --wait)')
    p.add_argument('--timeout', type=float, default=SNAP_S, metavar='S',
                   help='wall s to wait (default %(default)g)')
    p = sub.add_parser('reset', help='reset (READY_S2 -> S1)')
    p.add_argument('--wait', action='store_true', help='wait for READY_S1')
    p.add_argument('--timeout', type=float, default=SNAP_S, metavar='S',
                   help='wall s to wait (default %(default)g)')
    sub.add_parser('abort', help='every heater off, wait for a rest state')
    sub.add_parser('clear-fault', help='leave FAULT (heaters off, WAITING)')
    p = sub.add_parser('state', help='the sequencer state now: STATE: reason')
    p.add_argument('--watch', action='store_true', help='then every transition, until Ctrl-C')
    p = sub.add_parser('wait', help='wait until the sequencer is in STATE')
    p.add_argument('target', choices=STATES, metavar='STATE', help=', '.join(STATES))
    p.add_argument('--timeout', type=float, default=60.0, metavar='S',
                   help='wall s to wait (default %(default)g)')
    p = sub.add_parser('jump', help='the latest jump result')
    p.add_argument('--json', action='store_true', help='every key, as JSON')
    p = sub.add_parser('record', help='record the graph into a bag')
    p.add_argument('action', choices=('start', 'stop'))
    p.add_argument('--label', default='run', help='bag name suffix (default %(default)s)')
    p.add_argument('--output-dir', default='bags', help='bag folder (default %(default)s)')
    return ap


def print_jump(jump: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(jump, indent=2, sort_keys=True), flush=True)
        return
    for key in SUMMARY_KEYS:
        if key in jump:
            value = jump[key]
            text = f'{value:.9g}' if isinstance(value, float) else str(value)
            print(f'{key:<22} {text}')
    if jump.get('warning'):
        print(f'warning                {jump["warning"]}')
    sys.stdout.flush()


def run_command(args, jumper: Commander) -> int:
    cmd = args.command
    if cmd == 'snap':
        got = jumper.snap(wait=args.wait, timeout=args.timeout)
        if args.wait:
            print_jump(got, args.json)
        else:
            print(got)
    elif cmd == 'reset':
        print(jumper.reset(wait=args.wait, timeout=args.timeout))
        if args.wait:
            print(f'{jumper.state()}')
    elif cmd in ('abort', 'clear-fault'):
        print(jumper.abort() if cmd == 'abort' else jumper.clear_fault())
    elif cmd == 'state':
        watch_state(jumper, args.watch)
    elif cmd == 'wait':
        print('{}: {}'.format(*jumper.wait_for(args.target, args.timeout)))
    elif cmd == 'jump':
        jump = jumper.jump()
        if jump is None:
            print('jumper jump: no jump result on this graph yet (`jumper snap --wait`)',
                  file=sys.stderr)
            return 3
        print_jump(jump, args.json)
    elif cmd == 'record' and args.action == 'start':
        path = jumper.start_recording(args.label, args.output_dir)
        print(f'recording to {path} (recorder pid {jumper.recorder.pid}, log '
              f'{jumper.recorder.log_path}); stop with `jumper record stop`')
    else:
        print(f'bag {jumper.stop_recording()}')
    return 0


def watch_state(jumper: Commander, watch: bool) -> None:
    state, reason = jumper.status()
    print(f'{state}: {reason}', flush=True)
    if not watch:
        return
    seen = jumper.mark().history
    while True:
        jumper.session.wait_for(lambda seen=seen: len(jumper.view.history) > seen, 3600.0,
                                'a transition')
        for t in jumper.view.history[seen:]:
            print(f'{t.state}: {t.reason}', flush=True)
        seen = len(jumper.view.history)


def _interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        launch.ros_domain_id()                      # rcl would fail with a traceback
    except UsageError as exc:
        print(f'jumper: error: {exc}', file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f'jumper: error: {exc}', file=sys.stderr)
        return 2
    # Ctrl-C and SIGTERM as KeyboardInterrupt, also where SIGINT came ignored (a job a
    # script starts with `&` inherits SIG_IGN: `kill -INT` did not stop `jumper graph`)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    if args.command == 'graph':
        from jumper_actuation.commander import run_graph
        return run_graph.main(args)
    name = f'jumper {args.command}'
    jumper = None
    try:
        jumper = Commander(discovery_timeout=args.discovery_timeout)
        return run_command(args, jumper)
    except CommanderError as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        return exc.exit_code
    except launch.LaunchError as exc:
        print(f'{name}: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:                       # --watch ends with Ctrl-C
        return 0 if args.command == 'state' else 130
    finally:
        if jumper is not None:
            jumper.close()


if __name__ == '__main__':
    sys.exit(main())
