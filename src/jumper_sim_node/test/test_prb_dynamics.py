"""The PRB equations of motion are Lagrange's equations of their own energies."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_actuation.laws import niti
from jumper_description import load_description
from jumper_sim_node.models.prb.dynamics import (
    PrbParameters,
    ScalarKinematics,
    ScalarPrb,
    actuator_energy,
    actuator_force,
    contact_acceleration,
    flight_acceleration,
    generalized_force,
    kinetic_energy,
    potential_energy,
)
from jumper_sim_node.models.prb.kinematics import generalized_mass, kinematics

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


# -- the scalar fast path ---------------------------------------------------------------
def _theta_grid():
    """Through the straight-leaf angle (sinc series branch), every tape breakpoint (and
    either side of it), below the first point and beyond the last."""
    r = np.asarray(D.tape_law.rotation, dtype=float)
    near = [x + d for x in list(r) + [D.straight_leaf_angle]
            for d in (-1e-3, -1e-7, 0.0, 1e-7, 1e-3)]
    return np.concatenate([np.radians(np.linspace(-3.0, 60.0, 127)), near,
                           [r[0] - 0.2, r[-1] + 0.3]])


def _close(x, ref):
    x, ref = np.asarray(x), np.asarray(ref)
    return np.all(np.abs(x - ref) <= 1e-12 * (np.abs(ref) + np.max(np.abs(ref)) * 1e-3))


@pytest.mark.parametrize('case,gravity,f2,damping', [
    ('with', None, None, 0.0), ('without', None, None, 0.0), ('with', 0.0, 2, 0.004),
    ('without', 9.81, 0, 0.004), ('with', 9.81, None, 0.004)])
def test_scalar_prb_equals_the_vectorised_functions(case, gravity, f2, damping):
    p = PrbParameters.from_description(D, case=case, gravity=gravity, f2_springs_per_half=f2,
                                       damping=damping)
    s = ScalarPrb(p)
    th = _theta_grid()
    rng = np.random.default_rng(7)
    thd = rng.uniform(-60.0, 150.0, th.size)
    zd = rng.uniform(-2.0, 2.0, th.size)
    z = rng.uniform(0.0, 0.05, th.size)
    k = kinematics(p.geometry, th)
    assert _close([s.tape.moment(a) for a in th], s.tape.moment(np.asarray(th)))
    assert _close([s.tape.energy(a) for a in th], s.tape.energy(np.asarray(th)))
    sk = [s.kinematics(a) for a in th]
    for name in ScalarKinematics._fields:
        assert _close([getattr(v, name) for v in sk], getattr(k, name)), name
    A, B = generalized_mass(p.geometry, k)
    am = np.array([s.generalized_mass(v) for v in sk])
    assert _close(am[:, 0], A) and _close(am[:, 1], B)
    assert _close([s.kinetic_energy(a, b, c) for a, b, c in zip(th, thd, zd)],
                  kinetic_energy(p, th, thd, zd))
    for xi in [(0.0, 0.0), (0.3, 0.8), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]:
        for f1 in (True, False):
            q = generalized_force(p, k, thd, *xi, f1_active=f1)
            assert _close([s.generalized_force(a, b, *xi, f1) for a, b in zip(th, thd)], q)
            ct, cl, _ = contact_acceleration(p, th, thd, *xi, f1_active=f1)
            ft, fz, _ = flight_acceleration(p, th, thd, *xi, f1_active=f1)
            got = np.array([s.contact(a, b, *xi, f1) for a, b in zip(th, thd)])
            fgot = np.array([s.flight(a, b, *xi, f1) for a, b in zip(th, thd)])
            pts = [s.point(a, b, *xi, f1) for a, b in zip(th, thd)]
            assert _close([pt[2] for pt in pts], q)
            pgot = np.array([s.contact_from(*pt[:3], b) for pt, b in zip(pts, thd)])
            pfgot = np.array([s.flight_from(*pt[:3], b) for pt, b in zip(pts, thd)])
            for x, ref in ((got[:, 0], ct), (got[:, 1], cl), (fgot[:, 0], ft),
                           (fgot[:, 1], fz), (pgot[:, 0], ct), (pgot[:, 1], cl),
                           (pfgot[:, 0], ft), (pfgot[:, 1], fz)):
                assert _close(x, ref), (xi, f1)
            f1_ref = actuator_force(p, k.x1, xi[0]) if f1 else 0.0 * th
            assert _close([pt[3] for pt in pts], f1_ref)
            assert _close([pt[4] for pt in pts], actuator_force(p, k.x2, xi[1]))
            v = potential_energy(p, th, z, *xi, f1_active=f1)
            assert _close([s.potential_energy(a, c, *xi, f1) for a, c in zip(th, z)], v)
            f = [s.actuator.force_scalar(x, xi[1]) for x in k.x2]
            assert _close(f, actuator_force(p, k.x2, xi[1]))
            e = [s.actuator.energy_scalar(x, xi[0]) for x in k.x1]
            assert _close(e, actuator_energy(p, k.x1, xi[0]))


def test_niti_scalar_laws_equal_the_vectorised_ones():
    sp = D.actuation.niti
    x = np.concatenate([np.linspace(-0.01, 0.08, 91), [0.0, 1e-12, -1e-12]])
    for fs, fv in ((niti.hot_force_scalar, niti.hot_force), (niti.cold_force_scalar,
                                                               niti.cold_force),
                   (niti.hot_energy_scalar, niti.hot_energy),
                   (niti.cold_energy_scalar, niti.cold_energy)):
        got = np.array([fs(sp, v) for v in x])
        assert np.allclose(got, fv(sp, x), rtol=1e-14, atol=0.0), fs.__name__
    for xi in (-0.2, 0.0, 0.37, 1.0, 1.4):
        for fs, fv in ((niti.force_scalar, niti.force), (niti.energy_scalar, niti.energy)):
            got = np.array([fs(sp, v, xi) for v in x])
            assert np.allclose(got, fv(sp, x, xi), rtol=1e-14, atol=0.0), (fs.__name__, xi)
