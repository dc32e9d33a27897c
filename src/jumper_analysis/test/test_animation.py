"""The snap animation and the key-instant shapes from a bag (analyze_bag --animate)."""
from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from jumper_analysis.bags import analyze as analyze_bag
from jumper_analysis.bags import series
from jumper_analysis.plots import animation
from jumper_description.design.description import load_description
from jumper_sim_node.models.prb import kinematics as prb_kinematics
from jumper_sim_node.models.trajectory import Trajectory

REPO = Path(__file__).resolve().parents[3]
REFERENCE = next((REPO / 'bags' / 'reference').glob('*_paper_prb'))


@pytest.fixture(scope='module')
def reference():
    out = analyze_bag.analyze(REFERENCE)
    return out, out['_traj'], out['_bag'], out['_desc']


def test_configuration_equals_the_recorded_joint_states(reference):
    """theta and the foot height recovered from the kinematics rows equal what the
    simulator put in /jumper/joint_states at the same sim times (every 0.25 ms of the
    snap and the flight, with the leaf bent both ways, and the S1 rest); Newton on the
    exact chord: ~1e-14, except within 0.01 rad of the straight leaf, where the chord is
    flat in theta (there a drawing's accuracy: 1e-4 rad)."""
    _out, traj, bag, desc = reference
    g = prb_kinematics.Geometry.from_description(desc)
    theta, z = animation.configuration(traj, g)
    t = np.asarray(traj.t)
    pairs = []
    for stamp, msg in bag.decoded('/jumper/joint_states'):
        i = int(np.argmin(np.abs(t - stamp * 1e-9)))
        if abs(t[i] - stamp * 1e-9) < 1e-9:
            pairs.append((theta[i], msg.position[0], z[i], msg.position[4]))
    assert len(pairs) >= 200
    p = np.array(pairs)
    base = 0.5 * math.pi - g.alpha
    assert any(p[:, 1] > base)                          # the leaf bent back was covered
    far = np.abs(p[:, 1] - base) > 0.01
    assert far.sum() > 0.8 * len(p)
    np.testing.assert_allclose(p[far, 0], p[far, 1], atol=1e-9)
    np.testing.assert_allclose(p[far, 2], p[far, 3], atol=1e-9)
    np.testing.assert_allclose(p[:, 0], p[:, 1], atol=1e-4)
    np.testing.assert_allclose(p[:, 2], p[:, 3], atol=1e-5)


def test_configuration_closed_form_through_the_straight_leaf():
    """Rows built from prb_kinematics for theta(t) swinging across the straight-leaf angle
    in flight (where the chord has two roots) give theta and z back."""
    d = load_description()
    g = prb_kinematics.Geometry.from_description(d)
    t = np.arange(2000) * 5e-5
    base = 0.5 * math.pi - g.alpha
    theta = base + 0.3 * np.sin(2 * math.pi * 30 * t) - 0.2 * np.exp(-t / 0.01)
    contact = t < 0.005
    z = np.where(contact, 0.0, 1.5 * (t - 0.005) - 4.9 * (t - 0.005) ** 2)
    k = prb_kinematics.kinematics(g, theta)
    zero = np.zeros_like(t)
    traj = Trajectory(model='prb', case='with', t=t, contact=contact,
                      z_bottom=z + k.xb, v_bottom=zero, a_bottom=zero,
                      z_top=z + k.xt, v_top=zero, a_top=zero, z_com=z, v_com=zero,
                      a_com=zero, ke_vertical=zero, total_mass=d.masses.total,
                      corner_mass=d.masses.lumped, gravity=9.81, eq15_factor=d.eq15_factor)
    th, zz = animation.configuration(traj, g)
    # next to the straight leaf the chord is flat and only the root choice is tested
    far = np.abs(theta - base) > 0.01
    np.testing.assert_allclose(th[far], theta[far], atol=1e-9)
    np.testing.assert_allclose(th, theta, atol=2e-3)
    np.testing.assert_allclose(zz[far], z[far], atol=1e-9)


def test_structure_parts_meet_at_the_corners():
    g = prb_kinematics.Geometry.from_description(load_description())
    th, z = 0.3, 0.02
    k = prb_kinematics.kinematics(g, th)
    parts = dict.fromkeys(('tape', 'leaf', 'feet', 'f1', 'f2'), 0)
    for part, pts in animation.structure_parts(g, th, z):
        parts[part] += 1
        if part == 'leaf':
            (y0, z0), (y1, z1) = pts[0], pts[-1]
            assert y1 == pytest.approx(y0, abs=1e-12)
            assert z0 == pytest.approx(z + float(k.xb), abs=1e-12)
            assert z1 == pytest.approx(z + float(k.xt), abs=1e-12)
            assert abs(y0) == pytest.approx(0.5 * g.b * math.cos(th), abs=1e-12)
    assert parts == {'tape': 2, 'leaf': 2, 'feet': 2, 'f1': 1, 'f2': 2}


def test_animate_reference_bag(reference, tmp_path):
    """analyze_bag --animate on the reference bag: a GIF with >= 20 frames between the
    release and the located liftoff, phases from the rows, and the key-instant figure."""
    out, traj, _bag, _desc = reference
    assert analyze_bag.main([str(REFERENCE), '--animate', str(tmp_path)]) == 0
    liftoff = out['result']['liftoff_time_s']
    tl = animation.timeline(traj, liftoff, series.phases_of(_bag))
    times = animation.frame_times(tl)
    in_snap = times[(times >= tl.onset) & (times <= liftoff)]
    rows = set(np.searchsorted(np.asarray(traj.t), in_snap + 1e-12, side='right'))
    assert len(rows) >= 20                        # each snap frame shows its own row
    gif = Image.open(tmp_path / 'snap.gif')
    # Pillow merges identical frames (the rest before the release): at most len(times)
    assert len(rows) < gif.n_frames <= len(times)
    assert tl.phase_at(tl.onset - 1e-4) == 'S1'
    assert tl.phase_at(0.5 * (tl.onset + liftoff)) == 'SNAPPING'
    assert tl.phase_at(liftoff + 1e-6) == 'AIRBORNE'
    keys = [name for name, _t in tl.key_instants()]
    assert keys[:4] == ['S1', 'onset', 'mid-snap', 'liftoff']
    png = Image.open(tmp_path / 'shapes.png')
    assert png.format == 'PNG' and png.size[0] > 800
    # consecutive snap frames differ: the structure moves in every one
    frames = []
    for k in range(LEAD := 4, LEAD + 6):
        gif.seek(k)
        frames.append(np.asarray(gif.convert('L'), dtype=float))
    assert all(np.abs(a - b).sum() > 0 for a, b in itertools.pairwise(frames))


def test_animate_without_liftoff_is_one_line_exit_2(tmp_path, capsys):
    """A run whose feet never leave the ground: nothing to animate, one line, exit 2."""
    from test_bag_io import INFO, synthetic_traj

    from jumper_analysis.bags import write as bag_write
    traj = synthetic_traj(n=40)          # ends before the force reaches zero
    bag_write.write_trajectory_bag(tmp_path / 'run', traj, INFO)
    assert analyze_bag.main([str(tmp_path / 'run'), '--animate', str(tmp_path / 'a')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'no liftoff' in err


def test_fractions_prefer_the_simulators_samples():
    """The springs' colours come from /jumper/samples (xi_f1, xi_f2 at the sample stamps)
    where the bag has it, else from the drivers' /jumper/<driver>/fraction."""
    from types import SimpleNamespace as Ns

    def stamp(t):
        return Ns(header=Ns(stamp=Ns(sec=int(t), nanosec=round((t % 1) * 1e9))))

    samples = [(0, Ns(**vars(stamp(t)), name=['z_top_m', 'xi_f1', 'xi_f2'],
                      position=[0.1, x1, x2]))
               for t, x1, x2 in ((1.25, 0.2, 0.0), (1.5, 0.6, 0.1))]
    fraction = [(int(2e9), Ns(data=0.9))]

    class Bag:
        def __init__(self, topics):
            self.topics = topics

        def decoded(self, topic):
            return self.topics.get(topic, [])
    both = Bag({'/jumper/samples': samples, '/jumper/f1/fraction': fraction})
    fr = series.fractions_of(both)
    np.testing.assert_allclose(fr['f1'][0], [1.25, 1.5])
    np.testing.assert_allclose(fr['f1'][1], [0.2, 0.6])
    np.testing.assert_allclose(fr['f2_right'][1], [0.0, 0.1])
    only_driver = series.fractions_of(Bag({'/jumper/f1/fraction': fraction}))
    assert list(only_driver) == ['f1'] and list(only_driver['f1'][1]) == [0.9]
