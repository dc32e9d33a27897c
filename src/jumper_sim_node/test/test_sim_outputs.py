"""sim_outputs: the sim-time visualisation grid and the messages built on it (no rclpy)."""
from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

from jumper_actuation.laws.heater import TimeConstants
from jumper_description.design.description import load_description
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.runner import CycleRunner
from jumper_sim_node.cycle.samples import Outline
from jumper_sim_node.models.outline import heat_colour, structure_lines
from jumper_sim_node.models.prb.kinematics import Geometry
from jumper_sim_node.models.trajectory import eq15_contact_force
from jumper_sim_node.node import outputs as so

D = load_description()
DENSE, REST = 0.25e-3, 0.1


def fake(t, phase, theta=0.3, **kw):
    base = {'t': t, 'phase': phase, 'theta': theta, 'z': 0.0, 'x1': 0.01, 'x2': 0.02,
            'f1_force': 1.0, 'f2_force': 2.0, 'shape': None}
    base.update(kw)
    return SimpleNamespace(**base)


def test_dynamic_phase_every_dense_period_and_every_phase_start():
    rate = 20000.0
    samples = [fake(k / rate, 'SNAPPING', theta=0.3 + k * 1e-4) for k in range(100)]
    samples += [fake(k / rate, 'AIRBORNE', theta=0.3 + k * 1e-4) for k in range(100, 203)]
    picked, mark = so.grid_select(samples, 0.0, None, DENSE, REST)
    times = [samples[i].t for i in picked]
    assert picked[0] == 0 and 100 in picked               # the first sample of each phase
    snap = [t for t, i in zip(times, picked) if i < 100]
    assert all(b - a == pytest.approx(DENSE, abs=1e-12) for a, b in itertools.pairwise(snap))
    assert len(snap) == 20 and len(picked) == 20 + 21
    assert mark.t == times[-1] and mark.phase == 'AIRBORNE'


def test_shaped_grid_takes_only_samples_with_an_outline():
    """The beam's grid (shaped): outlines on every 5th sample from k = 3 on; the phase
    starts at k = 100 and 101 have none, so its first frame is the first outline after it."""
    rate = 20000.0
    samples = [fake(k / rate, 'SNAPPING' if k < 101 else 'AIRBORNE',
                    shape=('outline', k) if k % 5 == 3 else None) for k in range(203)]
    picked, _ = so.grid_select(samples, 0.0, None, DENSE, REST, shaped=True)
    assert picked and all(samples[i].shape is not None for i in picked)
    assert picked[0] == 3 and 103 in picked
    assert len([i for i in picked if i < 101]) == 20          # every 0.25 ms in SNAPPING


def test_batches_give_the_grid_of_one_batch():
    rate = 20000.0
    samples = [fake(k / rate, 'SNAPPING', theta=k * 1e-3) for k in range(97)]
    whole, _ = so.grid_select(samples, 0.5, None, DENSE, REST)
    mark, parts = None, []
    for a in range(0, 97, 13):                       # chunks that don't divide the grid
        idx, mark = so.grid_select(samples[a:a + 13], 0.5, mark, DENSE, REST)
        parts += [a + i for i in idx]
    assert parts == whole


def test_at_rest_unchanged_once_per_second_changing_at_most_every_rest_period():
    still = [fake(k / 200.0, 'S1') for k in range(601)]              # 3 s at 200 Hz
    picked, _ = so.grid_select(still, 0.0, None, DENSE, REST)
    assert [still[i].t for i in picked] == pytest.approx([0.0, 1.0, 2.0, 3.0])
    moving = [fake(k / 200.0, 'S1', theta=0.3 + 1e-4 * k) for k in range(201)]   # 1 s
    picked, _ = so.grid_select(moving, 0.0, None, DENSE, REST)
    assert len(picked) == 11
    assert all(b - a == pytest.approx(REST) for a, b in
               zip([moving[i].t for i in picked], [moving[i].t for i in picked[1:]]))
    nan = [fake(k / 200.0, 'S2', theta=math.nan) for k in range(201)]  # NaN equals NaN
    assert len(so.grid_select(nan, 0.0, None, DENSE, REST)[0]) == 2


@pytest.fixture(scope='module')
def snap_samples():
    """A paper-mode PRB snap at 20 kHz: the samples from the release to 5 ms after
    liftoff, on the node's time axis (offset 0)."""
    cyc = make_cycle(D, start='paper', case='with', sample_rate_hz=20000.0)
    r = CycleRunner(cyc, TimeConstants.of(D.actuation.niti))
    out = []
    out += r.step()[0]
    cyc.release()
    while not any(s.phase == 'AIRBORNE' for s in out) or out[-1].t < \
            next(s.t for s in out if s.phase == 'AIRBORNE') + 5e-3:
        out += r.step()[0]
    return out


def test_flight_and_landing_on_their_own_period():
    """flight_period applies to AIRBORNE and LANDED, dense_period to SNAPPING; the first
    sample of each phase is always taken."""
    rate = 20000.0
    phases = ['SNAPPING'] * 100 + ['AIRBORNE'] * 200 + ['LANDED'] * 200
    samples = [fake(k / rate, ph) for k, ph in enumerate(phases)]
    picked, _ = so.grid_select(samples, 0.0, None, DENSE, REST, flight_period=2e-3)
    for lo, hi, period in ((0, 100, DENSE), (100, 300, 2e-3), (300, 500, 2e-3)):
        times = [samples[i].t for i in picked if lo <= i < hi]
        assert picked.count(lo) == 1
        assert all(b - a == pytest.approx(period, abs=1e-12) for a, b in itertools.pairwise(times))
        assert len(times) == round((hi - lo) / rate / period)


def test_viz_grid_marks_a_thinner_subset_and_carries_its_marks(snap_samples):
    """VizGrid: the grid of grid_select, and markers on a subset of it no closer than
    1 / marker_rate_hz; fed in pieces, the same selection as at once."""
    whole = so.VizGrid(DENSE, REST, 2e-3, 1000.0).select(snap_samples, 0.0)
    picked, _ = so.grid_select(snap_samples, 0.0, None, DENSE, REST, flight_period=2e-3)
    assert [i for i, _m, _e in whole] == picked
    assert all(e for _i, _m, e in whole)          # no extension cap: all of the grid
    marked = [snap_samples[i] for i, m, _e in whole if m]
    dyn = [s.t for s in marked if s.phase == 'SNAPPING']
    assert len(dyn) >= 5 and min(b - a for a, b in itertools.pairwise(dyn)) >= 1e-3 - 1e-12
    grid, pieces = so.VizGrid(DENSE, REST, 2e-3, 1000.0), []
    for a in range(0, len(snap_samples), 37):
        pieces += [(i + a, m, e) for i, m, e in grid.select(snap_samples[a:a + 37], 0.0)]
    assert pieces == whole


def test_extensions_are_thinned_to_their_rate_and_keep_every_phase_start(snap_samples):
    """extension_rate_hz: in the dynamic phases no two extension samples closer than
    1 / rate, the first sample of every phase always; fed in pieces, the same selection;
    grid_messages leaves the extensions out where a sample is not on their grid."""
    rate = 400.0
    whole = so.VizGrid(DENSE, REST, 2e-3, 0.0, extension_rate_hz=rate).select(
        snap_samples, 0.0)
    ext = [snap_samples[i] for i, _m, e in whole if e]
    assert 0 < len(ext) < len(whole)
    assert not any(m for _i, m, _e in whole)                   # marker_rate_hz 0: none
    for phase in ('SNAPPING', 'AIRBORNE'):
        times = [s.t for s in ext if s.phase == phase]
        first = next(s.t for s in snap_samples if s.phase == phase)
        assert times[0] == first
        assert min(b - a for a, b in itertools.pairwise(times)) >= 1.0 / rate - 1e-12
    grid, pieces = so.VizGrid(DENSE, REST, 2e-3, 0.0, extension_rate_hz=rate), []
    for a in range(0, len(snap_samples), 29):
        pieces += [(i + a, m, e) for i, m, e in grid.select(snap_samples[a:a + 29], 0.0)]
    assert pieces == whole
    frames = so.MarkerFrames(Geometry.from_description(D))
    s = snap_samples[whole[0][0]]
    topics = [t for t, _m in so.grid_messages(s, s.t, D, (0.0, 0.0), frames, False, False)]
    assert topics == ['/jumper/joint_states', '/jumper/samples']
    topics = [t for t, _m in so.grid_messages(s, s.t, D, (0.0, 0.0), frames, False, True)]
    assert [t for t in topics if t.endswith('/extension')] == [
        '/jumper/f1/extension', '/jumper/f2_left/extension', '/jumper/f2_right/extension']


def test_the_snap_is_on_the_grid_frame_by_frame(snap_samples):
    s = snap_samples
    onset = next(x.t for x in s if x.phase == 'SNAPPING')
    liftoff = next(x.t for x in s if x.phase == 'AIRBORNE')
    picked, _ = so.grid_select(s, 0.0, None, DENSE, REST)
    in_snap = [s[i] for i in picked if onset <= s[i].t < liftoff]
    assert in_snap[0].t == onset
    assert len(in_snap) == math.floor((liftoff - onset) / DENSE - 1e-9) + 1 >= 20
    assert all(s[i].phase in so.DYNAMIC_PHASES or s[i].phase == 'S1' for i in picked)


def test_messages_of_a_sample(snap_samples):
    s = next(x for x in snap_samples if x.phase == 'SNAPPING')
    t = s.t + 12.5
    js, ext = so.joint_msgs(s, t)
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == (12, round((s.t + 0.5) * 1e9))
    assert list(js.position[:4]) == [s.theta] * 4 and js.position[4] == s.z
    assert list(ext['f1'].position) == [s.x1] and list(ext['f2_left'].effort) == [s.f2_force]
    msg = so.samples_msg(s, t, D, (0.25, 0.75))
    named = dict(zip(msg.name, msg.position))
    rates = dict(zip(msg.name, msg.velocity))
    assert len(msg.name) == len(msg.position) == len(msg.velocity) == len(msg.effort)
    assert named['z_top_m'] == s.z_top and rates['z_top_m'] == s.v_top
    assert named['ke_vertical_j'] == s.ke_vertical and named['xi_f2'] == 0.75
    assert named['contact_force_eq15_n'] == pytest.approx(float(eq15_contact_force(
        D.eq15_factor, D.masses.lumped, s.a_bottom, s.a_top)), rel=1e-15)
    assert named['contact_force_eq15_n'] != 0.0


def test_refilled_marker_frames_equal_fresh_ones_when_the_point_counts_change(snap_samples):
    """MarkerFrames refills the last frame's Points where a part keeps its number of points
    and builds new ones where it changes (a beam outline of 11 and of 7 leaf nodes, the PRB
    shape between them): every frame equals the one a fresh MarkerFrames builds."""
    g = Geometry.from_description(D)
    prb = next(x for x in snap_samples if x.phase == 'AIRBORNE')

    def beam(n):
        leaf = tuple((0.02 + 0.01 * math.sin(k), 0.01 * k) for k in range(n))
        named = ((0.03, 0.0), (0.03, 0.1), (0.0, 0.0), (0.0, 0.1), (0.04, 0.0),
                 (0.04, 0.1), (0.05, 0.0))
        return fake(prb.t, 'AIRBORNE', theta=0.4, z_com=0.05,
                    shape=Outline(tuple, (leaf,) + named))

    frames = so.MarkerFrames(g)
    for s in (prb, beam(11), beam(11), beam(7), prb, prb):
        got = frames(s, s.t, (0.5, 0.25))
        want = so.MarkerFrames(g)(s, s.t, (0.5, 0.25))
        assert got.markers == want.markers


def test_markers_of_a_sample(snap_samples):
    g = Geometry.from_description(D)
    s = next(x for x in snap_samples if x.phase == 'AIRBORNE')
    frames = so.MarkerFrames(g)
    frames(snap_samples[0], 0.0, (0.0, 1.0))          # refilled, not rebuilt: same result
    arr = frames(s, s.t, (1.0, 0.0))
    by_ns = {}
    for m in arr.markers:
        by_ns.setdefault(m.ns, []).append(m)
        assert m.header.stamp == so.stamp_of(s.t) and m.header.frame_id == 'jumper'
    assert sorted(by_ns) == ['com', 'f1', 'f2', 'feet', 'ground', 'leaf', 'tape']
    assert all(len(v) == 1 for v in by_ns.values())           # one marker per part
    assert [m.id for m in arr.markers] == list(range(len(arr.markers)))
    assert by_ns['com'][0].pose.position.z == s.z_com
    assert {p.z for p in by_ns['ground'][0].points} == {0.0}
    feet = [p.z for p in by_ns['feet'][0].points]
    assert min(feet) == pytest.approx(s.z) and s.z > 0.0          # off the ground
    for part, xi in (('f1', 1.0), ('f2', 0.0)):
        m = by_ns[part][0]
        assert (m.color.r, m.color.g, m.color.b) == pytest.approx(heat_colour(xi), abs=1e-6)
    # the LINE_LISTs hold the segments of markers.structure_lines, strip by strip
    lines = structure_lines(g, s.theta, s.z, 1.0, 0.0)
    for part in ('tape', 'leaf', 'feet', 'f1', 'f2'):
        want = [q for p, pts, _c, _w in lines if p == part
                for a, b in itertools.pairwise(pts) for q in (a, b)]
        got = [(p.y, p.z) for p in by_ns[part][0].points]
        assert len(got) == len(want) > 0, part
        np.testing.assert_allclose(np.array(got), np.array(want), atol=1e-15, err_msg=part)
    assert frames(fake(0.0, 'S1', theta=math.nan), 0.0, (0.0, 0.0)) is None
    assert arr.markers == so.MarkerFrames(g)(s, s.t, (1.0, 0.0)).markers


def test_foxglove_layout_plots_the_named_quantities():
    """The shipped layout (share/jumper_sim_node/layouts): every plot path indexes
    /jumper/samples at the entry its label names; the 3D panel shows the markers; every
    panel of the tree is configured."""
    import json
    import re
    from pathlib import Path
    path = Path(so.__file__).resolve().parents[2] / 'layouts' / 'jumper.foxglove.json'
    layout = json.loads(path.read_text())
    conf = layout['configById']
    plotted = set()
    for pid, cfg in conf.items():
        for p in cfg.get('paths', ()):
            m = re.fullmatch(r'/jumper/samples\.position\[(\d+)\]', p['value'])
            assert m and so.SAMPLE_NAMES[int(m.group(1))] == p['label'], (pid, p)
            assert p['timestampMethod'] == 'headerStamp'      # sim time, not receive time
            plotted.add(p['label'])
    assert {'contact_force_eq15_n', 'z_top_m', 'z_bottom_m', 'xi_f1', 'xi_f2',
            'ke_vertical_j'} <= plotted
    assert conf['3D!jumper']['topics']['/jumper/markers']['visible']

    def panels(node):
        return [node] if isinstance(node, str) else panels(node['first']) + \
            panels(node['second'])
    assert sorted(panels(layout['layout'])) == sorted(conf)


def test_beam_engine_samples_go_through_the_same_outputs():
    """The beam model's paper-mode snap through the same cycle engine: its samples take the
    same grid (>= 20 frames between onset and liftoff) and messages; every field of
    /jumper/samples is the sample's own value."""
    cyc = make_cycle(D, model='beam', start='paper', case='with', sample_rate_hz=20000.0)
    r = CycleRunner(cyc, TimeConstants.of(D.actuation.niti))
    rows = list(r.step()[0])
    cyc.release()
    while not any(s.phase == 'AIRBORNE' for s in rows):
        rows += r.step()[0]
    onset = next(x.t for x in rows if x.phase == 'SNAPPING')
    liftoff = next(x.t for x in rows if x.phase == 'AIRBORNE')
    picked, _ = so.grid_select(rows, 0.0, None, DENSE, REST)
    assert sum(onset <= rows[i].t < liftoff for i in picked) >= 20
    g = Geometry.from_description(D)
    s = rows[picked[len(picked) // 2]]
    js, _ext = so.joint_msgs(s, s.t)
    assert js.position[0] == s.theta
    msg = so.samples_msg(s, s.t, D, (0.0, 0.0))
    assert dict(zip(msg.name, msg.position))['z_top_m'] == s.z_top
    assert so.MarkerFrames(g)(s, s.t, (0.0, 0.0)) is not None


def test_an_outline_is_computed_once_and_only_when_drawn():
    """cycle.samples.Outline: the engine marks every sample of its outline grid, the
    simulator draws a fraction of them; the model's shape runs at the first call only."""
    calls = []

    def shape_of(step, t):
        calls.append(t)
        return ('outline', step, t)
    outline = Outline(shape_of, 'step', 0.25)
    assert calls == []
    assert outline() == ('outline', 'step', 0.25) == outline()
    assert calls == [0.25]
