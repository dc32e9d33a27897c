"""Recorder and player against a test publisher with known counts (no simulator needed).

A Probe node publishes known numbers of messages (latched ones before the recorder starts);
the installed recorder records them; the bag is read completely by rosbags AND by the
independent mcap + mcap-ros2-support readers, with counts equal to those published. The
player then replays the bag onto a fresh subscriber.
"""
from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess

import numpy as np
import pytest
from graph import Graph, Probe, Proc, executable, session_domain_id, setup_environment

pytestmark = pytest.mark.integration

N_CLOCK, N_KIN, N_JS = 60, 240, 120
ROWS = 5


@pytest.fixture(scope='module')
def dds(tmp_path_factory):
    """This module's DDS domain (60-74, apart from the node-graph tests' 10-59); the
    session's environment is restored afterwards."""
    saved = dict(os.environ)
    setup_environment(domain_id=session_domain_id(60, 74),
                      log_dir=str(tmp_path_factory.mktemp('ros-log')))
    yield
    os.environ.clear()
    os.environ.update(saved)


def _publish_run(probe):
    """Publishers on the probe: latched /jumper/phase and /jumper/sim/info, reliable /clock,
    /jumper/kinematics and /jumper/joint_states, and one topic outside /jumper."""
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node = probe.node
    pubs = {
        '/jumper/phase': node.create_publisher(String, '/jumper/phase', latched),
        '/jumper/sim/info': node.create_publisher(String, '/jumper/sim/info', latched),
        '/clock': node.create_publisher(Clock, '/clock', 100),
        '/jumper/kinematics': node.create_publisher(Float64MultiArray, '/jumper/kinematics',
                                                    1000),
        '/jumper/joint_states': node.create_publisher(JointState, '/jumper/joint_states', 1000),
        '/not_jumper': node.create_publisher(String, '/not_jumper', 10),
    }
    pubs['/jumper/phase'].publish(String(data='snap'))
    pubs['/jumper/sim/info'].publish(String(data=json.dumps({'model': 'prb', 'case': 'with'})))

    def run():
        m = len(STREAM_FIELDS)
        for i in range(N_KIN):
            if i % (N_KIN // N_CLOCK) == 0:
                c = Clock()
                c.clock.sec, c.clock.nanosec = 0, (i + 1) * 100_000
                pubs['/clock'].publish(c)
            msg = Float64MultiArray()
            msg.layout.dim = [MultiArrayDimension(label='sample', size=ROWS, stride=ROWS * m),
                              MultiArrayDimension(label=','.join(STREAM_FIELDS), size=m,
                                                  stride=m)]
            msg.data = (np.arange(ROWS * m, dtype=float) + i * ROWS * m).tolist()
            pubs['/jumper/kinematics'].publish(msg)
            if i % 2 == 0:
                js = JointState()
                js.header.stamp.sec, js.header.stamp.nanosec = 0, (i + 1) * 100_000 + 7
                js.name = ['corner_bottom', 'corner_top']
                js.position, js.velocity, js.effort = [0.1 * i, 0.2], [0.0, 0.0], [0.0, 0.0]
                pubs['/jumper/joint_states'].publish(js)
            if i % 50 == 0:
                pubs['/not_jumper'].publish(String(data='x'))
        from rclpy.duration import Duration
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
    return pubs, run


EXPECTED = {'/jumper/phase': 1, '/jumper/sim/info': 1, '/clock': N_CLOCK,
            '/jumper/kinematics': N_KIN, '/jumper/joint_states': N_JS}


def _record(tmp_path, stop_with):
    from jumper_analysis.bags import read as bag_io
    out = tmp_path / 'bags'
    with Graph(tmp_path / 'logs') as g, Probe('pub') as probe:
        pubs, run = _publish_run(probe)
        rec = g.start('recorder', {'output_dir': str(out), 'label': 'known'},
                      package='jumper_analysis', exe='recorder')
        probe.wait_for(lambda: all(p.get_subscription_count() >= 1 for k, p in pubs.items()
                                   if k != '/not_jumper') or not rec.alive(), 30,
                       'the recorder to subscribe every /jumper topic and /clock')
        assert rec.alive(), rec.output()
        run()
        if stop_with == 'service':
            assert probe.trigger('/jumper/recorder/stop').success
            rc = rec.popen.wait(timeout=30)
        elif stop_with == 'sigterm':
            os.killpg(rec.pid, signal.SIGTERM)
            rc = rec.popen.wait(timeout=30)
        else:
            rc = g.stop('recorder', timeout=30)
        text = rec.log_path.read_text()
    assert rc == 0, text
    bags = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(bags) == 1 and bags[0].name.endswith('_known')
    assert f'bag: {bags[0]}' in text
    return bags[0], bag_io


@pytest.mark.parametrize('stop_with', ['service', 'sigint', 'sigterm'])
def test_recorder_counts_both_readers(installed, dds, tmp_path, stop_with):
    path, bag_io = _record(tmp_path, stop_with)
    bag = bag_io.open_bag(path)
    assert bag.counts == EXPECTED
    assert bag_io.mcap_counts(path) == EXPECTED
    # offered QoS stored: the latched topics are transient local, the stream is not
    assert bag_io.from_rosbags_qos(bag.topics['/jumper/phase'].qos[0]).transient_local
    assert not bag_io.from_rosbags_qos(bag.topics['/jumper/kinematics'].qos[0]).transient_local
    # message times: header stamps where there is a header, else the latest /clock; monotone
    times = {}
    for topic, _type, t, _raw in bag_io.read_messages(path):
        times.setdefault(topic, []).append(t)
    for topic, ts in times.items():
        assert all(b >= a for a, b in itertools.pairwise(ts)), topic
    js = [t for t, _m in bag_io.series(path, '/jumper/joint_states')]
    assert js == [(i + 1) * 100_000 + 7 for i in range(0, N_KIN, 2)]
    assert max(times['/jumper/kinematics']) == max(times['/clock'])
    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    rows = bag_io.kinematics_rows(path, STREAM_FIELDS)
    assert rows.shape == (N_KIN * ROWS, 12)
    np.testing.assert_array_equal(rows.reshape(-1), np.arange(rows.size, dtype=float))


def test_recorder_unwritable_output_is_one_line_exit_2(installed, dds, tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    with Graph(tmp_path / 'logs') as g:
        rec = g.start('recorder', {'output_dir': str(blocker / 'bags')},
                      package='jumper_analysis', exe='recorder')
        rc = rec.popen.wait(timeout=60)
        text = rec.output()
    assert rc == 2, text
    err = [ln for ln in text.splitlines() if 'error' in ln]
    assert len(err) == 1 and str(blocker) in err[0] and 'Traceback' not in text


@pytest.mark.parametrize('param', [{'compression': 'lz5'}, {'split_size_mb': -1.0},
                                   {'chunk_interval_s': -0.5}])
def test_recorder_bad_parameter_is_one_line_exit_2(installed, dds, tmp_path, param):
    with Graph(tmp_path / 'logs') as g:
        rec = g.start('recorder', {'output_dir': str(tmp_path / 'bags'), **param},
                      package='jumper_analysis', exe='recorder')
        rc = rec.popen.wait(timeout=60)
        text = rec.output()
    assert rc == 2, text
    err = [ln for ln in text.splitlines() if 'error' in ln]
    assert len(err) == 1 and next(iter(param)) in err[0] and 'Traceback' not in text
    assert not (tmp_path / 'bags').exists()            # refused before anything was made


def test_player_replays_counts_and_clock(installed, dds, tmp_path):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, String
    path, bag_io = _record(tmp_path, 'service')
    with Graph(tmp_path / 'logs2') as g, Probe('sink') as probe:
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        got = {
            '/clock': probe.collect('/clock', Clock, 1000,
                                    lambda m: m.clock.sec * 10**9 + m.clock.nanosec),
            '/jumper/kinematics': probe.collect('/jumper/kinematics', Float64MultiArray, 1000),
            '/jumper/joint_states': probe.collect('/jumper/joint_states', JointState, 1000),
            '/jumper/phase': probe.collect('/jumper/phase', String, latched),
            # every replayed topic needs a subscriber: --wait-for-subscribers fails else
            '/jumper/sim/info': probe.collect('/jumper/sim/info', String, latched),
        }
        # the wait ends when every topic has its subscriber: 30 s is only the bound (3 s
        # failed a fresh clone's run on a loaded machine, the probe's four subscriptions
        # not yet discovered)
        pl = Proc('player', [str(executable('jumper_analysis', 'player')), str(path),
                             '--rate', '1', '--wait-for-subscribers', '30'],
                  g.log_dir / 'player.log')
        g.procs['player'] = pl
        rc = pl.popen.wait(timeout=60)
        assert rc == 0, pl.output()
        probe.wait_for(lambda: len(got['/jumper/kinematics']) >= N_KIN
                       and len(got['/jumper/joint_states']) >= N_JS
                       and len(got['/jumper/phase']) >= 1, 10, 'the replayed messages')
    assert len(got['/jumper/kinematics']) == N_KIN
    assert len(got['/jumper/joint_states']) == N_JS
    assert got['/jumper/phase'][-1].data == 'snap'
    clock = got['/clock']
    assert all(b >= a for a, b in itertools.pairwise(clock))
    assert clock[-1] == bag_io.open_bag(path).end_ns
    assert [m.header.stamp.nanosec for m in got['/jumper/joint_states']] == \
        [(i + 1) * 100_000 + 7 for i in range(0, N_KIN, 2)]


def test_recorder_full_disk_keeps_a_readable_bag(installed, dds, tmp_path):
    """A file-size limit (ulimit -f: writes beyond it fail with EFBIG, as on a full disk)
    hits the recorder mid-run: it logs one error, stops writing, and the bag it closes is
    read completely by both readers with counts equal to its metadata."""
    from rclpy.duration import Duration
    from std_msgs.msg import Float64MultiArray

    from jumper_analysis.bags import read as bag_io
    out = tmp_path / 'bags'
    exe = executable('jumper_analysis', 'recorder')
    with Graph(tmp_path / 'logs') as g, Probe('pub_full') as probe:
        pub = probe.node.create_publisher(Float64MultiArray, '/jumper/kinematics', 1000)
        # 2,600,000 bytes: the limit falls between the second and third 1 MiB MCAP chunk
        rec = Proc('recorder', ['bash', '-c', f'ulimit -f 2540 && exec {exe} --ros-args '
                                f'-p output_dir:={out} -p label:=full'],
                   g.log_dir / 'recorder.log')
        g.procs['recorder'] = rec
        probe.wait_for(lambda: pub.get_subscription_count() >= 1 or not rec.alive(), 30,
                       'the recorder')
        msg = Float64MultiArray(data=[0.25] * 480)      # ~3.9 kB
        sent = 0
        while rec.alive() and sent < 2000:            # ~7.7 MB offered
            pub.publish(msg)
            sent += 1
            if sent % 100 == 0:
                pub.wait_for_all_acked(Duration(seconds=10))
        rc = rec.popen.wait(timeout=60)
        text = rec.output()
    assert rc == 1, text
    errors = [ln for ln in text.splitlines() if ln.startswith('recorder: error:')]
    assert len(errors) == 1 and 'write failed' in errors[0], text
    bag = next(p for p in out.iterdir() if p.is_dir())
    counts = bag_io.open_bag(bag).counts          # validated against metadata.yaml
    assert bag_io.mcap_counts(bag) == counts
    # what the limit left of the run: every complete chunk, i.e. all that fits in the limit
    # but at most one chunk (1 MiB, or less: a chunk also closes each chunk_interval_s) of
    # ~3.9 kB records, less the file's own records (a fresh clone's run kept exactly 400:
    # the floor of 400 < n this asserted before was one short of the arithmetic)
    floor = (2540 * 1024 - 1024 * 1024) // 3_900 - 10
    assert floor <= counts['/jumper/kinematics'] < sent


def test_demo_recording_hook(installed, dds, tmp_path, capsys):
    """scripts/demo.py's hook: starts the recorder in a Graph, returns once it has matched
    every topic (so nothing published afterwards is missed), prints the bag's path."""
    from jumper_analysis.bags import read as bag_io
    from jumper_analysis.bags.recorder import demo_recording
    with Graph(tmp_path / 'logs') as g, Probe('pub_demo') as probe:
        _pubs, run = _publish_run(probe)
        path = demo_recording(g, tmp_path, output_dir=str(tmp_path / 'bags'))
        assert f'recording the run to bag {path}' in capsys.readouterr().out
        run()
        assert g.stop('recorder', timeout=30) == 0
    assert bag_io.open_bag(path).counts == EXPECTED


# ---------------------------------------------------------------- killed recorder, player

def _snap_stream(probe):
    """Publishers of the paper snap as the simulator streams it (latched /jumper/sim/info,
    /clock and 10-row /jumper/kinematics), and the Trajectory they carry."""
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

    from jumper_description.design.description import load_description
    from jumper_sim_node.models.prb.snap import simulate_snap
    from jumper_sim_node.models.trajectory import STREAM_FIELDS
    desc = load_description()
    traj = simulate_snap(desc, 'with', gravity=desc.environment.gravity,
                         sample_rate_hz=20000.0).trajectory
    node = probe.node
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = {'info': node.create_publisher(String, '/jumper/sim/info', latched),
            'clock': node.create_publisher(Clock, '/clock', 100),
            'kin': node.create_publisher(Float64MultiArray, '/jumper/kinematics', 1000)}
    pubs['info'].publish(String(data=json.dumps({
        'model': 'prb', 'case': 'with', 'release_time_s': 0.0,
        'gravity_m_s2': desc.environment.gravity, 'total_mass_kg': desc.masses.total,
        'corner_mass_kg': desc.masses.lumped, 'eq15_factor': desc.eq15_factor})))
    rows = traj.stream_rows()
    m = len(STREAM_FIELDS)

    def run():
        from rclpy.duration import Duration
        for i in range(0, len(rows), 10):
            block = rows[i:i + 10]
            c = Clock()
            c.clock.sec, c.clock.nanosec = divmod(round(block[-1, 0] * 1e9), 10**9)
            pubs['clock'].publish(c)
            msg = Float64MultiArray()
            msg.layout.dim = [MultiArrayDimension(label='sample', size=len(block),
                                                  stride=len(block) * m),
                              MultiArrayDimension(label=','.join(STREAM_FIELDS), size=m,
                                                  stride=m)]
            msg.data = block.reshape(-1).tolist()
            pubs['kin'].publish(msg)
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
        return -(-len(rows) // 10)
    return pubs, run, traj


def _installed(exe, *args, timeout=120):
    p = subprocess.run([str(executable('jumper_analysis', exe)), *map(str, args)],
                       capture_output=True, text=True, timeout=timeout, check=False)
    return p.returncode, p.stdout, p.stderr


def test_sigkilled_recording_is_recovered_and_analysed(installed, dds, tmp_path):
    """SIGKILL mid-run (the publisher still up; zstd chunks): no metadata.yaml,
    analyze_bag refuses;
    bag_info --recover rebuilds the bag from the closed chunks with one line on the loss;
    analyze_bag then gives the snap's liftoff as the analysis core does on the same rows (the
    stream ends before a landing: the paper's reading, the jump not known yet)."""
    from jumper_analysis.bags import mcap_scan
    from jumper_analysis.bags import read as bag_io
    from jumper_analysis.metrics.jump import jump_metrics
    out = tmp_path / 'bags'
    with Graph(tmp_path / 'logs') as g, Probe('pub_kill') as probe:
        pubs, run, traj = _snap_stream(probe)
        rec = g.start('recorder', {'output_dir': str(out), 'label': 'killed',
                                   'chunk_interval_s': 0.05, 'compression': 'zstd'},
                      package='jumper_analysis', exe='recorder')
        probe.wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())
                       or not rec.alive(), 30, 'the recorder to subscribe')
        n_kin = run()
        bag = next(out.iterdir())
        mcap = bag / f'{bag.name}.mcap'

        def on_disk():     # kinematics messages in the chunks the recorder closed
            if not mcap.is_file():
                return 0
            s = mcap_scan.scan(mcap, strict=False)
            return s.counts.get(bag_io.KINEMATICS_TOPIC, 0) >= n_kin
        probe.wait_for(lambda: on_disk() or not rec.alive(), 30,
                       'the recorder to close a chunk with every snap message')
        assert rec.alive(), rec.output()
        os.killpg(rec.pid, signal.SIGKILL)
        assert rec.popen.wait(timeout=30) == -signal.SIGKILL
    assert not (bag / 'metadata.yaml').exists()
    rc, _o, err = _installed('analyze_bag', bag)
    assert rc == 2 and 'metadata.yaml' in err
    rc, o, err = _installed('bag_info', '--recover', bag)
    assert rc == 0, err
    lines = o.strip().splitlines()
    assert len(lines) == 1 and 'recovered' in lines[0] and 'lost' in lines[0]
    counts = bag_io.open_bag(bag).counts
    assert counts[bag_io.KINEMATICS_TOPIC] >= n_kin and counts['/jumper/sim/info'] == 1
    assert bag_io.mcap_counts(bag) == counts
    assert bag_io.open_bag(bag).compression == ('zstd',)  # rewritten as recorded
    rc, o, err = _installed('analyze_bag', bag, '--json')
    assert rc == 0, err
    data = json.loads(o)
    assert data['result'] is None and any('before the snap' in n for n in data['notes'])
    got = data['paper_liftoff']
    ref = jump_metrics(traj).as_dict()
    for k in ('liftoff_time_s', 'vertical_ke_j', 'jump_height_eq17_m'):
        assert got[k] == pytest.approx(ref[k], rel=1e-12)


def _small_bag(tmp_path):
    from jumper_analysis.bags import read as bag_io
    from jumper_analysis.bags import write as bag_write
    from jumper_description.design.description import load_description
    from jumper_sim_node.models.prb.snap import simulate_snap
    desc = load_description()
    traj = simulate_snap(desc, 'with', sample_rate_hz=20000.0).trajectory
    path = tmp_path / 'small'
    counts = bag_write.write_trajectory_bag(path, traj, {'model': 'prb'}, rows_per_msg=10)
    return path, counts, bag_io.open_bag(path)


def test_player_wait_for_subscribers_times_out_with_one_line(installed, dds, tmp_path):
    path, _counts, _bag = _small_bag(tmp_path)
    with Graph(tmp_path / 'logs') as g:
        pl = Proc('player', [str(executable('jumper_analysis', 'player')), str(path),
                             '--wait-for-subscribers', '0.5'], g.log_dir / 'player.log')
        g.procs['player'] = pl
        rc = pl.popen.wait(timeout=60)
        text = pl.output()
    assert rc == 1, text
    err = [ln for ln in text.splitlines() if 'error' in ln]
    assert len(err) == 1 and 'no subscriber after 0.5 s' in err[0], text
    assert 'replayed' not in text


def test_player_start_paused_resume_and_offset(installed, dds, tmp_path):
    """--start-paused publishes nothing until /jumper/player/resume; --start-offset skips
    the messages before it; pause/resume answer like rosbag2's."""
    from std_msgs.msg import Float64MultiArray
    path, counts, bag = _small_bag(tmp_path)
    times = [t for t, _raw in
             bag_io_kept(path, '/jumper/kinematics')]
    offset_ns = times[len(times) // 2] - bag.start_ns
    with Graph(tmp_path / 'logs') as g, Probe('sink_pause') as probe:
        got = probe.collect('/jumper/kinematics', Float64MultiArray, 1000)
        pl = Proc('player', [str(executable('jumper_analysis', 'player')), str(path),
                             '--rate', '0', '--start-paused', '--topics', '/jumper/kinematics',
                             '--start-offset', f'{offset_ns * 1e-9:.9f}',
                             '--wait-for-subscribers', '10'], g.log_dir / 'player.log')
        g.procs['player'] = pl
        # pause is idempotent (it answers 'already paused'): resent if a response is lost
        first = probe.trigger('/jumper/player/pause', timeout=30, resend_after=5.0)
        assert not first.success and 'already' in first.message      # it starts paused
        assert got == [] and pl.alive()
        assert probe.trigger('/jumper/player/resume').success
        rc = pl.popen.wait(timeout=60)
        assert rc == 0, pl.output()
        expected = sum(1 for t in times if t >= bag.start_ns + offset_ns)
        probe.wait_for(lambda: len(got) >= expected, 10, 'the replayed messages')
    assert len(got) == expected < counts['/jumper/kinematics']


def bag_io_kept(path, topic):
    from jumper_analysis.bags import read as bag_io
    return bag_io.open_bag(path, keep=[topic]).messages[topic]
