"""The beam's own outline in the markers (issue 11: the shapes come from the model itself):
the engine attaches BeamModel.shape to the samples on its outline grid, and
outline.beam_lines draws it in the pseudo-rigid lines' frame and parts. A leaf held circular
is the PRB model, so its outline must be the PRB's lines of theta."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.cycle.engine import CycleEngine
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.outline import beam_lines, structure_lines
from jumper_sim_node.models.prb.kinematics import Geometry

D = load_description()
G = Geometry.from_description(D)


@pytest.fixture(scope='module')
def snap_samples():
    """A circular-leaf beam released in paper mode, outlines on every 5th sample."""
    eng = CycleEngine(BeamModel(D, 'with', circular=True), D, start='paper')
    eng.shape_ratio = 5
    eng.release()
    return eng.advance(2e-3, 0.0, 0.0)


def test_outlines_on_the_grid_only(snap_samples):
    r = 20000.0
    for s in snap_samples:
        j = round(s.t * r)
        assert (s.shape is not None) == (j % 5 == 0), s.t
    assert sum(s.shape is not None for s in snap_samples) >= 7


def test_circular_beam_outline_is_the_prb_lines_of_theta(snap_samples):
    """Same parts in the same order; tapes, feet, F1 and F2 the PRB's points to 1e-7 m (the
    constraints hold to ~5e-9 m); the leaf's nodes on the PRB arc (through its ends, at the
    arc's radius from its centre) and its end points the arc's."""
    for s in (x for x in snap_samples if x.shape is not None):
        beam = beam_lines(s.shape())
        prb = structure_lines(G, s.theta, s.z)
        assert [p for p, *_ in beam] == [p for p, *_ in prb]
        for (part, beam_pts, *_), (_, prb_pts, *_) in zip(beam, prb):
            if part == 'leaf':
                pb, pp = np.array(beam_pts), np.array(prb_pts)
                assert np.allclose(pb[[0, -1]], pp[[0, -1]], atol=1e-7)
                mid = pp[len(pp) // 2]
                chord = pp[-1] - pp[0]
                # circle through the ends and the midpoint of the PRB arc
                a, b, c = pp[0], mid, pp[-1]
                d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
                if abs(d) < 1e-12 * np.dot(chord, chord):
                    continue                          # a straight leaf
                ux = (np.dot(a, a) * (b[1] - c[1]) + np.dot(b, b) * (c[1] - a[1])
                      + np.dot(c, c) * (a[1] - b[1])) / d
                uy = (np.dot(a, a) * (c[0] - b[0]) + np.dot(b, b) * (a[0] - c[0])
                      + np.dot(c, c) * (b[0] - a[0])) / d
                rad = math.hypot(a[0] - ux, a[1] - uy)
                dist = np.hypot(pb[:, 0] - ux, pb[:, 1] - uy)
                assert np.allclose(dist, rad, rtol=1e-6), part
            else:
                assert np.allclose(beam_pts, prb_pts, atol=1e-7), part


def test_free_leaf_outline_bends_and_keeps_its_ends():
    """The free leaf's outline: its end nodes are the corners, its length the leaf's (an
    inextensible elastica to 1e-4), and the feet stand on the ground at rest in S1."""
    m = BeamModel(D, 'with')
    s1 = m.equilibrium('s1')
    leaf, cb, ct, _mb, _mt, _ab, _at, foot = m.shape(s1)
    leaf = np.array(leaf)
    assert np.allclose(leaf[0], cb, atol=1e-12) and np.allclose(leaf[-1], ct, atol=1e-12)
    length = float(np.sum(np.hypot(*np.diff(leaf, axis=0).T)))
    assert length == pytest.approx(D.leaf.length, rel=1e-4)
    assert abs(foot[1]) < 1e-9


def test_the_feet_slide_as_the_prb_feet(snap_samples):
    """y_foot (the foot's distance from the axis, /jumper/samples y_foot_m) of the circular
    beam is the PRB's (b/2 + L2) cos(theta), and its rate -(b/2 + L2) sin(theta) theta_dot."""
    arm = 0.5 * D.tape.length + D.corner.l2
    for s in snap_samples[::10]:
        assert s.y_foot == pytest.approx(arm * math.cos(s.theta), abs=1e-7)
        assert s.y_foot_dot == pytest.approx(-arm * math.sin(s.theta) * s.theta_dot,
                                             rel=2e-3, abs=1e-5)
