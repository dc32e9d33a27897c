"""bag_info (summary, recovery), zstd chunks, chunk interval, splitting, the one-pass
scanner against the independent mcap reader. No DDS."""
from __future__ import annotations

import importlib.metadata
import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_bag_io import INFO, synthetic_traj

from jumper_analysis.bags import analyze as analyze_bag
from jumper_analysis.bags import chunked, mcap_scan, recorder
from jumper_analysis.bags import info as bag_info
from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import write as bag_write
from jumper_analysis.bags.read import BagError
from jumper_sim_node.models.trajectory import STREAM_FIELDS

KIN = 'std_msgs/msg/Float64MultiArray'


def _kin_raw(i, rows=40):
    block = np.full((rows, len(STREAM_FIELDS)), float(i))
    block[:, 0] = (i * rows + np.arange(rows)) * 5e-5
    return bag_io.serialize(bag_write.float64_multiarray(block, STREAM_FIELDS), KIN)


def _writer_with(path, n, **kw):
    """A BagWriter with n kinematics messages (3.9 kB each) written, NOT closed."""
    w = bag_write.BagWriter(path, ballast=False, **kw)
    c = w.add(bag_io.KINEMATICS_TOPIC, KIN, [bag_io.to_rosbags_qos(bag_io.QosSpec())])
    for i in range(n):
        w.write(c, i * 2_000_000, _kin_raw(i))
    return w


def test_summary_and_json(tmp_path, capsys):
    path = tmp_path / 'run'
    counts = bag_write.write_trajectory_bag(path, synthetic_traj(), INFO)
    info = bag_info.summary(path)
    assert {t['topic']: t['count'] for t in info['topics']} == counts
    assert info['messages'] == sum(counts.values())
    t = synthetic_traj().t
    assert info['start_s'] == pytest.approx(0.0) and info['end_s'] == pytest.approx(t[-1])
    assert info['size_bytes'] == next(path.glob('*.mcap')).stat().st_size
    assert bag_info.main([str(path), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['topics'] == info['topics']
    assert bag_info.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert '/jumper/kinematics' in out and 'duration' in out


def test_missing_metadata_points_to_recover(tmp_path, capsys):
    path = tmp_path / 'run'
    bag_write.write_trajectory_bag(path, synthetic_traj(), INFO)
    (path / 'metadata.yaml').unlink()
    assert bag_info.main([str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--recover' in err


def test_recover_a_writer_that_never_closed(tmp_path, capsys):
    """A writer killed mid-run leaves only the chunks it closed (and flushed) on disk:
    recovery rebuilds a complete bag of exactly those messages, keeps the original, and
    says what was lost; analyze_bag then accepts it."""
    path = tmp_path / 'killed'
    w = _writer_with(path, 800)                      # ~3 MB: 2 full 1 MiB chunks on disk
    on_disk = w.on_disk                              # what the closed chunks hold
    snapshot = tmp_path / 'snap'
    shutil.copytree(path, snapshot)                  # the directory as a SIGKILL leaves it
    w.close()
    assert not (snapshot / 'metadata.yaml').exists()
    n = sum(on_disk.values())
    assert 0 < n < 800
    assert bag_info.main([str(snapshot), '--recover']) == 0
    line = capsys.readouterr().out.strip()
    assert line.count('\n') == 0 and f'recovered {n} messages' in line and 'lost' in line
    bag = bag_io.open_bag(snapshot)
    assert bag.counts == {bag_io.KINEMATICS_TOPIC: n}
    assert bag.topics[bag_io.KINEMATICS_TOPIC].qos == \
        bag_io.open_bag(path).topics[bag_io.KINEMATICS_TOPIC].qos     # offered QoS kept
    assert bag_io.mcap_counts(snapshot) == bag.counts        # the independent reader
    assert (snapshot / 'killed.mcap.damaged').is_file() and (snapshot / 'snap.mcap').is_file()
    rows = bag_io.kinematics_rows(snapshot, STREAM_FIELDS)
    np.testing.assert_array_equal(rows[:, 1][::40], np.arange(n, dtype=float))
    with pytest.raises(BagError, match='nothing to recover'):
        bag_info.recover(snapshot)


def test_recover_nothing_written_is_refused(tmp_path):
    path = tmp_path / 'empty'
    w = _writer_with(path, 3)                        # all still in the pending chunk
    snapshot = tmp_path / 'snap'
    shutil.copytree(path, snapshot)
    w.close()
    with pytest.raises(BagError, match='no complete chunk'):
        bag_info.recover(snapshot)


def test_chunk_interval_bounds_what_a_kill_loses(tmp_path):
    """chunk_interval_s = 0 keeps 1 MiB chunks; a tiny interval closes a chunk after each
    message, so everything written is on disk."""
    w = _writer_with(tmp_path / 'a', 20, chunk_interval_s=1e-9)
    assert sum(w.on_disk.values()) >= 19             # the last may still be pending
    w.close()
    assert bag_io.open_bag(tmp_path / 'a').chunks >= 19
    w = _writer_with(tmp_path / 'b', 20)
    assert sum(w.on_disk.values()) == 0
    w.close()


def test_the_writer_subclass_is_pinned_to_the_installed_rosbags():
    """ChunkedMcapStorage relies on the internals of rosbags' MCAP storage writer of one
    release: a different rosbags (installed or pinned) fails here until the subclass has
    been checked against it and ROSBAGS_VERSION moved."""
    assert importlib.metadata.version('rosbags') == chunked.ROSBAGS_VERSION
    req = (Path(__file__).resolve().parents[3] / 'requirements.txt').read_text().split()
    assert f'rosbags=={chunked.ROSBAGS_VERSION}' in req


def test_every_closed_chunk_is_on_disk_and_the_pending_one_is_not(tmp_path):
    """What a SIGKILL leaves: the file holds the complete chunks up to the writer's mark,
    flushed (no bytes in Python's buffer), and nothing of the pending chunk."""
    w = _writer_with(tmp_path / 'k', 800)
    mark = w.storage.mark
    assert (tmp_path / 'k' / 'k.mcap').stat().st_size == mark.offset == w.bytes_written
    assert 0 < sum(w.on_disk.values()) < 800 == sum(w.counts.values())
    w.close()


def test_zstd_chunks_read_by_both_readers(tmp_path):
    path = tmp_path / 'z'
    _writer_with(path, 300, compression='zstd').close()
    bag = bag_io.open_bag(path)
    assert bag.compression == ('zstd',) and bag.counts == {bag_io.KINEMATICS_TOPIC: 300}
    assert bag_io.mcap_counts(path) == bag.counts
    plain = tmp_path / 'p'
    _writer_with(plain, 300).close()
    assert bag.size < 0.5 * bag_io.open_bag(plain).size     # constant blocks compress
    with pytest.raises(BagError, match='compression'):
        bag_write.BagWriter(tmp_path / 'x', compression='lz5')


def test_split_by_duration_makes_complete_parts(tmp_path):
    base = tmp_path / 'run'
    th = recorder.BagThread(lambda p: bag_write.BagWriter(p, ballast=False), base,
                            logging.getLogger('test'), recorder.Split(duration_ns=100_000_000))
    th.start()
    th.q.put(('__add__', bag_io.KINEMATICS_TOPIC, (KIN, [])))
    for i in range(250):                             # 2 ms apart: 0.5 s of sim time
        th.q.put((bag_io.KINEMATICS_TOPIC, i * 2_000_000, _kin_raw(i, rows=2)))
    totals = th.finish()
    assert totals == {bag_io.KINEMATICS_TOPIC: 250}
    assert th.paths == [recorder.part_path(base, k) for k in range(5)]
    parts = [bag_io.open_bag(p) for p in th.paths]
    assert [b.counts[bag_io.KINEMATICS_TOPIC] for b in parts] == [50] * 5
    assert all(b.end_ns - b.start_ns < 100_000_000 for b in parts)


def test_the_drain_ends_when_each_topic_has_caught_up_or_is_quiet():
    """recorder.drained: a stop at 1000 ns / 10.0 s, quiet 0.3 s. A topic that delivered a
    message received after the stop has caught up; one still delivering older messages
    (a starved recorder's backlog) holds the drain however long it takes; a quiet one
    holds it for 0.3 s after the later of its last callback and the stop."""
    stop_ns, stop = 1000, 10.0
    caught_up, backlog, quiet = (10.1, 1001), (12.0, 999), (4.0, 500)
    assert recorder.drained([caught_up], stop_ns, stop, 10.1, 0.3)
    assert not recorder.drained([caught_up, backlog], stop_ns, stop, 12.2, 0.3)
    assert recorder.drained([caught_up, backlog], stop_ns, stop, 12.3, 0.3)
    assert not recorder.drained([quiet], stop_ns, stop, 10.29, 0.3)   # quiet since the stop
    assert recorder.drained([quiet], stop_ns, stop, 10.3, 0.3)
    assert recorder.drained([], stop_ns, stop, 10.0, 0.3)


def test_scanner_agrees_with_the_mcap_library(tmp_path):
    """Per-topic counts and times of mcap_scan equal the mcap library's on a bag with
    several topics and chunks; a file cut inside a chunk is refused in strict mode and
    stops at the last complete chunk otherwise."""
    from mcap.reader import make_reader
    path = tmp_path / 'run'
    traj = synthetic_traj(n=4000)
    bag_write.write_trajectory_bag(path, traj, INFO, rows_per_msg=2)
    f = next(path.glob('*.mcap'))
    s = mcap_scan.scan(f, keep=None)
    with open(f, 'rb') as fh:
        ref = {}
        for _sch, ch, msg in make_reader(fh).iter_messages(log_time_order=False):
            ref.setdefault(ch.topic, []).append(msg.log_time)
    assert s.counts == {k: len(v) for k, v in ref.items()}
    assert {k: [t for t, _ in v] for k, v in s.kept.items()} == ref
    assert s.complete and s.statistics == s.counts
    data = f.read_bytes()
    f.write_bytes(data[:len(data) // 2])
    with pytest.raises(mcap_scan.ScanError):
        mcap_scan.scan(f)
    part = mcap_scan.scan(f, strict=False)
    assert part.stopped and 0 < part.good_end <= len(data) // 2
    assert sum(part.counts.values()) < sum(s.counts.values())


def test_progress_only_for_a_terminal_and_a_large_bag(tmp_path):
    class Tty:
        def __init__(self, tty):
            self.tty, self.text = tty, ''

        def isatty(self):
            return self.tty

        def write(self, s):
            self.text += s

        def flush(self):
            pass
    for tty, total, shown in ((True, 10**9, True), (False, 10**9, False),
                              (True, 10**6, False)):
        out = Tty(tty)
        p = analyze_bag.Progress('x', out)
        p(total // 2, total)
        p.done()
        assert ('50 %' in out.text) == shown
