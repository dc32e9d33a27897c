"""PRB kinematics against the paper's closed forms and their exact derivatives."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics, leaf_energy

G = Geometry.from_description(load_description())
TH = np.linspace(math.radians(-3), math.radians(40), 401)


def test_paper_closed_forms():
    k = kinematics(G, TH)
    phi = math.pi - 2 * G.alpha - 2 * TH
    c = np.where(np.abs(phi) > 1e-12, 2 * G.a / np.where(phi == 0, 1, phi) * np.sin(phi / 2), G.a)
    assert np.allclose(k.c, c, rtol=1e-12)
    assert np.allclose(k.x1, c - G.b * np.sin(TH) - G.l0)                       # Eq. 6
    assert np.allclose(k.x2, c + 2 * G.l1 * np.sin(TH) - G.l0)                  # Eq. 7
    assert np.allclose(k.m_leaf, G.ei / G.a * phi)                              # Eq. 12


@pytest.mark.parametrize('name', ['c', 'xb', 'xt', 'y', 'x1', 'x2'])
def test_first_derivatives_exact(name):
    h = 1e-6
    k0 = kinematics(G, TH)
    kp, km = kinematics(G, TH + h), kinematics(G, TH - h)
    fd = (getattr(kp, name) - getattr(km, name)) / (2 * h)
    assert np.allclose(getattr(k0, name + '_d'), fd, atol=1e-8)


@pytest.mark.parametrize('name', ['c', 'xb', 'xt', 'y'])
def test_second_derivatives_exact(name):
    h = 1e-5
    kp, km = kinematics(G, TH + h), kinematics(G, TH - h)
    fd = (getattr(kp, name + '_d') - getattr(km, name + '_d')) / (2 * h)
    assert np.allclose(getattr(kinematics(G, TH), name + '_dd'), fd, atol=1e-7)


def test_through_straight_leaf():
    ts = G.straight_leaf_angle + np.array([-1e-4, -1e-9, 0.0, 1e-9, 1e-4])
    k = kinematics(G, ts)
    assert np.all(np.isfinite(k.c_dd))
    assert k.c[2] == pytest.approx(G.a)
    assert np.all(np.diff(k.c_d) < 0)      # chord derivative smooth and monotone there


def test_leaf_energy_derivative_is_minus_two_moments():
    h = 1e-6
    dU = (leaf_energy(G, TH + h) - leaf_energy(G, TH - h)) / (2 * h)
    assert np.allclose(dU, -2 * kinematics(G, TH).m_leaf, rtol=1e-7)
