#!/usr/bin/env python3
"""`make demo`: the main job. Starts the node graph (sim, three SMA drivers, sequencer,
analysis) from the installed executables, runs one full cycle through the Commander API
(jumper_actuation.commander: what the `jumper` CLI and the graph tests use; snap: heat F1
-> jump -> S2; reset: heat both F2 -> S1), prints the jump result beside the report's twin
row, writes PNG plots of the run into ``out/demo-<time>/`` and stops every process it
started (process groups, also on error or Ctrl-C).

The domain: an exported ROS_DOMAIN_ID is used (watch the demo from another shell with
``jumper state --watch`` there); without one the demo picks a free id in 10-59 and says
which. Either way it refuses to start where a graph runs already.

Hook for more processes (e.g. a bag recorder): append a function ``f(graph, run_dir)`` to
``EXTRA_PROCESSES``; it runs after the graph is up and before the cycle starts, and whatever
it starts with ``graph.start(...)`` is stopped with the rest.

The run uses the default design with short thermal time constants and stronger damping
after landing (tests/graph.py FAST_CYCLE), so the cycle takes a few simulated seconds.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'tests'))

import graph as G  # noqa: E402  (the launch-free harness shared with the tests)

from jumper_actuation.commander import launch  # noqa: E402
from jumper_actuation.commander.errors import CommanderError  # noqa: E402
from jumper_analysis.bags.recorder import demo_recording  # noqa: E402

#: Folder the demo's recording goes to (``--bags``; default the repository's bags/).
BAGS_DIR = REPO / 'bags'

#: Functions f(graph, run_dir) that start extra processes (recording, ...).
#: The recorder records the run into <BAGS_DIR>/<UTC time>_demo/ and prints the bag's path.
EXTRA_PROCESSES: list = [lambda graph, run_dir: demo_recording(graph, run_dir, BAGS_DIR)]

KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'peak_contact_force_n')


def start_extra_processes(graph, run_dir: Path) -> None:
    for hook in EXTRA_PROCESSES:
        hook(graph, run_dir)


def collect_run(probe):
    """Subscriptions for the plots: kinematic rows, the simulator's fractions (stamped
    /jumper/samples) and the sim time of the latest row (the state timelines)."""
    import numpy as np
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from jumper_description.ros.params import qos_stream
    rows = probe.collect('/jumper/kinematics', Float64MultiArray, qos_stream(),
                         lambda m: np.asarray(m.data, dtype=float).reshape(-1, 12))

    def xi(m):
        t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        value = dict(zip(m.name, m.position))
        return t, value['xi_f1'], value['xi_f2']

    samples = probe.collect('/jumper/samples', JointState, qos_stream(), xi)

    def sim_now():
        return float(rows[-1][-1, 0]) if rows else 0.0
    return rows, samples, sim_now


def plot_run(run_dir: Path, rows, fractions, timeline, jump, desc_file) -> list:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    from jumper_analysis.metrics.jump import contact_force_eq15, contact_force_momentum
    from jumper_description.design.description import load_description
    from jumper_sim_node.models.trajectory import Trajectory

    data = np.vstack(rows)
    data = data[np.argsort(data[:, 0], kind='stable')]
    d = load_description(str(desc_file))
    traj = Trajectory.from_stream_rows(
        data, model='prb', case='with', total_mass=d.masses.total,
        corner_mass=d.masses.lumped, gravity=d.environment.gravity,
        eq15_factor=d.tape.length / (d.tape.length + 2.0 * d.corner.l2))
    t = traj.t
    out = []

    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for name in ('z_bottom', 'z_top', 'z_com'):
        ax[0].plot(t, 1e3 * getattr(traj, name), label=name)
    ax[0].set_ylabel('height above ground (mm)')
    ax[0].legend()
    ax[0].set_title('full cycle through the node graph (/jumper/kinematics)')
    if fractions:          # the simulator's own, on its stamped grid (the heaters' law)
        xi = np.array(sorted(fractions))
        ax[1].plot(xi[:, 0], xi[:, 1], label='F1 fraction')
        ax[1].plot(xi[:, 0], xi[:, 2], label='F2 fraction (left and right)')
    ax[1].set_xlabel('sim time (s)')
    ax[1].set_ylabel('transformation fraction')
    marks = {}                         # labels at one sim time (READY_S2 and reset) as one
    xi = np.array(sorted(fractions)) if fractions else np.zeros((0, 3))
    for label, t_request in timeline:
        # a request takes effect at the sim time of its hold, after the latest row the
        # probe had when the answer came: mark where its heater switched on
        col = {'snap': 1, 'reset': 2}.get(label)
        on = np.flatnonzero((xi[:, 0] >= t_request) & (xi[:, col] > 0.0)) if col else []
        t0 = xi[on[0] - 1 if on[0] else 0, 0] if len(on) else t_request
        marks.setdefault(round(t0, 3), []).append(label)
    for t0, labels in marks.items():
        ax[1].axvline(t0, color='0.8', lw=0.8)
        ax[1].text(t0, 1.02, ', '.join(labels), rotation=90, fontsize=7, va='bottom')
    ax[1].legend(loc='center right')
    if timeline:      # the cycle, not the rest after it (sim time starts at the snap's 0)
        ax[1].set_xlim(max(timeline[0][1] - 2.0, float(t[0])), timeline[-1][1] + 2.0)
    fig.tight_layout()
    path = run_dir / 'cycle.png'
    fig.savefig(path, dpi=120)
    plt.close(fig)
    out.append(path)

    if jump:
        t0 = jump['release_time_s']
        t1 = jump['liftoff_time_s']
        sel = (t >= t0 - 0.002) & (t <= t1 + 0.003)
        fig, ax = plt.subplots(figsize=(8, 4.5))
        ax.plot(1e3 * (t[sel] - t0), contact_force_momentum(traj)[sel],
                label='ground force per foot (momentum balance)')
        ax.plot(1e3 * (t[sel] - t0), contact_force_eq15(traj)[sel], label='Eq. 15 R')
        ax.axvline(1e3 * (t1 - t0), color='k', ls='--', lw=0.8, label='liftoff')
        ax.axhline(0.0, color='0.6', lw=0.6)
        ax.set_xlabel('time from snap onset (ms)')
        ax.set_ylabel('force (N)')
        ax.set_title('contact force during the snap')
        ax.legend()
        fig.tight_layout()
        path = run_dir / 'snap_contact_force.png'
        fig.savefig(path, dpi=120)
        plt.close(fig)
        out.append(path)
    return out


def check_graph(graph):
    """The Commander's watchdog: a dead node ends every wait with its output."""
    if graph.dead():
        raise RuntimeError(f'node(s) died: {", ".join(graph.dead())}')


def print_table(jump: dict, ref: dict) -> None:
    print()
    print('jump result (/jumper/jump, start s1: F1 heated until the tape buckles)')
    print(f'{"quantity":<24} {"node graph":>14} {"report twin row":>16}')
    for key in KEYS:
        print(f'{key:<24} {jump[key]:>14.6g} {ref.get(key, float("nan")):>16.6g}')
    print('report twin row = paper-mode snap (released at rest, F1 slack) with gravity, '
          'the same jump_metrics on the same 20 kHz grid')
    print(f'samples received during the snap: {int(jump["snap_samples_received"])} of '
          f'{int(jump["snap_samples_expected"])}')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default=str(REPO / 'out'), help='parent folder of the run')
    parser.add_argument('--timeout', type=float, default=180.0,
                        help='wall seconds allowed for each step of the cycle')
    parser.add_argument('--bags', default=None,
                        help='folder of the bag the run is recorded into (default: the '
                             "repository's bags/)")
    args = parser.parse_args(argv)
    if args.bags is not None:
        global BAGS_DIR
        BAGS_DIR = Path(args.bags)
    try:
        domain, exported = launch.choose_domain()
    except ValueError as exc:
        print(f'demo: error: {exc}', file=sys.stderr)
        return 2
    except launch.LaunchError as exc:
        print(f'demo: refused: {exc}', file=sys.stderr)
        return 1
    run_dir = Path(args.out) / time.strftime('demo-%Y%m%d-%H%M%S')
    run_dir.mkdir(parents=True, exist_ok=True)
    env = G.setup_environment(domain, log_dir=str(run_dir / 'ros_log'))
    how = 'exported' if exported else 'picked: export ROS_DOMAIN_ID to choose'
    print(f'run folder {run_dir} (ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}, {how})', flush=True)
    desc_file = G.write_description(run_dir / 'design.yaml')
    graph = G.Graph(run_dir / 'nodes')
    probe = None
    try:
        probe = G.Probe('demo')
        seen = G.watch(probe)
        rows, fractions, sim_now = collect_run(probe)
        jumper = probe.commander()
        jumper.watchdog = lambda: check_graph(graph)
        G.start_jumper(graph, desc_file, start='s1', case='with')
        print('started: ' + ', '.join(f'{k} (pid {p.pid})' for k, p in graph.procs.items()),
              flush=True)
        jumper.connect(60.0)
        jumper.wait_for('READY_S1', 60.0)
        start_extra_processes(graph, run_dir)
        timeline = []

        def step(what, until):
            mark, snaps = jumper.mark(), jumper.snap_count()
            ans = jumper.snap(wait=False) if what == 'snap' else jumper.reset(wait=False)
            print(f'/jumper/{what}: {ans}', flush=True)
            timeline.append((what, sim_now()))
            for state in until:
                jumper.wait_for(state, args.timeout, since=mark)
                timeline.append((state, sim_now()))
                print(f'  sequencer {state:<11} sim t = {sim_now():8.4f} s', flush=True)
            return mark, snaps

        mark, snaps = step('snap', ('COOLING_F1', 'READY_S2'))
        jump = jumper.wait_jump(snaps, 10.0, since=mark)
        step('reset', ('COOLING_F2', 'READY_S1'))
        ref = G.reference_jump(desc_file, 'with')
        print_table(jump, ref)
        print(f'phases: {" -> ".join(seen["phase"])}')
        (run_dir / 'jump.json').write_text(json.dumps({'graph': jump, 'twin_row': ref},
                                                      indent=2, default=str))
        for path in plot_run(run_dir, list(rows), list(fractions), timeline, jump, desc_file):
            print(f'wrote {path}')
        return 0
    except (AssertionError, RuntimeError, CommanderError) as exc:
        print(f'demo: error: {exc}', file=sys.stderr)
        for key, tail in graph.dead().items():
            print(f'--- {key} output ---\n{tail}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('demo: interrupted', file=sys.stderr)
        return 130
    finally:
        codes = graph.stop_all()
        if probe is not None:
            probe.close()
        print(f'stopped: {codes}')


if __name__ == '__main__':
    sys.exit(main())
