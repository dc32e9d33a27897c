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

:class:`ScalarPrb` is the same set of functions for one state in plain floats (``math``, no
numpy): the fast path of every hot loop, held equal to the vectorised functions by the tests.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from jumper_actuation import niti
from jumper_description.description import Description, NitiSpring, TapeLaw

from .prb_kinematics import Geometry, Kinematics, generalized_mass, kinematics, leaf_energy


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


def generalized_force(p: PrbParameters, k: Kinematics, theta_dot, xi1, xi2,
                      f1_active=True):
    """Q of the theta equation (per half model), N m. ``f1_active=False``: F1 exerts no
    force (the paper's snap: the folds outrun the contracting actuator)."""
    g = p.geometry
    q = 2.0 * k.m_leaf - 2.0 * p.tape_law.moment_at(k.theta)
    q = q - p.f2_count * actuator_force(p, k.x2, xi2) * k.x2_d
    if f1_active:
        q = q - p.f1_share * actuator_force(p, k.x1, xi1) * k.x1_d
    q = q - g.m * p.gravity * (k.xb_d + k.xt_d) - p.damping * theta_dot
    return q


def contact_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                         f1_active=True):
    """Feet on the ground: (theta_ddot, lam per foot, k) with lam = m (xdd_b + xdd_t) + 2 m g."""
    k = kinematics(p.geometry, theta)
    A, B = generalized_mass(p.geometry, k)
    q = generalized_force(p, k, theta_dot, xi1, xi2, f1_active)
    thdd = (q - B * theta_dot * theta_dot) / A
    m = p.geometry.m
    lam = (m * ((k.xb_d + k.xt_d) * thdd + (k.xb_dd + k.xt_dd) * theta_dot * theta_dot)
           + 2.0 * m * p.gravity)
    return thdd, lam, k


def flight_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                        f1_active=True):
    """Airborne (lam = 0): (theta_ddot, z_ddot, k) from the 2x2 mass matrix."""
    k = kinematics(p.geometry, theta)
    A, B = generalized_mass(p.geometry, k)
    m = p.geometry.m
    D = m * (k.xb_d + k.xt_d)
    E = m * (k.xb_dd + k.xt_dd)
    q = generalized_force(p, k, theta_dot, xi1, xi2, f1_active)
    r1 = q - B * theta_dot * theta_dot
    r2 = -2.0 * m * p.gravity - E * theta_dot * theta_dot
    det = A * 2.0 * m - D * D
    thdd = (r1 * 2.0 * m - D * r2) / det
    zdd = (A * r2 - D * r1) / det
    return thdd, zdd, k


def kinetic_energy(p: PrbParameters, theta, theta_dot, z_dot=0.0):
    """T of the half model, J."""
    k = kinematics(p.geometry, theta)
    A, _ = generalized_mass(p.geometry, k)
    m = p.geometry.m
    D = m * (k.xb_d + k.xt_d)
    return 0.5 * A * theta_dot ** 2 + D * theta_dot * z_dot + m * z_dot ** 2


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
    """This module's functions at one state, in plain floats with ``math`` (no numpy): the
    one fast path of the hot loops (prb_snap's RK4, prb_cycle's integrator and samples).

    Same equations as generalized_force / contact_acceleration / flight_acceleration /
    kinetic_energy / potential_energy, for a PrbParameters with scalar fields: the full
    piecewise tape law (TapeLaw.moment_at / energy_at: linear continuation below the first
    point, constant beyond the last), F1 and F2 with their fractions and the unilateral
    switch (jumper_actuation.niti's scalar laws), gravity and damping. The tests hold it equal
    to the vectorised functions to 1e-12.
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
        self._pi_2a = math.pi - 2.0 * self.alpha
        self._ei_a2 = 2.0 * self.ei / self.a
        self._consts = (self.a, self.m, self.l2, 0.5 * self.b, self.b, 2.0 * self.l1, self.l0,
                        self.m * self.gravity, self.damping)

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
        phi = self._pi_2a - 2.0 * th
        S, S1, S2 = _sinc3(0.5 * phi)
        a = self.a
        c, c_d, c_dd = a * S, -a * S1, a * S2
        sn, cs = math.sin(th), math.cos(th)
        l2 = self.l2
        xb, xb_d, xb_dd = l2 * sn, l2 * cs, -l2 * sn
        hb = 0.5 * self.b
        return ScalarKinematics(
            th, phi, c, c_d, c_dd, xb, xb_d, xb_dd, xb + c, xb_d + c_d, xb_dd + c_dd,
            -hb * cs, hb * sn, hb * cs, c - self.b * sn - self.l0, c_d - self.b * cs,
            c + 2.0 * self.l1 * sn - self.l0, c_d + 2.0 * self.l1 * cs, self.ei * phi / a)

    def generalized_mass(self, k: ScalarKinematics):
        """(A, B) of Eq. 14 (prb_kinematics.generalized_mass)."""
        m = self.m
        A = m * (k.xb_d * k.xb_d + k.xt_d * k.xt_d + 2.0 * k.y_d * k.y_d)
        B = m * (k.xb_d * k.xb_dd + k.xt_d * k.xt_dd + 2.0 * k.y_d * k.y_dd)
        return A, B

    # -- the equations of motion ---------------------------------------------------------
    def _core(self, th, thd, xi1, xi2, f1_active):
        """(A, B, Q, x_b' + x_t', x_b'' + x_t'') at (th, thd): the integrators' inner loop
        (constants unpacked once, no intermediate kinematics object)."""
        a, m, l2, hb, b, two_l1, l0, mg, c_damp = self._consts
        phi = self._pi_2a - 2.0 * th
        u = 0.5 * phi
        if abs(u) < 1e-3:
            uu = u * u
            S = 1.0 - uu / 6.0 + uu * uu / 120.0
            S1 = -u / 3.0 + u * uu / 30.0
            S2 = -1.0 / 3.0 + uu / 10.0
        else:
            s, co = math.sin(u), math.cos(u)
            S = s / u
            S1 = (u * co - s) / (u * u)
            S2 = (-u * u * s - 2.0 * u * co + 2.0 * s) / (u * u * u)
        c, c_d, c_dd = a * S, -a * S1, a * S2
        sn, cs = math.sin(th), math.cos(th)
        xb_d, xb_dd = l2 * cs, -l2 * sn
        xt_d, xt_dd = xb_d + c_d, xb_dd + c_dd
        y_d, y_dd = hb * sn, hb * cs
        A = m * (xb_d * xb_d + xt_d * xt_d + 2.0 * y_d * y_d)
        B = m * (xb_d * xb_dd + xt_d * xt_dd + 2.0 * y_d * y_dd)
        q = self._ei_a2 * phi - 2.0 * self.tape_moment(th)
        n2 = self.f2_count
        if n2 != 0.0:
            x2 = c + two_l1 * sn - l0
            if x2 > 0.0:
                q -= n2 * self.actuator_force(x2, xi2) * (c_d + two_l1 * cs)
        if f1_active:
            x1 = c - b * sn - l0
            if x1 > 0.0:
                q -= self.f1_share * self.actuator_force(x1, xi1) * (c_d - b * cs)
        sd = xb_d + xt_d
        q -= mg * sd + c_damp * thd
        return A, B, q, sd, xb_dd + xt_dd

    def point(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
              f1_active: bool = True):
        """Everything at one state in one pass: (kinematics, A, B, Q, F1, F2) with F1, F2
        the force of one F1 / F2 spring (F1 = 0 when not active). Accelerations from these:
        :meth:`contact_from` / :meth:`flight_from`."""
        k = self.kinematics(th)
        A, B = self.generalized_mass(k)
        f2 = self.actuator_force(k.x2, xi2)
        q = self._ei_a2 * k.phi - 2.0 * self.tape_moment(th)
        q -= self.f2_count * f2 * k.x2_d
        f1 = 0.0
        if f1_active:
            f1 = self.actuator_force(k.x1, xi1)
            q -= self.f1_share * f1 * k.x1_d
        q -= self.m * self.gravity * (k.xb_d + k.xt_d) + self.damping * thd
        return k, A, B, q, f1, f2

    def contact_from(self, k: ScalarKinematics, A: float, B: float, q: float, thd: float):
        """(theta_ddot, lam per foot) from the terms of :meth:`point`."""
        w2 = thd * thd
        thdd = (q - B * w2) / A
        m = self.m
        lam = m * ((k.xb_d + k.xt_d) * thdd + (k.xb_dd + k.xt_dd) * w2) + 2.0 * m * self.gravity
        return thdd, lam

    def flight_from(self, k: ScalarKinematics, A: float, B: float, q: float, thd: float):
        """(theta_ddot, z_ddot) from the terms of :meth:`point`."""
        w2 = thd * thd
        m = self.m
        D = m * (k.xb_d + k.xt_d)
        r1 = q - B * w2
        r2 = -2.0 * m * self.gravity - m * (k.xb_dd + k.xt_dd) * w2
        det = A * 2.0 * m - D * D
        return (r1 * 2.0 * m - D * r2) / det, (A * r2 - D * r1) / det

    def generalized_force(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                          f1_active: bool = True) -> float:
        """Q of the theta equation (prb_dynamics.generalized_force), N m."""
        return self._core(th, thd, xi1, xi2, f1_active)[2]

    def contact(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                f1_active: bool = True):
        """(theta_ddot, lam per foot): prb_dynamics.contact_acceleration."""
        A, B, q, sd, sdd = self._core(th, thd, xi1, xi2, f1_active)
        w2 = thd * thd
        thdd = (q - B * w2) / A
        m = self.m
        return thdd, m * (sd * thdd + sdd * w2) + 2.0 * m * self.gravity

    def flight(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
               f1_active: bool = True):
        """(theta_ddot, z_ddot): prb_dynamics.flight_acceleration."""
        A, B, q, sd, sdd = self._core(th, thd, xi1, xi2, f1_active)
        w2 = thd * thd
        m = self.m
        D = m * sd
        r1 = q - B * w2
        r2 = -2.0 * m * self.gravity - m * sdd * w2
        det = A * 2.0 * m - D * D
        return (r1 * 2.0 * m - D * r2) / det, (A * r2 - D * r1) / det

    # -- energies ------------------------------------------------------------------------
    def kinetic_energy(self, th: float, thd: float, zd: float = 0.0) -> float:
        """T of the half model (prb_dynamics.kinetic_energy), J."""
        k = self.kinematics(th)
        A, _ = self.generalized_mass(k)
        m = self.m
        return 0.5 * A * thd * thd + m * (k.xb_d + k.xt_d) * thd * zd + m * zd * zd

    def strain_energy(self, th: float) -> float:
        """Leaf + two tape ends of the half model, J."""
        phi = self._pi_2a - 2.0 * th
        return self.ei * phi * phi / (2.0 * self.a) + 2.0 * self.tape_energy(th)

    def potential_energy(self, th: float, z: float = 0.0, xi1: float = 0.0, xi2: float = 0.0,
                         f1_active: bool = True) -> float:
        """V of the half model (prb_dynamics.potential_energy), J."""
        k = self.kinematics(th)
        v = self.strain_energy(th) + self.f2_count * self.actuator_energy(k.x2, xi2)
        if f1_active:
            v += self.f1_share * self.actuator_energy(k.x1, xi1)
        return v + self.m * self.gravity * (2.0 * z + k.xb + k.xt)


def _sinc3(u: float):
    """prb_kinematics' S(u) = sin(u)/u and its two derivatives at one float."""
    if abs(u) < 1e-3:
        uu = u * u
        return 1.0 - uu / 6.0 + uu * uu / 120.0, -u / 3.0 + u * uu / 30.0, -1.0 / 3.0 + uu / 10.0
    s, co = math.sin(u), math.cos(u)
    return s / u, (u * co - s) / (u * u), (-u * u * s - 2.0 * u * co + 2.0 * s) / (u * u * u)
