"""Bag I/O and offline analysis without DDS: synthetic trajectories written with rosbags, read
back by rosbags AND the independent mcap readers, analysed by analyze_bag."""
from __future__ import annotations

import errno
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jumper_actuation.protocol.info import SimInfo
from jumper_analysis.bags import analyze as analyze_bag
from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import write as bag_write
from jumper_analysis.bags.read import BagError
from jumper_analysis.metrics.jump import jump_metrics
from jumper_description.design.description import load_description
from jumper_sim_node.models.trajectory import STREAM_FIELDS, Trajectory

W = 2 * math.pi * 40.0     # rad/s: a_com = A cos(W t) crosses zero at t = pi / (2 W)
A = 300.0                  # m/s^2
DT = 5e-5                  # 20 kHz


def synthetic_traj(n=400, gravity=0.0) -> Trajectory:
    """Closed-form kinematics: a_com = A cos(W t) - g, so the momentum-balance force
    M (a_com + g) / 2 crosses zero at t = pi / (2 W) and v_com = A/W sin(W t) - g t."""
    d = load_description()
    t = np.arange(n) * DT
    a = A * np.cos(W * t) - gravity
    v = A / W * np.sin(W * t) - gravity * t
    z = A / W**2 * (1 - np.cos(W * t)) - 0.5 * gravity * t * t
    ke = 0.5 * d.masses.total * v * v * 1.25   # 25 % internal vibration on top
    b, l2 = d.tape.length, d.corner.l2
    return Trajectory(model='prb', case='with', t=t, contact=t < math.pi / (2 * W),
                      z_bottom=0 * z, v_bottom=0 * v, a_bottom=0.5 * a,
                      z_top=2 * z, v_top=2 * v, a_top=1.5 * a,
                      z_com=z, v_com=v, a_com=a, ke_vertical=ke,
                      total_mass=d.masses.total, corner_mass=d.masses.lumped,
                      gravity=gravity, eq15_factor=b / (b + 2 * l2))


INFO = {'model': 'prb', 'case': 'with', 'release_time_s': 0.0, 'gravity_m_s2': 0.0}


@pytest.fixture()
def bag(tmp_path):
    traj = synthetic_traj()
    jump = jump_metrics(traj).as_dict()
    live = {k: jump[k] for k in analyze_bag.JUMP_KEYS}
    live['model'] = 'prb'
    path = tmp_path / 'run'
    counts = bag_write.write_trajectory_bag(path, traj, INFO, rows_per_msg=10, jump=live)
    return path, counts, traj


def test_written_counts_read_by_both_readers(bag):
    path, counts, traj = bag
    assert counts == {'/clock': 40, '/jumper/sim/info': 1, '/jumper/kinematics': 40,
                      '/jumper/jump': 1}
    assert bag_io.open_bag(path).counts == counts
    assert bag_io.mcap_counts(path) == counts
    rows = bag_io.kinematics_rows(path, STREAM_FIELDS)
    np.testing.assert_array_equal(rows, traj.stream_rows())


def test_offered_qos_stored(bag):
    path, _, _ = bag
    topics = bag_io.open_bag(path).topics
    qos = bag_io.from_rosbags_qos(topics['/jumper/jump'].qos[0])
    assert qos.transient_local and not qos.best_effort
    assert not bag_io.from_rosbags_qos(topics['/jumper/kinematics'].qos[0]).transient_local


def test_analyze_equals_core_and_closed_form(bag):
    """Gravity 0 (Eq. 4's dynamics): no jump ever lands, so the analysis gives the paper's
    liftoff only, with the note; it is the core's and the closed form's."""
    path, _, traj = bag
    out = analyze_bag.analyze(path)
    assert out['result'] is None and any('gravity 0' in n for n in out['notes'])
    ref = jump_metrics(traj).as_dict()
    for k in analyze_bag.JUMP_KEYS:
        assert out['paper_liftoff'][k] == pytest.approx(ref[k], abs=1e-12)
    assert out['max_abs_diff'] <= 1e-9
    out['result'] = out['paper_liftoff']
    # closed form: liftoff at pi/(2W), v_com = A/W there; linear interpolation between
    # samples of a cosine: error <= (A W^2 DT^2 / 8) / |a'| ~ W DT^2 / 8 in time
    assert out['result']['liftoff_time_s'] == pytest.approx(math.pi / (2 * W), abs=W * DT**2)
    v = A / W
    assert out['result']['jump_height_com_m'] == pytest.approx(v * v / (2 * 9.81), rel=1e-5)


def test_cli_json_and_plots(bag, tmp_path, capsys):
    """--json with --plots: the JSON's jump metrics are the core's on the recorded
    trajectory, and every figure is a real picture (decoded, its size, ink in the middle)."""
    from PIL import Image
    path, _, traj = bag
    plots = tmp_path / 'plots'
    assert analyze_bag.main([str(path), '--json', '--plots', str(plots)]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = jump_metrics(traj)
    for key in ('vertical_ke_j', 'jump_height_eq17_m', 'transition_time_s'):
        assert data['paper_liftoff'][key] == pytest.approx(getattr(ref, key), rel=1e-9), key
    names = sorted(p.name for p in plots.glob('*.png'))
    assert names == ['actuators.png', 'contact_force.png', 'corner_rotations.png',
                     'energy_split.png', 'feet.png']
    for n in names:
        with Image.open(plots / n) as im:
            im.load()
            w, h = im.size
            assert w >= 400 and h >= 300, n
            middle = im.convert('L').crop((w // 4, h // 4, 3 * w // 4, 3 * h // 4))
            lo, hi = middle.getextrema()
            assert hi - lo > 100, f'{n}: no data drawn in the middle of the figure'


def _cli(path):
    """analyze_bag as a process: (rc, stdout, stderr). Proves the no-rclpy path too."""
    code = ('import sys, jumper_analysis.bags.analyze as a; rc = a.main(sys.argv[1:]); '
            'assert "rclpy" not in sys.modules; sys.exit(rc)')
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(sys.path)
    p = subprocess.run([sys.executable, '-c', code, str(path), '--json'], check=False,
                       capture_output=True,
                       text=True, env=env, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_cli_process_json_without_rclpy(bag):
    path, _, traj = bag
    rc, out, err = _cli(path)
    assert rc == 0, err
    data = json.loads(out)
    assert data['paper_liftoff']['vertical_ke_j'] == pytest.approx(
        jump_metrics(traj).vertical_ke_j, abs=1e-12)


def test_truncated_bag_is_refused_naming_the_file(bag):
    path, _, _ = bag
    mcap = next(path.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError) as e:
        bag_io.open_bag(path)
    assert str(mcap) in str(e.value) and '\n' not in str(e.value)
    rc, out, err = _cli(path)
    assert rc == 2 and out == ''
    assert err.count('\n') == 1 and str(mcap) in err and 'Traceback' not in err


@pytest.mark.parametrize('where', ['header', 'schema', 'data', 'summary', 'footer'])
def test_garbled_bag_is_refused(bag, where):
    path, _, _ = bag
    mcap = next(path.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    mid = {'header': 8, 'schema': 500, 'data': len(data) // 2, 'summary': len(data) - 500,
           'footer': len(data) - 40}[where]
    data[mid:mid + 64] = b'\xff' * 64
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagError, match=str(mcap)):
        analyze_bag.analyze(path)


def test_missing_metadata_is_refused(bag):
    path, _, _ = bag
    (path / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match=r'metadata\.yaml'):
        bag_io.open_bag(path)


def test_count_mismatch_with_metadata_is_refused(bag):
    path, _, _ = bag
    meta = path / 'metadata.yaml'
    text = meta.read_text()
    assert 'message_count: 40' in text
    meta.write_text(text.replace('message_count: 40', 'message_count: 41', 1))
    with pytest.raises(BagError, match=r'disagree with metadata\.yaml'):
        analyze_bag.analyze(path)
    rc, out, err = _cli(path)
    assert rc == 2 and out == '' and 'disagree' in err


class _FullDisk:
    """File proxy that fails with ENOSPC once ``limit`` bytes went through it."""

    def __init__(self, inner, limit):
        self._inner, self._left = inner, limit

    def write(self, b):
        if len(b) > self._left:
            raise OSError(errno.ENOSPC, 'No space left on device')
        self._left -= len(b)
        return self._inner.write(b)

    def __getattr__(self, name):
        return getattr(self._inner, name)


def test_full_disk_mid_run_leaves_a_readable_consistent_bag(tmp_path):
    path = tmp_path / 'full'
    w = bag_write.BagWriter(path)
    conn = w.add(bag_io.KINEMATICS_TOPIC, 'std_msgs/msg/Float64MultiArray',
                 [bag_io.to_rosbags_qos(bag_io.QosSpec())])
    w.storage.bio = _FullDisk(w.storage.bio, 3 * 2**20 + 12345)    # the file fills up
    raw = bag_io.serialize(bag_write.float64_multiarray(np.ones((100, len(STREAM_FIELDS))),
                                                     STREAM_FIELDS),
                           'std_msgs/msg/Float64MultiArray')
    written = 0
    with pytest.raises(OSError):
        for i in range(10000):
            w.write(conn, i * 1000, raw)
            written += 1
    w.write(conn, 10**12, raw)       # after the failure: ignored, no exception
    counts = w.close()
    n = counts[bag_io.KINEMATICS_TOPIC]
    assert 0 < n < written           # the messages of the chunk in flight are lost
    assert bag_io.open_bag(path).counts == counts
    assert bag_io.mcap_counts(path) == counts
    assert not (path / bag_io.BALLAST_NAME).exists()


def test_unwritable_output_directory(tmp_path):
    """An output directory that exists but cannot be written: one BagError line naming
    it. Permission bits do not stop root, so where they are not enforced the directory is
    /proc/self, which the kernel refuses to anyone; elsewhere a chmod 0500 directory."""
    ro = tmp_path / 'ro'
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            ro = Path('/proc/self')
            assert ro.is_dir() and not os.access(ro, os.W_OK)
        with pytest.raises(BagError, match='not writable') as e:
            bag_write.BagWriter(ro / 'bag')
        assert str(ro) in str(e.value) and '\n' not in str(e.value)
    finally:
        (tmp_path / 'ro').chmod(0o700)


def test_no_rclpy_in_offline_modules():
    src = Path(bag_io.__file__).read_text() + Path(analyze_bag.__file__).read_text()
    assert 'import rclpy' not in src


def test_output_directory_that_cannot_exist(tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    with pytest.raises(BagError, match='cannot create output directory'):
        bag_write.BagWriter(blocker / 'bags' / 'run')


def test_description_from_sim_info_source_string():
    base = load_description(overrides=['corner.alpha_deg=50'])
    desc, notes = analyze_bag.description_of(SimInfo(description=base.source))
    assert desc.corner.alpha == pytest.approx(math.radians(50.0), rel=1e-12)
    assert notes == []
    desc, notes = analyze_bag.description_of(
        SimInfo(description=base.source.split(' + ')[0] + ' + /nonexistent/design.yaml'))
    assert desc.corner.alpha == pytest.approx(load_description().corner.alpha) and notes


def test_a_refused_sim_info_is_a_note_and_the_defaults_stand_in(tmp_path):
    """A /jumper/sim/info that the live nodes refuse (SimInfo.from_json) is refused here
    too: said in a note, not used; the run is analysed with the description's values."""
    traj = synthetic_traj()
    bag_write.write_trajectory_bag(tmp_path / 'run', traj, 'not an object')
    out = analyze_bag.analyze(tmp_path / 'run')
    assert out['notes'][0] == ('/jumper/sim/info at 0.000000 s refused: not a JSON object, '
                               "got 'not an object'")
    assert out['info'] == SimInfo(version=0).to_dict()
    assert out['paper_liftoff'] is not None


def test_player_refuses_bad_bags_and_unknown_topics(bag, capsys):
    from jumper_analysis.bags import player
    path, _, _ = bag
    assert player.main([str(path), '--topics', '/jumper/nope']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '/jumper/nope' in err
    assert player.main([str(path), '--rate', '-1']) == 2
    (path / 'metadata.yaml').write_text((path / 'metadata.yaml').read_text()
                                        .replace('message_count: 40', 'message_count: 39', 1))
    assert player.main([str(path)]) == 2
    assert 'disagree' in capsys.readouterr().err


def test_player_clock_rate_pause_resume_and_default_topics():
    """PlaybackClock on a fake wall clock: bag time runs at the rate, stands still while
    paused (resume continues from there), rate 0 makes everything due at once."""
    from jumper_analysis.bags import player
    wall = [100.0]
    c = player.PlaybackClock(10**9, 2.0, now=lambda: wall[0])
    wall[0] += 0.5
    assert c.bag_ns() == 2 * 10**9 and c.wait_s(4 * 10**9) == pytest.approx(1.0)
    assert c.pause() and not c.pause()
    wall[0] += 7.0                                    # paused: bag time stands still
    assert c.bag_ns() == 2 * 10**9 and c.wait_s(4 * 10**9) == math.inf
    assert c.resume() and not c.resume()
    wall[0] += 0.25
    assert c.bag_ns() == int(2.5 * 10**9)
    c.restart()
    assert c.bag_ns() == 10**9
    paused = player.PlaybackClock(0, 1.0, paused=True, now=lambda: wall[0])
    assert paused.paused and paused.wait_s(1) == math.inf
    assert player.PlaybackClock(5, 0.0, now=lambda: wall[0]).wait_s(10**12) == 0.0
    recorded = ['/clock', '/jumper/kinematics', '/jumper/jump', '/jumper/contact_force',
                '/jumper/contact_force_eq15', '/jumper/phase']
    assert player.default_topics(recorded) == ['/jumper/kinematics', '/jumper/phase']


def test_player_refuses_an_offset_past_the_end(bag, capsys):
    from jumper_analysis.bags import player
    path, _, _ = bag
    assert player.main([str(path), '--start-offset', '99']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'past the end' in err


def test_plot_window_cuts_a_long_rest_before_the_release():
    """The time plots keep at most a tenth of the span after the release before it (the
    reference bag: a 4 s S1 hold before a 0.25 s snap and flight); a run without such a
    rest is shown whole."""
    import dataclasses
    traj = synthetic_traj()                       # release at its start
    t = np.asarray(traj.t)
    assert analyze_bag.plot_window(traj) == (t[0], t[-1])
    late = dataclasses.replace(traj, release_time=float(t[-1] - 0.1 * (t[-1] - t[0])))
    lo, hi = analyze_bag.plot_window(late)
    assert hi == t[-1]
    assert lo == pytest.approx(late.release_time - 0.1 * (t[-1] - late.release_time))
    assert t[0] < lo < late.release_time


def test_decoded_falls_back_to_the_mcap_decoder_for_rclpy_bytes():
    """rclpy serializes a JointState with empty trailing arrays in fewer bytes than rosbags
    reads (no padding after the last sequence length): rosbags refuses them; the second
    decoder (mcap-ros2's public DecoderFactory) reads them with the same values."""
    from pathlib import Path

    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from jumper_analysis.bags.read import Bag, TopicInfo

    msg = JointState(name=['theta'], position=[0.25], velocity=[], effort=[])
    msg.header.stamp.sec, msg.header.frame_id = 3, 'x'
    raw = serialize_message(msg)
    topic = '/jumper/joint_states'
    bag = Bag(path=Path('.'), topics={topic: TopicInfo(topic, 'sensor_msgs/msg/JointState',
                                                       1, [])},
              counts={topic: 1}, start_ns=0, end_ns=0, messages={topic: [(7, raw)]})
    [(t, out)] = bag.decoded(topic)
    assert t == 7 and list(out.name) == ['theta'] and list(out.position) == [0.25]
    assert out.header.stamp.sec == 3 and out.header.frame_id == 'x'
    assert list(out.velocity) == [] and list(out.effort) == []
