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
"""
from __future__ import annotations

from dataclasses import dataclass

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
