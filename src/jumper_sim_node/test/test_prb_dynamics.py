"""The PRB equations of motion are Lagrange's equations of their own energies."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.prb_dynamics import (
    PrbParameters, contact_acceleration, flight_acceleration, generalized_force,
    kinetic_energy, potential_energy)
from jumper_sim_node.prb_kinematics import kinematics

D = load_description()
TH = np.linspace(math.radians(3.5), math.radians(33), 60)


@pytest.mark.parametrize('case', ['with', 'without'])
@pytest.mark.parametrize('xi', [(0.0, 0.0), (0.3, 0.8)])
def test_generalized_force_is_minus_potential_gradient(case, xi):
    p = PrbParameters.from_description(D, case=case)
    h = 1e-7
    dv = (potential_energy(p, TH + h, 0.0, *xi) - potential_energy(p, TH - h, 0.0, *xi)) / (2 * h)
    q = generalized_force(p, kinematics(p.geometry, TH), 0.0, *xi)
    assert np.allclose(q, -dv, rtol=1e-6, atol=1e-8)


def test_power_balance_in_contact_and_flight():
    """d(T + V)/dt = 0 along the flow (no damping, fixed fractions)."""
    p = PrbParameters.from_description(D, case='with')
    th, thd, zd = math.radians(12.0), 40.0, 0.3
    thdd, _, _ = contact_acceleration(p, th, thd)
    h = 1e-7
    dT_dth = (kinetic_energy(p, th + h, thd) - kinetic_energy(p, th - h, thd)) / (2 * h)
    dT_dthd = (kinetic_energy(p, th, thd + h) - kinetic_energy(p, th, thd - h)) / (2 * h)
    dV_dth = (potential_energy(p, th + h) - potential_energy(p, th - h)) / (2 * h)
    # contact is a workless constraint (z fixed): dE/dt = (dT/dth + dV/dth) thd + dT/dthd thdd
    assert abs((dT_dth + dV_dth) * thd + dT_dthd * thdd) < 1e-6 * abs(dT_dthd * thdd)
    thdd, zdd, _ = flight_acceleration(p, th, thd)
    dT_dzd = (kinetic_energy(p, th, thd, zd + h) - kinetic_energy(p, th, thd, zd - h)) / (2 * h)
    dT_dth = (kinetic_energy(p, th + h, thd, zd) - kinetic_energy(p, th - h, thd, zd)) / (2 * h)
    dT_dthd = (kinetic_energy(p, th, thd + h, zd) - kinetic_energy(p, th, thd - h, zd)) / (2 * h)
    dV_dz = 2 * p.geometry.m * p.gravity
    dE = (dT_dth + dV_dth) * thd + dT_dthd * thdd + dT_dzd * zdd + dV_dz * zd
    scale = abs(dT_dthd * thdd) + abs(dT_dzd * zdd)
    assert abs(dE) < 1e-6 * scale


def test_paper_eq14_at_release():
    """Eq. 14 with M* and g = 0: A thdd + B thd^2 + C + 2 M* = 0 at release (thd = 0)."""
    p = PrbParameters.from_description(D, case='without', gravity=0.0)
    th = D.snap.start_angle
    thdd, lam, k = contact_acceleration(p, th, 0.0, f1_active=False)
    A = p.geometry.m * (k.xb_d ** 2 + k.xt_d ** 2 + 2 * k.y_d ** 2)
    m_star = D.tape_law.post_buckled_moment
    assert A * thdd - 2 * k.m_leaf + 2 * m_star == pytest.approx(0, abs=1e-12)
    assert lam > 0   # the foot pushes on the ground: Eq. 15's R = -(..) m (xdd_b + xdd_t) < 0
