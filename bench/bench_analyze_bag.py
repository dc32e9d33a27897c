#!/usr/bin/env python3
"""analyze_bag speed on generated bags of the demo's size (~11 MB) and of a long run
(~150 MB), and what one pass costs against the old five-pass reading.

The bags are written with ``jumper_analysis.bags.write.BagWriter`` from the PRB full cycle
(``run_full_cycle``, default design: snap, hops, reset; 27.6 s of sim time) streamed as
the simulator does (one tick = /clock, 40 rows of /jumper/kinematics, per driver state +
fraction; and on the simulator's visualisation grid, ``sim_outputs.grid_select`` with its
defaults, the messages ``sim_outputs`` builds: /jumper/joint_states, /jumper/samples, the
three /jumper/<driver>/extension and /jumper/markers at ``--marker-rate-hz``, default 10 as
in the demo's graph), cycles back to back until the file has the size asked.
Prints: bag size and message count, wall time of ``analyze_bag --json`` as a process
(best of 3; wall and CPU) and with ``--plots``, and the goals (<= 2 s, <= 15 s).
Before the one-pass reading (5 reads of the bag, 12 with --plots; measured on this
generator's 12.6 MB bag): 4.4 s --json, 9.4 s --plots.

    python bench/bench_analyze_bag.py [--sizes-mb 11 150] [--marker-rate-hz 10] [--keep DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = [str(REPO / 'src' / p) for p in ('jumper_analysis', 'jumper_sim_node',
                                       'jumper_description', 'jumper_actuation')]
sys.path[:0] = SRC

ROWS_PER_MSG = 40
DRIVERS = ('f1', 'f2_left', 'f2_right')


def full_cycle():
    """(history dict, CycleResult) of the default design's full cycle."""
    from jumper_description.design.description import load_description
    from jumper_sim_node.cycle.runner import run_full_cycle
    desc = load_description()
    res = run_full_cycle(desc)
    return res.history, res, desc


def grid_messages(history, desc, marker_rate_hz: float):
    """[(row index, [(topic, type, CDR bytes), ...])] of the simulator's visualisation grid
    over one cycle: the messages sim_outputs builds, serialized by rclpy."""
    from rclpy.serialization import serialize_message

    from jumper_sim_node.cycle.samples import SAMPLE_FIELDS, new_sample
    from jumper_sim_node.models.prb.kinematics import Geometry
    from jumper_sim_node.node import outputs as so
    cols = [history[f] for f in SAMPLE_FIELDS]
    samples = [new_sample(v) for v in zip(*cols)]
    from jumper_sim_node.node.sim_node import PARAMS
    defaults = {p.name: p.default for p in PARAMS}
    grid = so.VizGrid(defaults['viz_period_s'], defaults['viz_rest_period_s'],
                      defaults['viz_flight_period_s'], marker_rate_hz,
                      extension_rate_hz=defaults['extension_rate_hz'])
    frames = so.MarkerFrames(Geometry.from_description(desc))
    out = []
    for i, marked, extended in grid.select(samples, 0.0):
        s = samples[i]
        msgs = [(topic, 'visualization_msgs/msg/MarkerArray' if topic == '/jumper/markers'
                 else 'sensor_msgs/msg/JointState', serialize_message(m))
                for topic, m in so.grid_messages(s, s.t, desc, (s.xi1, s.xi2), frames,
                                                 marked, extended)]
        out.append((i, msgs))
    return out


def write_bag(path, history, res, desc, target_mb: float, marker_rate_hz: float) -> dict:
    """A bag of full cycles back to back, streamed like the simulator, cut once its file
    reaches ``target_mb`` (the first cycle's snap comes early, so any size holds it)."""
    import numpy as np

    from jumper_analysis.bags import read as bag_io
    from jumper_analysis.bags import write as bag_write
    from jumper_analysis.bags.read import QosSpec, serialize, to_rosbags_qos
    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    w = bag_write.BagWriter(path, ballast=False)
    rel = [to_rosbags_qos(QosSpec(depth=1000))]
    latched = [to_rosbags_qos(QosSpec(depth=1, durability=1))]
    c = {'/clock': w.add('/clock', 'rosgraph_msgs/msg/Clock', rel),
         'info': w.add(bag_io.SIM_INFO_TOPIC, 'std_msgs/msg/String', latched),
         'phase': w.add('/jumper/phase', 'std_msgs/msg/String', latched),
         'kin': w.add(bag_io.KINEMATICS_TOPIC, 'std_msgs/msg/Float64MultiArray', rel)}
    for d in DRIVERS:
        c[f'{d}/state'] = w.add(f'/jumper/{d}/state', 'sensor_msgs/msg/JointState', rel)
        c[f'{d}/fraction'] = w.add(f'/jumper/{d}/fraction', 'std_msgs/msg/Float64', rel)
    grid = grid_messages(history, desc, marker_rate_hz)
    for topic, kind, _raw in {m[0]: m for _i, msgs in grid for m in msgs}.values():
        c[topic] = w.add(topic, kind, rel)
    f64 = bag_io.typestore().types['std_msgs/msg/Float64']
    t_cycle = float(history['t'][-1])
    rows1 = np.column_stack([np.asarray(history[f], dtype=float) for f in STREAM_FIELDS])
    onset = next(e['t'] for e in res.events if e['name'] == 'snap_onset')
    info = {'model': 'prb', 'case': 'with', 'start': 's1', 'description': desc.source,
            'total_mass_kg': desc.masses.total, 'corner_mass_kg': desc.masses.lumped,
            'gravity_m_s2': desc.environment.gravity, 'eq15_factor': desc.eq15_factor,
            'release_time_s': onset, 'stream_fields': list(STREAM_FIELDS)}
    w.write(c['info'], 0, serialize(bag_write.string_msg(json.dumps(info)),
                                    'std_msgs/msg/String'))
    phases = list(res.phases)
    target = target_mb * 1e6
    for k in range(10**6):
        if w.bytes_written >= target:
            break
        off = k * (t_cycle + 0.01)
        rows = rows1.copy()
        rows[:, 0] += off
        for name, t in phases:
            w.write(c['phase'], round((t + off) * 1e9),
                    serialize(bag_write.string_msg(name), 'std_msgs/msg/String'))
        g = 0
        for i in range(0, len(rows), ROWS_PER_MSG):
            if w.bytes_written >= target:
                break
            j = min(i + ROWS_PER_MSG, len(rows)) - 1
            t_ns = round(rows[j, 0] * 1e9)
            w.write(c['/clock'], t_ns, serialize(bag_write.clock_msg(t_ns),
                                                 'rosgraph_msgs/msg/Clock'))
            w.write(c['kin'], t_ns, serialize(bag_write.float64_multiarray(
                rows[i:j + 1], STREAM_FIELDS), 'std_msgs/msg/Float64MultiArray'))
            # the grid samples of this tick (header stamps those of cycle 1: serialized
            # once; the bench times reading, the stamps are not analysed)
            while g < len(grid) and grid[g][0] <= j:
                for topic, _kind, raw in grid[g][1]:
                    w.write(c[topic], t_ns, raw)
                g += 1
            for d, key, xi in (('f1', 'x1', 'xi1'), ('f2_left', 'x2', 'xi2'),
                               ('f2_right', 'x2', 'xi2')):
                w.write(c[f'{d}/state'], t_ns, serialize(bag_write.joint_state_msg(
                    t_ns, [d], [float(history[key][j])]), 'sensor_msgs/msg/JointState'))
                w.write(c[f'{d}/fraction'], t_ns,
                        serialize(f64(data=float(history[xi][j])), 'std_msgs/msg/Float64'))
    return w.close()


def du(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob('*') if f.is_file())


def run_cli(args, repeat=3) -> tuple[float, float, str]:
    """Best of ``repeat`` runs of analyze_bag as a process: (wall s, CPU s, stdout). The
    CPU time (user + sys of the child) is the figure that a shared machine disturbs less."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(SRC + [env.get('PYTHONPATH', '')])
    best = None
    for _ in range(repeat):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, '-m', 'jumper_analysis.bags.analyze', *args],
                           capture_output=True, text=True, env=env, check=False)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode != 0:
            raise SystemExit(f'analyze_bag failed: {p.stderr.strip()}')
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        if best is None or wall < best[0]:
            best = (wall, cpu, p.stdout)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--sizes-mb', type=float, nargs=2, default=(11.0, 150.0),
                    metavar=('DEMO', 'LONG'), help='bag sizes (default 11 150)')
    ap.add_argument('--marker-rate-hz', type=float, default=10.0,
                    help='sim-time rate of /jumper/markers in the bags (default 10, as the '
                    "demo's graph runs; the simulator's default is 4000)")
    ap.add_argument('--keep', metavar='DIR', help='write the bags into DIR and keep them')
    args = ap.parse_args()
    t0 = time.perf_counter()
    history, res, desc = full_cycle()
    print(f'full cycle simulated in {time.perf_counter() - t0:.1f} s '
          f'({len(history["t"])} samples, {history["t"][-1]:.1f} s of sim time)')
    with tempfile.TemporaryDirectory(prefix='bench-analyze-') as tmp:
        root = Path(args.keep) if args.keep else Path(tmp)
        for label, mb, goal in (('demo-size', args.sizes_mb[0], 2.0),
                                ('long', args.sizes_mb[1], 15.0)):
            path = root / f'bench_{label}_{mb:g}MB'
            if not path.exists():
                t0 = time.perf_counter()
                counts = write_bag(path, history, res, desc, mb, args.marker_rate_hz)
                print(f'{label}: wrote {sum(counts.values())} messages in '
                      f'{time.perf_counter() - t0:.1f} s')
            size = du(path) / 1e6
            wall, cpu, out = run_cli([str(path), '--json'])
            data = json.loads(out)
            print(f'{label}: {size:.1f} MB, {sum(data["counts"].values())} messages, '
                  f'{data["samples"]} samples: analyze_bag --json {wall:.2f} s wall, '
                  f'{cpu:.2f} s CPU (goal <= {goal:.0f} s: '
                  f'{"met" if wall <= goal else "NOT met"}; load average '
                  f'{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)')
            with tempfile.TemporaryDirectory() as plots:
                wall, cpu, _ = run_cli([str(path), '--plots', plots], repeat=1)
            print(f'{label}: analyze_bag --plots {wall:.2f} s wall, {cpu:.2f} s CPU')
    return 0


if __name__ == '__main__':
    sys.exit(main())
