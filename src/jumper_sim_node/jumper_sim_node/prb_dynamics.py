"""Equations of motion of the pseudo-rigid-body half model (Santer Eqs. 4-14), generalised.

Generalised coordinates of the half model: the corner rotation ``theta`` (see
prb_kinematics) and the height ``z`` of the foot tips above the ground (0 while the feet are
on the ground). Two corner masses m; vertical heights ``z + x_b(theta)``, ``z + x_t(theta)``;
both corners move horizontally by ``y(theta)``.

Per half model, with A, B of Eq. 14 and D = m (x_b' + x_t'), E = m (x_b'' + x_t''):

    kinetic energy T = 1/2 A thd^2 + D thd zd + m zd^2
    theta:  A thdd + D zdd + B thd^2          = Q(theta, thd)
    z:      D thdd + 2m zdd + E thd^2         = -2 m g + lam        (lam: ground force per foot)
    Q = 2 M_ls - 2 M_tape(theta) - n2 F2(x2) x2' - s1 F1(x1) x1' - m g (x_b' + x_t') - c thd

In contact (z = zd = zdd = 0) the theta equation is the paper's Eq. 14 (with M_tape = M* on
the post-buckled plateau and g = 0 for the paper's Eq. 4), and lam = m (xdd_b + xdd_t) + 2 m g
is the vertical momentum balance. In flight lam = 0 and both equations are solved together.

n2 = F2 springs per half (default 1; the paper prints 2), s1 = share of F1 per half (0.5).
Actuator forces come from jumper_actuation.niti (the one implementation of Eqs. 1-2).

:func:`q_terms`, :func:`contact_terms` and :func:`flight_terms` are these equations, written
once on plain arithmetic (with prb_kinematics.kinematic_terms and mass_terms): the
vectorised functions below evaluate them on numpy arrays (designs, time series),
:class:`ScalarPrb` on one state in plain floats (``math``, no numpy: the fast path of every
hot loop). Only the constitutive laws have two evaluations, each from the same data: the
tape law's points (TapeLaw.moment_at / ScalarPrb.tape_moment) and jumper_actuation.niti's
array and scalar forms of Eqs. 1-2; the tests hold them equal.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from jumper_actuation import niti
from jumper_description.description import Description, NitiSpring, TapeLaw

from .prb_kinematics import (FLOAT_OPS, Geometry, Kinematics, generalized_mass, kinematic_terms,
                             kinematics, leaf_energy, mass_terms)


@dataclass(frozen=True)
class PrbParameters:
    geometry: Geometry
    tape_law: TapeLaw
    niti: NitiSpring
    f2_count: float          # F2 springs per half model
    f1_share: float          # share of F1 per half model
    gravity: float           # m/s^2 (0 reproduces the paper's Eq. 4)
    unilateral: bool         # True: actuators exert no cold force ("without reset actuation")
    damping: float = 0.0     # viscous coefficient on theta, N m s/rad per half

    @classmethod
    def from_description(cls, d: Description, *, case: str = 'with', gravity: float | None = None,
                         f2_springs_per_half: float | None = None, damping: float = 0.0
                         ) -> 'PrbParameters':
        """``case``: 'with' (NiTi cold force as Eq. 2) or 'without' (F_cold = 0)."""
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        return cls(geometry=Geometry.from_description(d), tape_law=d.tape_law,
                   niti=d.actuation.niti,
                   f2_count=(d.actuation.f2_springs_per_half if f2_springs_per_half is None
                             else f2_springs_per_half),
                   f1_share=d.actuation.f1_share_per_half,
                   gravity=d.environment.gravity if gravity is None else gravity,
                   unilateral=(case == 'without'), damping=damping)


def actuator_force(p: PrbParameters, x, xi):
    """Force of one NiTi spring at extension x and fraction xi, honouring ``unilateral``."""
    if p.unilateral:
        return np.clip(xi, 0.0, 1.0) * niti.hot_force(p.niti, x)
    return niti.force(p.niti, x, xi)


def actuator_energy(p: PrbParameters, x, xi):
    """Elastic energy of one NiTi spring at fixed fraction, J."""
    if p.unilateral:
        return np.clip(xi, 0.0, 1.0) * niti.hot_energy(p.niti, x)
    return niti.energy(p.niti, x, xi)


# ------------------------------------------------------------------------------------------
# The equations, once (floats or arrays)
# ------------------------------------------------------------------------------------------
def q_terms(m_tape, m_leaf, f1, x1_d, f2, x2_d, sd, thd, n2, s1, mg, c_damp):
    """Q = 2 M_ls - 2 M_tape - n2 F2 x2' - s1 F1 x1' - m g (x_b' + x_t') - c thd, with the
    forces of one F1 / F2 spring (F1 = 0 when it exerts none) and sd = x_b' + x_t'."""
    return 2.0 * m_leaf - 2.0 * m_tape - n2 * f2 * x2_d - s1 * f1 * x1_d - mg * sd - c_damp * thd


def contact_terms(A, B, q, thd, m, gravity, sd, sdd):
    """Feet on the ground: (theta_ddot, lam per foot), lam = m (xdd_b + xdd_t) + 2 m g."""
    w2 = thd * thd
    thdd = (q - B * w2) / A
    return thdd, m * (sd * thdd + sdd * w2) + 2.0 * m * gravity


def flight_terms(A, B, q, thd, m, gravity, sd, sdd):
    """Airborne (lam = 0): (theta_ddot, z_ddot) from the 2x2 mass matrix [[A, D], [D, 2m]],
    D = m sd, with the z equation's E thd^2, E = m sdd."""
    w2 = thd * thd
    D = m * sd
    r1 = q - B * w2
    r2 = -2.0 * m * gravity - m * sdd * w2
    det = A * 2.0 * m - D * D
    return (r1 * 2.0 * m - D * r2) / det, (A * r2 - D * r1) / det


def kinetic_terms(A, sd, thd, zd, m):
    """T of the half model: 1/2 A thd^2 + D thd zd + m zd^2, D = m sd."""
    return 0.5 * A * thd * thd + m * sd * thd * zd + m * zd * zd


# ------------------------------------------------------------------------------------------
# Vectorised (numpy arrays)
# ------------------------------------------------------------------------------------------
def generalized_force(p: PrbParameters, k: Kinematics, theta_dot, xi1, xi2,
                      f1_active=True):
    """Q of the theta equation (per half model), N m. ``f1_active=False``: F1 exerts no
    force (the paper's snap: the folds outrun the contracting actuator)."""
    f1 = actuator_force(p, k.x1, xi1) if f1_active else 0.0
    return q_terms(p.tape_law.moment_at(k.theta), k.m_leaf, f1, k.x1_d,
                   actuator_force(p, k.x2, xi2), k.x2_d, k.xb_d + k.xt_d, theta_dot,
                   p.f2_count, p.f1_share, p.geometry.m * p.gravity, p.damping)


def _terms(p: PrbParameters, theta, theta_dot, xi1, xi2, f1_active):
    k = kinematics(p.geometry, theta)
    A, B = generalized_mass(p.geometry, k)
    q = generalized_force(p, k, theta_dot, xi1, xi2, f1_active)
    return k, A, B, q, k.xb_d + k.xt_d, k.xb_dd + k.xt_dd


def contact_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                         f1_active=True):
    """Feet on the ground: (theta_ddot, lam per foot, k) with lam = m (xdd_b + xdd_t) + 2 m g."""
    k, A, B, q, sd, sdd = _terms(p, theta, theta_dot, xi1, xi2, f1_active)
    thdd, lam = contact_terms(A, B, q, theta_dot, p.geometry.m, p.gravity, sd, sdd)
    return thdd, lam, k


def flight_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                        f1_active=True):
    """Airborne (lam = 0): (theta_ddot, z_ddot, k) from the 2x2 mass matrix."""
    k, A, B, q, sd, sdd = _terms(p, theta, theta_dot, xi1, xi2, f1_active)
    thdd, zdd = flight_terms(A, B, q, theta_dot, p.geometry.m, p.gravity, sd, sdd)
    return thdd, zdd, k


def kinetic_energy(p: PrbParameters, theta, theta_dot, z_dot=0.0):
    """T of the half model, J."""
    k = kinematics(p.geometry, theta)
    A, _ = generalized_mass(p.geometry, k)
    return kinetic_terms(A, k.xb_d + k.xt_d, theta_dot, z_dot, p.geometry.m)


def potential_energy(p: PrbParameters, theta, z=0.0, xi1=0.0, xi2=0.0, f1_active=True):
    """V of the half model at fixed actuator fractions: leaf + 2 tape ends + actuators +
    gravity, J. Its theta-derivative is -Q without damping."""
    k = kinematics(p.geometry, theta)
    v = leaf_energy(p.geometry, theta) + 2.0 * p.tape_law.energy_at(k.theta)
    v = v + p.f2_count * actuator_energy(p, k.x2, xi2)
    if f1_active:
        v = v + p.f1_share * actuator_energy(p, k.x1, xi1)
    return v + p.geometry.m * p.gravity * (2.0 * z + k.xb + k.xt)


# ------------------------------------------------------------------------------------------
# The scalar fast path
# ------------------------------------------------------------------------------------------
class ScalarKinematics(NamedTuple):
    """prb_kinematics.Kinematics at one theta, as plain floats (same fields)."""

    theta: float
    phi: float
    c: float
    c_d: float
    c_dd: float
    xb: float
    xb_d: float
    xb_dd: float
    xt: float
    xt_d: float
    xt_dd: float
    y: float
    y_d: float
    y_dd: float
    x1: float
    x1_d: float
    x2: float
    x2_d: float
    m_leaf: float


class ScalarPrb:
    """This module's equations at one state, in plain floats with ``math`` (no numpy): the
    one fast path of the hot loops (prb_snap's RK4, the cycle's integrator and samples).

    The same equations (kinematic_terms, mass_terms, q_terms, contact_terms, flight_terms,
    kinetic_terms) for a PrbParameters with scalar fields: the full piecewise tape law
    (TapeLaw.moment_at / energy_at: linear continuation below the first point, constant
    beyond the last), F1 and F2 with their fractions and the unilateral switch
    (jumper_actuation.niti's scalar laws), gravity and damping.
    """

    def __init__(self, p: PrbParameters):
        g = p.geometry
        self.p = p
        self.a, self.b, self.alpha = float(g.a), float(g.b), float(g.alpha)
        self.l1, self.l2, self.l0 = float(g.l1), float(g.l2), float(g.l0)
        self.ei, self.m = float(g.ei), float(g.m)
        self.gravity, self.damping = float(p.gravity), float(p.damping)
        self.f2_count, self.f1_share = float(p.f2_count), float(p.f1_share)
        self.unilateral = bool(p.unilateral)
        self.spring = p.niti
        r = [float(v) for v in p.tape_law.rotation]
        mo = [float(v) for v in p.tape_law.moment]
        self._r, self._mo = r, mo
        self._k = [(mo[i + 1] - mo[i]) / (r[i + 1] - r[i]) for i in range(len(r) - 1)]
        cum = [0.0]
        for i in range(len(r) - 1):
            cum.append(cum[-1] + 0.5 * (mo[i + 1] + mo[i]) * (r[i + 1] - r[i]))
        self._cum = cum
        self._geo = (self.a, self.b, self.alpha, self.l1, self.l2, self.l0, self.ei, *FLOAT_OPS)
        self._mg = self.m * self.gravity

    # -- laws ----------------------------------------------------------------------------
    def tape_moment(self, th: float) -> float:
        """TapeLaw.moment_at(th), N m."""
        r = self._r
        if th >= r[-1]:
            return self._mo[-1]
        if th < r[0]:
            return self._mo[0] + self._k[0] * (th - r[0])
        i = bisect.bisect_right(r, th) - 1
        return self._mo[i] + self._k[i] * (th - r[i])

    def tape_energy(self, th: float) -> float:
        """TapeLaw.energy_at(th), J (one tape end)."""
        r = self._r
        if th < r[0]:
            d = th - r[0]
            return self._mo[0] * d + 0.5 * self._k[0] * d * d
        i = bisect.bisect_right(r, th) - 1
        d = th - r[i]
        if i >= len(self._k):
            return self._cum[i] + self._mo[i] * d
        return self._cum[i] + self._mo[i] * d + 0.5 * self._k[i] * d * d

    def actuator_force(self, x: float, xi: float) -> float:
        """prb_dynamics.actuator_force for floats, N."""
        if self.unilateral:
            return 0.0 if xi <= 0.0 else niti._clip01(xi) * niti.hot_force_scalar(self.spring, x)
        if xi == 0.0:       # (1 - 0) F_cold + 0 F_hot, to the bit
            return niti.cold_force_scalar(self.spring, x)
        return niti.force_scalar(self.spring, x, xi)

    def actuator_energy(self, x: float, xi: float) -> float:
        """prb_dynamics.actuator_energy for floats, J."""
        if self.unilateral:
            return niti._clip01(xi) * niti.hot_energy_scalar(self.spring, x)
        return niti.energy_scalar(self.spring, x, xi)

    # -- kinematics ----------------------------------------------------------------------
    def kinematics(self, th: float) -> ScalarKinematics:
        """prb_kinematics.kinematics at one theta."""
        return ScalarKinematics(*kinematic_terms(th, *self._geo))

    def generalized_mass(self, k: ScalarKinematics):
        """(A, B) of Eq. 14 (prb_kinematics.mass_terms)."""
        return mass_terms(self.m, k.xb_d, k.xb_dd, k.xt_d, k.xt_dd, k.y_d, k.y_dd)

    # -- the equations of motion ---------------------------------------------------------
    def point(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
              f1_active: bool = True):
        """Everything at one state in one pass: (kinematics, A, B, Q, F1, F2) with F1, F2
        the force of one F1 / F2 spring (F1 = 0 when not active). Accelerations from these:
        :meth:`contact_from` / :meth:`flight_from`."""
        k = self.kinematics(th)
        A, B = self.generalized_mass(k)
        f2 = self.actuator_force(k.x2, xi2)
        f1 = self.actuator_force(k.x1, xi1) if f1_active else 0.0
        q = q_terms(self.tape_moment(th), k.m_leaf, f1, k.x1_d, f2, k.x2_d, k.xb_d + k.xt_d,
                    thd, self.f2_count, self.f1_share, self._mg, self.damping)
        return k, A, B, q, f1, f2

    def contact_from(self, k: ScalarKinematics, A: float, B: float, q: float, thd: float):
        """(theta_ddot, lam per foot) from the terms of :meth:`point`."""
        return contact_terms(A, B, q, thd, self.m, self.gravity, k.xb_d + k.xt_d,
                             k.xb_dd + k.xt_dd)

    def flight_from(self, k: ScalarKinematics, A: float, B: float, q: float, thd: float):
        """(theta_ddot, z_ddot) from the terms of :meth:`point`."""
        return flight_terms(A, B, q, thd, self.m, self.gravity, k.xb_d + k.xt_d,
                            k.xb_dd + k.xt_dd)

    def _core(self, th, thd, xi1, xi2, f1_active):
        """(A, B, Q, x_b' + x_t', x_b'' + x_t'') at (th, thd): the integrators' inner loop,
        the same equations as :meth:`point` without building a ScalarKinematics."""
        (_, _, _, _, _, _, xb_d, xb_dd, _, xt_d, xt_dd, _, y_d, y_dd, x1, x1_d, x2, x2_d,
         m_leaf) = kinematic_terms(th, *self._geo)
        A, B = mass_terms(self.m, xb_d, xb_dd, xt_d, xt_dd, y_d, y_dd)
        f1 = self.actuator_force(x1, xi1) if f1_active else 0.0
        sd = xb_d + xt_d
        q = q_terms(self.tape_moment(th), m_leaf, f1, x1_d, self.actuator_force(x2, xi2),
                    x2_d, sd, thd, self.f2_count, self.f1_share, self._mg, self.damping)
        return A, B, q, sd, xb_dd + xt_dd

    def generalized_force(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                          f1_active: bool = True) -> float:
        """Q of the theta equation (prb_dynamics.generalized_force), N m."""
        return self._core(th, thd, xi1, xi2, f1_active)[2]

    def contact(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                f1_active: bool = True):
        """(theta_ddot, lam per foot): prb_dynamics.contact_acceleration."""
        A, B, q, sd, sdd = self._core(th, thd, xi1, xi2, f1_active)
        return contact_terms(A, B, q, thd, self.m, self.gravity, sd, sdd)

    def flight(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
               f1_active: bool = True):
        """(theta_ddot, z_ddot): prb_dynamics.flight_acceleration."""
        A, B, q, sd, sdd = self._core(th, thd, xi1, xi2, f1_active)
        return flight_terms(A, B, q, thd, self.m, self.gravity, sd, sdd)

    # -- energies ------------------------------------------------------------------------
    def kinetic_energy(self, th: float, thd: float, zd: float = 0.0) -> float:
        """T of the half model (prb_dynamics.kinetic_energy), J."""
        k = self.kinematics(th)
        A, _ = self.generalized_mass(k)
        return kinetic_terms(A, k.xb_d + k.xt_d, thd, zd, self.m)

    def strain_energy(self, th: float) -> float:
        """Leaf + two tape ends of the half model, J."""
        phi = self.kinematics(th).phi
        return self.ei * phi * phi / (2.0 * self.a) + 2.0 * self.tape_energy(th)

    def potential_energy(self, th: float, z: float = 0.0, xi1: float = 0.0, xi2: float = 0.0,
                         f1_active: bool = True) -> float:
        """V of the half model (prb_dynamics.potential_energy), J."""
        k = self.kinematics(th)
        v = self.strain_energy(th) + self.f2_count * self.actuator_energy(k.x2, xi2)
        if f1_active:
            v += self.f1_share * self.actuator_energy(k.x1, xi1)
        return v + self.m * self.gravity * (2.0 * z + k.xb + k.xt)
