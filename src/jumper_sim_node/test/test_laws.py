"""The laws both structure models share (jumper_sim_node.laws): each law's float and array
forms agree to the bit, the tape law against closed forms (the points, its slopes, the
integral of its moment) and its landmarks are the table's, the restitution rule's
threshold."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.laws.actuator import ActuatorLaw, Fractions, spring_laws
from jumper_sim_node.laws.contact import V_STICK, restitution
from jumper_sim_node.laws.leaf import leaf_energy, leaf_moment
from jumper_sim_node.laws.tape import TapeSpringLaw, tape_spring

D = load_description()
LAW = D.tape_law
#: below the first point, every breakpoint and either side of it, beyond the last
TH = np.unique(np.concatenate([np.linspace(-0.1, 1.6, 801), LAW.rotation,
                               np.array(LAW.rotation) + 1e-12, np.array(LAW.rotation) - 1e-12]))


def test_tape_law_floats_equal_arrays_bit_for_bit():
    t = tape_spring(LAW)
    assert t is tape_spring(LAW)                      # one per law
    for f in (t.moment, t.energy, t.stiffness):
        floats = np.array([f(float(x)) for x in TH])
        assert np.array_equal(floats, f(TH))


def test_tape_law_evaluation():
    """The points, constant beyond the table, linear below 0; the stiffness is the slope;
    the energy is the integral of the moment (trapezoid on a fine grid)."""
    t = tape_spring(LAW)
    assert LAW.lock_moment == pytest.approx(0.650)
    assert LAW.post_buckled_moment == pytest.approx(0.050)
    assert t.moment(LAW.lock_rotation) == pytest.approx(0.650)
    assert t.moment(math.radians(20)) == pytest.approx(0.050)
    assert t.moment(math.radians(80)) == pytest.approx(0.050)
    k0 = 0.650 / LAW.lock_rotation
    assert t.moment(-0.01) == pytest.approx(-k0 * 0.01)
    assert t.stiffness(0.01) == pytest.approx(k0)
    assert t.stiffness(math.radians(80)) == 0.0
    th = np.linspace(-0.02, math.radians(60), 200001)
    m = t.moment(th)
    num = np.concatenate([[0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(th))])
    num -= np.interp(0.0, th, num)
    assert np.allclose(t.energy(th), num, atol=1e-8)
    assert np.allclose(np.gradient(t.energy(th), th)[1:-1], m[1:-1], atol=2e-3)
    assert isinstance(t.moment(0.01), float) and t.moment(np.array([0.01, 0.02])).shape == (2,)


def test_tape_law_landmarks():
    t = TapeSpringLaw(LAW)
    i = int(np.argmax(LAW.moment))
    assert t.lock_rotation == LAW.rotation[i] and t.lock_moment == LAW.lock_moment
    assert t.moment(LAW.rotation[-1] + 1.0) == LAW.moment[-1]          # constant beyond
    k0 = (LAW.moment[1] - LAW.moment[0]) / (LAW.rotation[1] - LAW.rotation[0])
    assert t.moment(LAW.rotation[0] - 0.01) == pytest.approx(LAW.moment[0] - 0.01 * k0)
    # the kinks: breakpoints where the slope changes, among them the peak and the drop's foot
    assert set(t.kinks) <= set(LAW.rotation) and t.lock_rotation in t.kinks
    assert t.buckled_rotation in t.kinks and t.buckled_rotation > t.lock_rotation
    j = list(LAW.rotation).index(t.buckled_rotation)
    assert LAW.moment[j] < LAW.moment[j - 1] and LAW.moment[j + 1] >= LAW.moment[j]
    # the tangent is the segment's slope off the kinks, the energy's derivative the moment
    mid = 0.5 * (LAW.rotation[1] + LAW.rotation[2])
    slope = (LAW.moment[2] - LAW.moment[1]) / (LAW.rotation[2] - LAW.rotation[1])
    assert t.tangent(mid) == pytest.approx(slope, rel=1e-6)
    h = 1e-7
    assert (t.energy(mid + h) - t.energy(mid - h)) / (2 * h) == pytest.approx(t.moment(mid),
                                                                            rel=1e-7)


@pytest.mark.parametrize('unilateral', [False, True])
def test_actuator_law_floats_equal_arrays(unilateral):
    law = ActuatorLaw(D.actuation.niti, unilateral)
    x = np.concatenate([np.linspace(-0.01, 0.08, 91), [0.0, 1e-12, -1e-12]])
    for xi in (-0.2, 0.0, 0.37, 1.0, 1.4):
        for fs, fv in ((law.force_scalar, law.force), (law.energy_scalar, law.energy)):
            got = np.array([fs(float(v), xi) for v in x])
            assert np.allclose(got, fv(x, xi), rtol=1e-14, atol=0.0), (fs.__name__, xi)
    if unilateral:
        assert law.force_scalar(0.02, 0.0) == 0.0 and law.energy_scalar(0.02, 0.0) == 0.0


def test_spring_laws_hold_the_fraction_and_slacken_f1():
    law = ActuatorLaw(D.actuation.niti)
    fr = Fractions()
    f1, k1, e1 = spring_laws(law, fr, 1)
    f2, _, e2 = spring_laws(law, fr, 2)
    fr.xi1, fr.xi2 = 0.4, 0.7
    assert f1(0.01) == law.force_scalar(0.01, 0.4) and f2(0.01) == law.force_scalar(0.01, 0.7)
    assert e1(np.array([0.01])) == law.energy_scalar(0.01, 0.4)      # one value: scalar
    assert np.array_equal(e2(np.array([0.01, 0.02])), law.energy(np.array([0.01, 0.02]), 0.7))
    assert k1(0.01) == pytest.approx((law.force_scalar(0.01 + 1e-6, 0.4)
                                      - law.force_scalar(0.01 - 1e-6, 0.4)) / 2e-6, rel=1e-6)
    fr.f1_taut = False
    assert f1(0.01) == 0.0 and k1(0.01) == 0.0 and e1(0.01) == 0.0
    assert f2(0.01) == law.force_scalar(0.01, 0.7)


def test_leaf_law_is_eq12():
    ei, a = D.leaf.bending_stiffness, D.leaf.length
    phi = np.linspace(0.1, 2.0, 7)
    assert np.array_equal(leaf_moment(ei, a, phi), ei * phi / a)
    h = 1e-7
    assert (leaf_energy(ei, a, 1.0 + h) - leaf_energy(ei, a, 1.0 - h)) / (2 * h) == \
        pytest.approx(leaf_moment(ei, a, 1.0), rel=1e-8)


def test_restitution_is_plastic_below_v_stick():
    assert restitution(0.5, -2.0 * V_STICK) == 0.5
    assert restitution(0.5, -V_STICK) == 0.5
    assert restitution(0.5, -math.nextafter(V_STICK, 0.0)) == 0.0
