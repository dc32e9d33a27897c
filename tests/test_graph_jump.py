"""Live = core: the jump the graph reports is the jump the structure makes (issue 21).

For both models, on the default design and on the fast-cycle one (graph.FAST_CYCLE), the
launch-free graph snaps from S1 with a recorder running. Its /jumper/jump must equal
``cycle_runner.run_full_cycle``'s jump (the engine's own event-located figures, the
definition of jumper_sim_node.cycle.flights) for the same F1 heat time, and ``analyze_bag`` on
the recording must equal both. The figures are pinned too (measured 2026-12-23), so that a
change of the models' answers is seen here and not only as a live/core disagreement.

The beam's simulator is stopped by SIGINT in the middle of its work: during the default
design's snap (the landing's bouts: the sequencer still SNAPPING) and during the fast
design's reset; it must exit 0 within STOP_LIMIT_S (issue 21: Ctrl-C always works).

While the beam computes at realtime_factor 0 its heartbeat goes out every period: the largest
gap between two beats sent after the snap request stays below the sequencer's default
sim_timeout_s (its thread was starved of the GIL for 1.3-1.8 s in every such run, and the
sequencer's FAULT came in one bench run of four; QuietShutdown.let_beats_run)."""
from __future__ import annotations

import json
import math
import signal
import subprocess
import time

import graph as G
import numpy as np
import pytest

from jumper_actuation.sequencing.sequencer import SequencerConfig
from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import series
from jumper_description import load_description
from jumper_description.ros.params import qos_liveness

pytestmark = pytest.mark.integration

KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m')
CORE = {'transition_time_s': 'transition_time', 'vertical_ke_j': 'ke_vertical',
        'jump_height_eq17_m': 'eq17_height', 'landing_time_s': 'touchdown_time'}
#: (model, design) -> the pinned jump: transition time (s), vertical KE (J), Eq. 17 height
#: (m), precursor flights (the feet's flights before the jump: the beam's physical hops)
PINNED = {
    ('prb', 'default'): (8.043817e-3, 0.1386234, 0.2018689, 0),
    ('prb', 'fast'): (7.805060e-3, 0.1386055, 0.2018429, 0),
    ('beam', 'fast'): (12.01742e-3, 0.1299110, 0.1891816, 1),
    ('beam', 'default'): (8.209000e-3, 0.1847210, 0.2689981, 3),
}
PIN_REL = 1e-4            # the pinned figures (a model change shows here)
LIVE_REL = 1e-6           # live vs core: the deterministic coupling (issue: 1e-3)
#: SIGINT -> exit of a busy beam simulator. Measured 0.62 s (default design, in the landing's
#: bouts) and 1.32 s (fast design, in its reset) at load 1, 2.03 s at load 9 (a fresh clone's
#: run beside four CPU hogs of another test): the bound guards a stop that waits for the
#: bouts or the reset to end (seconds to tens of seconds), not the latency, which is printed
STOP_LIMIT_S = 5.0
RATE = 20000.0


def _core_jump(desc_file, model: str, t_heat: float) -> dict:
    from jumper_sim_node.cycle.runner import run_full_cycle
    desc = load_description(str(desc_file) if desc_file else None)
    res = run_full_cycle(desc, model=model, heat_f1_at=t_heat, sample_rate_hz=RATE,
                         stop_at_phase='LANDED')
    assert res.jump['landed'], res.failure
    return res.jump


def _heat_on_time(commands) -> float | None:
    for values in commands:
        if values.get('heating') == 'on':
            return round(float(values['t_s']) * RATE) / RATE
    return None


def _stop_busy(graph, key: str) -> float:
    """SIGINT to a node process; (wall s to its exit). It must exit 0 on the first signal."""
    proc = graph.procs.pop(key)
    t0 = time.monotonic()
    proc.popen.send_signal(signal.SIGINT)
    try:
        rc = proc.popen.wait(timeout=10.0)
    except subprocess.TimeoutExpired:
        proc.stop(timeout=2.0)
        raise AssertionError(f'{key} still running 10 s after SIGINT') from None
    elapsed = time.monotonic() - t0
    assert rc == 0, proc.output()[-2000:]
    assert 'Traceback' not in proc.output(), proc.output()[-2000:]
    return elapsed


def _analyze(bag) -> dict:
    p = subprocess.run([str(G.executable('jumper_analysis', 'analyze_bag')), str(bag),
                        '--json'], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout)


@pytest.mark.parametrize('model,design', list(PINNED), ids=[f'{m}-{d}' for m, d in PINNED])
def test_live_jump_equals_the_core_and_the_bag(ros_env, tmp_path, model, design):
    from diagnostic_msgs.msg import DiagnosticStatus
    from visualization_msgs.msg import MarkerArray
    desc = G.write_description(tmp_path / 'fast.yaml') if design == 'fast' else ''
    with G.Graph(tmp_path / 'nodes') as graph, G.Probe('jump') as probe:
        seen = G.watch(probe)
        f1 = probe.collect('/jumper/f1/command', DiagnosticStatus, 10,
                           lambda m: {kv.key: kv.value for kv in m.values})
        leaves = probe.collect('/jumper/markers', MarkerArray, 1000,
                               lambda m: [len(k.points) for k in m.markers if k.ns == 'leaf'])
        beats = probe.collect('/jumper/sim/heartbeat', DiagnosticStatus, qos_liveness(),
                              lambda m: float({kv.key: kv.value
                                               for kv in m.values}['sent_steady_s']))
        rec = graph.start('recorder', {'output_dir': str(tmp_path / 'bags'), 'label': 'jump'},
                          package='jumper_analysis', exe='recorder')
        # the beam's landing bouts can hold one chunk for seconds on a loaded machine
        G.start_jumper(graph, desc, start='s1', case='with', model=model,
                       sequencer_extra={'sim_timeout_s': 30.0})
        G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
        G.wait_recording(probe, rec, ('/clock', '/jumper/kinematics', '/jumper/sim/info',
                                      '/jumper/jump'), 60.0)
        snap_steady = time.monotonic()
        ans = probe.trigger('/jumper/snap', timeout=30.0)
        assert ans.success, ans.message
        probe.wait_for(lambda: seen['jump'], 300.0, '/jumper/jump')
        probe.wait_for(lambda: _heat_on_time(f1) is not None, 30.0, 'F1 heating command')
        live = seen['jump'][-1]
        if (model, design) == ('beam', 'default'):
            assert seen['state'][-1] == 'SNAPPING'           # the landing's bouts go on
        elif model == 'beam':
            G.wait_state(probe, seen, 'READY_S2', 300.0, graph)
            assert probe.trigger('/jumper/reset', timeout=30.0).success
            probe.wait_for(lambda: 'RESETTING' in seen['phase'], 300.0, 'phase RESETTING')
        # the recorder stops (and drains) while the simulator still runs: a simulator ended
        # first takes the rows its writer still held for a starved recorder with it (a loaded
        # full run once lost the landing's rows that way: no jump in the bag)
        assert probe.trigger('/jumper/recorder/stop', timeout=30.0).success
        assert rec.popen.wait(timeout=60) == 0, rec.output()
        if model == 'beam':
            stopped = _stop_busy(graph, 'sim')             # still busy with its bouts
    assert 'FAULT' not in seen['state'], seen['status']
    if model == 'beam':
        print(f'{model}-{design}: the simulator stopped {stopped:.2f} s after SIGINT')
        assert stopped <= STOP_LIMIT_S, f'the beam simulator took {stopped:.2f} s to stop'
        sent = [t for t in beats if t >= snap_steady]
        gap = max(np.diff(sent))
        print(f'{model}-{design}: {len(sent)} heartbeats after the snap request, the largest '
              f'gap {gap:.3f} s')
        assert gap < SequencerConfig().sim_timeout_s, (gap, len(sent))
    # live = core (the same definition, the engine's event-located figures)
    core = _core_jump(desc, model, _heat_on_time(f1))
    for key, ck in CORE.items():
        assert math.isclose(live[key], core[ck], rel_tol=LIVE_REL), (key, live[key], core[ck])
    assert live['precursor_flights'] == core['precursor_flights']
    assert live['model'] == model and live['snap'] == 1 and not live['warning']
    assert live['snap_samples_received'] == live['snap_samples_expected']
    # pinned
    t, ke, s17, pre = PINNED[(model, design)]
    for key, value in zip(KEYS, (t, ke, s17)):
        assert live[key] == pytest.approx(value, rel=PIN_REL), key
    assert live['precursor_flights'] == pre
    # the bag = live
    bag = next(p for p in (tmp_path / 'bags').iterdir() if p.is_dir())
    out = _analyze(bag)
    for key in KEYS + ('liftoff_time_s', 'landing_time_s', 'com_rise_m'):
        assert out['result'][key] == live[key], key
    assert out['max_abs_diff'] == 0.0
    if model == 'beam':             # the markers draw the beam's own leaves
        n = load_description(str(desc) if desc else None).beam.leaf_elements
        assert leaves and all(ks == [4 * n] for ks in leaves), sorted({tuple(k) for k in leaves})
    if (model, design) == ('beam', 'fast'):
        _animate(bag, tmp_path / 'anim', n)


def _animate(bag, out, n):
    """analyze_bag --animate draws the recorded beam outlines (n segments a leaf)."""
    p = subprocess.run([str(G.executable('jumper_analysis', 'analyze_bag')), str(bag),
                        '--animate', str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert (out / 'snap.gif').is_file() and (out / 'shapes.png').is_file()
    frames = series.outlines_of(bag_io.open_bag(bag, keep=['/jumper/markers']))
    leaf = [dict(parts)['leaf'] for _t, parts in frames]
    assert len(frames) > 20 and all(len(a) == 2 * n * 3 for a in leaf)
    assert all(np.isfinite(a[::3]).all() for a in leaf)
