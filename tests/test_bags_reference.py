"""The committed reference bag (bags/reference/): a paper-mode PRB run recorded with the graph.

analyze_bag on it must equal `report --json`'s "analytic model + gravity" row (the same
function, jump_metrics, on the same 20 kHz sample grid) to 0.1 % (the report integrates the
snap in one process; the graph streams the same model at the same rate, so the residual is
the sample-grid phase of the release), and the live /jumper/jump recorded in the bag to
1e-9. It is read completely by rosbags and the mcap readers with counts equal to its
metadata.

Regenerate it (needs `make build`, takes ~30 s):
    source .venv/bin/activate && source install/setup.bash
    python tests/test_bags_reference.py --record
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
REFERENCE = REPO / 'bags' / 'reference'
RECORDED = ('/clock', '/jumper/kinematics', '/jumper/sim/info', '/jumper/jump',
            '/jumper/joint_states', '/jumper/phase', '/jumper/f1/state', '/jumper/f1/fraction',
            '/jumper/markers', '/jumper/samples')
#: the simulator's visualisation as a user runs it (the graph tests thin markers to 10 Hz)
SIM_VIZ = {'viz_period_s': 0.25e-3, 'marker_rate_hz': 4000.0}
KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'peak_contact_force_n')


def reference_bag() -> Path | None:
    bags = sorted(p for p in REFERENCE.iterdir() if (p / 'metadata.yaml').is_file()) \
        if REFERENCE.is_dir() else []
    return bags[-1] if bags else None


def _need_bag() -> Path:
    bag = reference_bag()
    if bag is None:
        pytest.skip('bags/reference/ holds no bag yet: record it with '
                    '`python tests/test_bags_reference.py --record` once the graph runs')
    return bag


def test_reference_bag_small_and_readable_by_both_readers():
    from jumper_analysis.bags import read as bag_io
    bag = _need_bag()
    size = sum(f.stat().st_size for f in bag.rglob('*') if f.is_file())
    assert size <= 2 * 2**20, f'{bag}: {size} bytes > 2 MB'
    counts = bag_io.open_bag(bag).counts           # validated against metadata.yaml
    assert bag_io.mcap_counts(bag) == counts
    for topic in ('/clock', '/jumper/kinematics', '/jumper/sim/info', '/jumper/jump',
                  '/jumper/joint_states'):
        assert counts.get(topic, 0) > 0, topic


def test_reference_bag_shows_the_snap_frame_by_frame():
    """Markers, joint states and /jumper/samples are stamped on the sim-time grid of the
    samples: between the snap onset and the located liftoff at least 20 frames, 0.25 ms
    apart (the first phase sample apart); each stamp is a sample time of
    /jumper/kinematics; joint states and samples share their stamps, and the markers' are
    among them."""
    import numpy as np

    from jumper_analysis.bags import analyze as analyze_bag
    from jumper_analysis.bags import read as bag_io
    bag = _need_bag()
    out = analyze_bag.analyze(bag)
    traj = out['_traj']
    onset, liftoff = traj.release_time, out['result']['liftoff_time_s']

    def stamps(topic, header=lambda m: m.header):
        return np.array([header(m).stamp.sec + 1e-9 * header(m).stamp.nanosec
                         for _t, m in bag_io.series(bag, topic)])
    markers = stamps('/jumper/markers', lambda m: m.markers[0].header)
    joints, samples = stamps('/jumper/joint_states'), stamps('/jumper/samples')
    snap = markers[(markers >= onset - 1e-9) & (markers <= liftoff)]
    assert len(snap) >= 20, (onset, liftoff, len(snap))
    # the held S1 state at the onset, the first SNAPPING sample (one sample period later),
    # then every viz_period_s
    gaps = np.diff(snap)
    assert gaps.max() <= SIM_VIZ['viz_period_s'] + 1e-9
    np.testing.assert_allclose(gaps[1:], SIM_VIZ['viz_period_s'], atol=1e-9)
    rows = np.asarray(traj.t)
    on_rows = np.abs(rows[np.searchsorted(rows, snap - 1e-9)] - snap)
    assert on_rows.max() < 1e-9                    # the frames are samples, not wall ticks
    n = min(len(joints), len(samples))             # (the recorder's drain cuts the tail)
    np.testing.assert_array_equal(joints[:n], samples[:n])
    assert np.isin(np.round(snap, 9), np.round(joints, 9)).all()


def test_reference_bag_equals_live_jump_and_report_row(installed):
    bag = _need_bag()
    exe = REPO / 'install' / 'jumper_analysis' / 'lib' / 'jumper_analysis'
    p = subprocess.run([str(exe / 'analyze_bag'), str(bag), '--json'], check=False,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    res, live = out['result'], out['live']
    assert out['info']['model'] == 'prb' and out['info']['start'] == 'paper'
    for key in KEYS:
        assert res[key] == pytest.approx(live[key], abs=1e-9), key
    r = subprocess.run([str(exe / 'report'), '--json', '--no-plots', '--no-cycle'], check=False,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = {row['row']: row for row in json.loads(r.stdout)['rows']}
    name = next(n for n in rows if n.startswith('analytic model + gravity'))
    ref = rows[name]['cases'][out['info']['case']]
    for key in KEYS:
        assert res[key] == pytest.approx(ref[key], rel=1e-3), key


def record_reference(out: Path, case: str = 'with') -> Path:
    """Record a paper-mode PRB run with the graph and the recorder into ``out``."""
    sys.path.insert(0, str(HERE))
    import graph as G
    G.setup_environment(domain_id=G.session_domain_id(60, 89))
    tmp = Path(tempfile.mkdtemp(prefix='jumper-ref-'))
    with G.Graph(tmp / 'logs') as g, G.Probe('reference') as probe:
        seen = G.watch(probe)
        G.start_jumper(g, '', start='paper', case=case, keys=[k for k in G.NODES if k != 'sim'])
        g.start('sim', dict(description_file='', model='prb', start='paper', case=case,
                            realtime_factor=0.0, **SIM_VIZ))
        rec = g.start('recorder', {'output_dir': str(tmp / 'bags'), 'label': 'paper_prb',
                                   'compression': 'zstd'},
                      package='jumper_analysis', exe='recorder')
        G.wait_state(probe, seen, 'READY_S1', 60.0, g)
        G.wait_recording(probe, rec, RECORDED)
        answer = probe.trigger('/jumper/snap')
        assert answer.success, answer.message
        probe.wait_for(lambda: seen['jump'], 60.0, '/jumper/jump')
        assert probe.trigger('/jumper/recorder/stop').success
        assert rec.popen.wait(timeout=60) == 0, rec.output()
    bag = next(p for p in (tmp / 'bags').iterdir() if p.is_dir())
    out.mkdir(parents=True, exist_ok=True)
    for old in out.iterdir():
        if old.is_dir():
            shutil.rmtree(old)
    dst = out / bag.name
    shutil.copytree(bag, dst)
    return dst


if __name__ == '__main__':
    if sys.argv[1:] != ['--record']:
        print(__doc__)
        sys.exit(2)
    print(f'reference bag: {record_reference(REFERENCE)}')


def test_replay_onto_live_analysis_node_reproduces_jump(installed, tmp_path):
    """player (R = 0) -> a live analysis_node with use_sim_time -> the recorded /jumper/jump."""
    bag = _need_bag()
    sys.path.insert(0, str(HERE))
    import graph as G

    from jumper_analysis.bags import read as bag_io
    recorded = bag_io.diagnostic_values(bag)
    saved = dict(os.environ)
    G.setup_environment(domain_id=G.session_domain_id(75, 89), log_dir=str(tmp_path / 'log'))
    try:
        with G.Graph(tmp_path / 'nodes') as g, G.Probe('replay') as probe:
            seen = G.watch(probe)
            g.start('analysis', {'use_sim_time': True})
            probe.wait_for(lambda: probe.node.count_subscribers('/jumper/kinematics'), 30,
                           'the analysis node')
            pl = G.Proc('player', [str(G.executable('jumper_analysis', 'player')), str(bag),
                                   '--rate', '0', '--wait-for-subscribers', '10',
                                   '--topics', '/jumper/kinematics', '/jumper/sim/info'],
                        g.log_dir / 'player.log')
            g.procs['player'] = pl
            assert pl.popen.wait(timeout=60) == 0, pl.output()
            probe.wait_for(lambda: seen['jump'], 30, 'the live /jumper/jump')
            live = seen['jump'][-1]
    finally:
        os.environ.clear()
        os.environ.update(saved)      # the session's DDS environment for later tests
    for key in KEYS:
        assert live[key] == pytest.approx(recorded[key], abs=1e-9), key
    assert live['snap_samples_received'] == live['snap_samples_expected']
