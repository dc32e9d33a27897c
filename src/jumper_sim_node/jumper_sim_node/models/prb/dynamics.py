"""Equations of motion of the pseudo-rigid-body half model (Santer Eqs. 4-14), generalised.

Generalised coordinates of the half model: the corner rotation ``theta`` (see
prb.kinematics) and the height ``z`` of the foot tips above the ground (0 while the feet are
on the ground). Two corner masses m; vertical heights ``z + x_b(theta)``, ``z + x_t(theta)``;
both corners move horizontally by ``y(theta)``.

Per half model, with A, B, D, E, M of the mass distribution (prb.kinematics.mass_terms; the
paper's two corner lumps m: A, B of Eq. 14, D = m (x_b' + x_t'), E = m (x_b'' + x_t''),
M = 2m):

    kinetic energy T = 1/2 A thd^2 + D thd zd + 1/2 M zd^2
    theta:  A thdd + D zdd + B thd^2          = Q(theta, thd) + Q_f
    z:      D thdd + M zdd + E thd^2          = -M g + lam          (lam: ground force per foot)
    Q = 2 M_ls - 2 M_tape(theta) - n2 F2(x2) x2' - s1 F1(x1) x1' - g D - c thd

In contact (z = zd = zdd = 0) the theta equation is the paper's Eq. 14 (with M_tape = M* on
the post-buckled plateau and g = 0 for the paper's Eq. 4), and lam = D thdd + E thd^2 + M g
is the vertical momentum balance. In flight lam = 0 and both equations are solved together.

Losses (desc.losses, all off by default; docs/models.md "Losses"): c holds the viscous fold
damping (2 folds per half) and, in the cycle, the structural damping while F1 is taut;
Coulomb friction at the foot tip, whose horizontal distance from the axis is
(b/2 + L2) cos(theta): Q_f = -mu lam l sigma with the lever l = (b/2 + L2) sin(theta) and
sigma the slip direction (:func:`slip_direction`). With lam itself depending on thdd the
contact equation is solved for both at once (:func:`contact_terms`). Flight is free.

n2 = F2 springs per half (default 1; the paper prints 2), s1 = share of F1 per half (0.5).
The laws of the parts are those both models share (jumper_sim_node.laws): the tape law
(laws.tape), the leaf's Eq. 12 (laws.leaf, in prb.kinematics) and the actuators
(laws.actuator, on jumper_actuation.laws.niti, the one implementation of Eqs. 1-2).

:func:`q_terms`, :func:`contact_terms` and :func:`flight_terms` are these equations, written
once on plain arithmetic (with prb.kinematics.kinematic_terms and mass_terms): the
vectorised functions below evaluate them on numpy arrays (designs, time series),
:class:`ScalarPrb` on one state in plain floats (``math``, no numpy: the fast path of every
hot loop). The laws evaluate floats and arrays from one source each (laws.tape's one table,
jumper_actuation.laws.niti's array and scalar forms of Eqs. 1-2); the tests hold them equal.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from jumper_description.design.description import Description, NitiSpring, TapeLaw
from jumper_sim_node.laws.actuator import ActuatorLaw
from jumper_sim_node.laws.leaf import leaf_energy as leaf_law_energy
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb.kinematics import (
    FLOAT_OPS,
    Geometry,
    Kinematics,
    kinematic_terms,
    kinematics,
    leaf_energy,
    mass_height,
    mass_matrix,
    mass_terms,
)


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
    friction: float = 0.0    # Coulomb coefficient mu at the feet
    slip_rate: float = 0.0   # rad/s: 0 exact Coulomb (stick at rest); > 0 regularised sign

    @classmethod
    def from_description(cls, d: Description, *, case: str = 'with', gravity: float | None = None,
                         f2_springs_per_half: float | None = None, damping: float = 0.0
                         ) -> PrbParameters:
        """``case``: 'with' (NiTi cold force as Eq. 2) or 'without' (F_cold = 0). The
        description's losses are in: its mass distribution (Geometry), the fold damping
        (added to ``damping``, two folds per half) and the foot friction."""
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        return cls(geometry=Geometry.from_description(d), tape_law=d.tape_law,
                   niti=d.actuation.niti,
                   f2_count=(d.actuation.f2_springs_per_half if f2_springs_per_half is None
                             else f2_springs_per_half),
                   f1_share=d.actuation.f1_share_per_half,
                   gravity=d.environment.gravity if gravity is None else gravity,
                   unilateral=(case == 'without'),
                   damping=damping + 2.0 * d.losses.fold_damping,
                   friction=d.losses.foot_friction)

    @cached_property
    def actuator(self) -> ActuatorLaw:
        """The law of one NiTi spring as these parameters apply it (``unilateral``)."""
        return ActuatorLaw(self.niti, bool(self.unilateral))


def actuator_force(p: PrbParameters, x, xi):
    """Force of one NiTi spring at extension x and fraction xi, honouring ``unilateral``."""
    return p.actuator.force(x, xi)


def actuator_energy(p: PrbParameters, x, xi):
    """Elastic energy of one NiTi spring at fixed fraction, J."""
    return p.actuator.energy(x, xi)


# ------------------------------------------------------------------------------------------
# The equations, once (floats or arrays)
# ------------------------------------------------------------------------------------------
def q_terms(m_tape, m_leaf, f1, x1_d, f2, x2_d, gd, thd, n2, s1, c_damp):  # noqa: PLR0913, PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """Q = 2 M_ls - 2 M_tape - n2 F2 x2' - s1 F1 x1' - g D - c thd, with the forces of one
    F1 / F2 spring (F1 = 0 when it exerts none) and gd = g D (the weight's moment)."""
    return 2.0 * m_leaf - 2.0 * m_tape - n2 * f2 * x2_d - s1 * f1 * x1_d - gd - c_damp * thd


def contact_terms(A, B, q, thd, D, E, M, gravity, fr=0.0, moving=1.0):  # noqa: PLR0913, PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """Feet on the ground: (theta_ddot, lam per foot), lam = D thdd + E thd^2 + M g.

    Friction: ``fr`` = mu l sigma (signed lever, :func:`slip_direction`): the theta
    equation A thdd + B thd^2 = Q - fr lam with lam above, solved together:
    thdd = (Q - B thd^2 - fr (E thd^2 + M g)) / (A + fr D). ``moving`` 0: the feet stick
    (at rest, friction holds the structure: thdd = 0)."""
    w2 = thd * thd
    thdd = moving * (q - B * w2 - fr * (E * w2 + M * gravity)) / (A + fr * D)
    return thdd, D * thdd + E * w2 + M * gravity


def flight_terms(A, B, q, thd, D, E, M, gravity):  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """Airborne (lam = 0): (theta_ddot, z_ddot) from the 2x2 mass matrix [[A, D], [D, M]]
    with the z equation's E thd^2."""
    w2 = thd * thd
    r1 = q - B * w2
    r2 = -M * gravity - E * w2
    det = A * M - D * D
    return (r1 * M - D * r2) / det, (A * r2 - D * r1) / det


def kinetic_terms(A, D, M, thd, zd):
    """T of the half model: 1/2 A thd^2 + D thd zd + 1/2 M zd^2."""
    return 0.5 * A * thd * thd + D * thd * zd + 0.5 * M * zd * zd


def slip_direction(thd, drive, hold, slip_rate=0.0):
    """(sigma, moving) of the feet's Coulomb friction, floats or arrays (numpy's where is
    used only when given arrays). Exact (slip_rate 0): sigma = sign(thd) while moving; at
    thd = 0 the feet stick (moving 0) while |drive| <= hold (drive: Q at rest; hold: the
    largest friction moment mu l M g), else slip towards sign(drive). slip_rate > 0: a
    regularised sign, sigma = clip(thd / slip_rate, -1, 1), always moving."""
    if isinstance(thd, np.ndarray) or isinstance(drive, np.ndarray):
        thd, drive = np.asarray(thd, dtype=float), np.asarray(drive, dtype=float)
        if slip_rate > 0.0:
            return np.clip(thd / slip_rate, -1.0, 1.0), np.ones_like(thd)
        rest = thd == 0.0
        sigma = np.where(rest, np.sign(drive), np.sign(thd))
        moving = np.where(rest & (np.abs(drive) <= hold), 0.0, 1.0)
        return sigma, moving
    return slip_direction_scalar(thd, drive, hold, slip_rate)


def slip_direction_scalar(thd: float, drive: float, hold: float, slip_rate: float = 0.0):
    """:func:`slip_direction` on floats (plain arithmetic: compiled code calls it too)."""
    if slip_rate > 0.0:
        return max(-1.0, min(1.0, thd / slip_rate)), 1.0
    if thd != 0.0:
        return (1.0 if thd > 0.0 else -1.0), 1.0
    if abs(drive) <= hold:
        return 0.0, 0.0
    return (1.0 if drive > 0.0 else -1.0), 1.0


# ------------------------------------------------------------------------------------------
# Vectorised (numpy arrays)
# ------------------------------------------------------------------------------------------
def generalized_force(p: PrbParameters, k: Kinematics, theta_dot, xi1, xi2,
                      f1_active=True, mass=None):
    """Q of the theta equation (per half model), N m. ``f1_active=False``: F1 exerts no
    force (the paper's snap: the folds outrun the contracting actuator). ``mass``: the
    mass_matrix at k if already computed."""
    f1 = actuator_force(p, k.x1, xi1) if f1_active else 0.0
    d_mass = (mass_matrix(p.geometry, k) if mass is None else mass)[2]
    return q_terms(tape_spring(p.tape_law).moment(k.theta), k.m_leaf, f1, k.x1_d,
                   actuator_force(p, k.x2, xi2), k.x2_d, p.gravity * d_mass, theta_dot,
                   p.f2_count, p.f1_share, p.damping)


def _terms(p: PrbParameters, theta, theta_dot, xi1, xi2, f1_active, k=None):
    k = kinematics(p.geometry, theta) if k is None else k
    mass = mass_matrix(p.geometry, k)
    q = generalized_force(p, k, theta_dot, xi1, xi2, f1_active, mass)
    return k, mass, q


def slip_terms(mu_lever, y_d, theta_dot, q, M, gravity, slip_rate, direction=slip_direction):  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """(fr, moving) of :func:`contact_terms`: fr = mu l sigma with the lever
    l = (b/2 + L2) sin(theta) = foot_lever y' (``mu_lever`` = mu foot_lever) and the slip
    direction of the drive q against the largest friction moment mu l M g. ``direction``:
    :func:`slip_direction`, or :func:`slip_direction_scalar` for floats (compiled code)."""
    lever = mu_lever * y_d
    sigma, moving = direction(theta_dot, q, lever * M * gravity, slip_rate)
    return lever * sigma, moving


def friction_of(p: PrbParameters, y_d, theta_dot, q, M):
    """(fr, moving) of :func:`contact_terms` for parameters p (no friction: (0, 1))."""
    if not np.any(np.asarray(p.friction) != 0.0):
        return 0.0, 1.0
    return slip_terms(p.friction * p.geometry.foot_lever, y_d, theta_dot, q, M, p.gravity,
                      p.slip_rate)


def contact_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                         f1_active=True, k=None):
    """Feet on the ground: (theta_ddot, lam per foot, k) with lam = D thdd + E thd^2 + M g
    (friction at the feet included). ``k``: kinematics(theta) if already computed (here
    and below: a time series' arrays pay numpy's overhead once)."""
    k, (A, B, D, E, M, _), q = _terms(p, theta, theta_dot, xi1, xi2, f1_active, k)
    fr, moving = friction_of(p, k.y_d, theta_dot, q, M)
    thdd, lam = contact_terms(A, B, q, theta_dot, D, E, M, p.gravity, fr, moving)
    return thdd, lam, k


def flight_acceleration(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0,
                        f1_active=True, k=None):
    """Airborne (lam = 0): (theta_ddot, z_ddot, k) from the 2x2 mass matrix."""
    k, (A, B, D, E, M, _), q = _terms(p, theta, theta_dot, xi1, xi2, f1_active, k)
    thdd, zdd = flight_terms(A, B, q, theta_dot, D, E, M, p.gravity)
    return thdd, zdd, k


def friction_power(p: PrbParameters, theta, theta_dot, xi1=0.0, xi2=0.0, f1_active=True):
    """Power dissipated by the feet's friction in contact, fr lam thd (W per half, >= 0)."""
    k, (A, B, D, E, M, _), q = _terms(p, theta, theta_dot, xi1, xi2, f1_active)
    fr, moving = friction_of(p, k.y_d, theta_dot, q, M)
    _, lam = contact_terms(A, B, q, theta_dot, D, E, M, p.gravity, fr, moving)
    return fr * lam * np.asarray(theta_dot, dtype=float)


def kinetic_energy(p: PrbParameters, theta, theta_dot, z_dot=0.0, k=None):
    """T of the half model, J."""
    k = kinematics(p.geometry, theta) if k is None else k
    A, _, D, _, M, _ = mass_matrix(p.geometry, k)
    return kinetic_terms(A, D, M, theta_dot, z_dot)


def vertical_kinetic_terms(A, A_h, D, M, thd, zd):
    """The vertical share of T of the half model (Eq. 16 per half): T with A - A_h."""
    return kinetic_terms(A - A_h, D, M, thd, zd)


def vertical_kinetic_energy(p: PrbParameters, theta, theta_dot, z_dot=0.0, k=None):
    """Vertical share of T of the half model (Eq. 16 per half), J."""
    k = kinematics(p.geometry, theta) if k is None else k
    A, _, D, _, M, A_h = mass_matrix(p.geometry, k)
    return vertical_kinetic_terms(A, A_h, D, M, theta_dot, z_dot)


def potential_energy(p: PrbParameters, theta, z=0.0, xi1=0.0, xi2=0.0, f1_active=True,
                     k=None):
    """V of the half model at fixed actuator fractions: leaf + 2 tape ends + actuators +
    gravity, J. Its theta-derivative is -Q without damping."""
    g = p.geometry
    k = kinematics(g, theta) if k is None else k
    v = leaf_energy(g, k.theta) + 2.0 * tape_spring(p.tape_law).energy(k.theta)
    v = v + p.f2_count * actuator_energy(p, k.x2, xi2)
    if f1_active:
        v = v + p.f1_share * actuator_energy(p, k.x1, xi1)
    return v + p.gravity * (g.half_mass * z + mass_height(g.m, g.extra_masses, k.xb, k.xt,
                                                          k.y_d))


# ------------------------------------------------------------------------------------------
# The scalar fast path
# ------------------------------------------------------------------------------------------
class ScalarKinematics(NamedTuple):
    """prb.kinematics.Kinematics at one theta, as plain floats (same fields)."""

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
    one fast path of the hot loops (prb.snap's RK4, the cycle's integrator and samples).

    The same equations (kinematic_terms, mass_terms, q_terms, contact_terms, flight_terms,
    kinetic_terms) for a PrbParameters with scalar fields: the full piecewise tape law
    (``tape``, laws.tape), F1 and F2 with their fractions and the unilateral switch
    (``actuator``, laws.actuator's scalar form), gravity and damping.
    """

    def __init__(self, p: PrbParameters):
        g = p.geometry
        self.p = p
        self.a, self.b, self.alpha = float(g.a), float(g.b), float(g.alpha)
        self.l1, self.l2, self.l0 = float(g.l1), float(g.l2), float(g.l0)
        self.ei, self.m = float(g.ei), float(g.m)
        self.gravity, self.damping = float(p.gravity), float(p.damping)
        self.f2_count, self.f1_share = float(p.f2_count), float(p.f1_share)
        self.tape = tape_spring(p.tape_law)
        self.actuator = p.actuator
        self._moment = self.tape.moment                 # bound once: the hot loop
        self._force = self.actuator.force_scalar
        self._geo = (self.a, self.b, self.alpha, self.l1, self.l2, self.l0, self.ei, *FLOAT_OPS)
        ex = g.extra_masses
        self._extra = None if ex is None else tuple(float(v) for v in ex)
        self.half_mass = float(g.half_mass)
        self.friction, self.slip_rate = float(p.friction), float(p.slip_rate)
        self._lever = self.friction * float(g.foot_lever)      # fr = _lever * y' * sigma

    # -- kinematics ----------------------------------------------------------------------
    def kinematics(self, th: float) -> ScalarKinematics:
        """prb.kinematics.kinematics at one theta."""
        return ScalarKinematics(*kinematic_terms(th, *self._geo))

    def generalized_mass(self, k: ScalarKinematics):
        """(A, B) of Eq. 14 (prb.kinematics.mass_terms)."""
        return self.mass(k)[:2]

    def mass(self, k: ScalarKinematics):
        """(A, B, D, E, M, A_h) of prb.kinematics.mass_terms at k."""
        return mass_terms(self.m, self._extra, k.xb_d, k.xb_dd, k.xt_d, k.xt_dd, k.y_d, k.y_dd)

    def slip(self, y_d: float, thd: float, q: float, M: float):
        """(fr, moving) of contact_terms (prb.dynamics.friction_of for floats)."""
        if self._lever == 0.0:
            return 0.0, 1.0
        return slip_terms(self._lever, y_d, thd, q, M, self.gravity, self.slip_rate,
                          slip_direction_scalar)

    # -- the equations of motion ---------------------------------------------------------
    def point(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
              f1_active: bool = True):
        """Everything at one state in one pass: (kinematics, mass, Q, F1, F2) with mass the
        (A, B, D, E, M, A_h) of :meth:`mass` and F1, F2 the force of one F1 / F2 spring
        (F1 = 0 when not active). Accelerations from these: :meth:`contact_from` /
        :meth:`flight_from`."""
        k = self.kinematics(th)
        mass = self.mass(k)
        f2 = self._force(k.x2, xi2)
        f1 = self._force(k.x1, xi1) if f1_active else 0.0
        q = q_terms(self._moment(th), k.m_leaf, f1, k.x1_d, f2, k.x2_d,
                    self.gravity * mass[2], thd, self.f2_count, self.f1_share, self.damping)
        return k, mass, q, f1, f2

    def contact_from(self, k: ScalarKinematics, mass: tuple, q: float, thd: float):
        """(theta_ddot, lam per foot) from the terms of :meth:`point`."""
        A, B, D, E, M, _ = mass
        fr, moving = self.slip(k.y_d, thd, q, M)
        return contact_terms(A, B, q, thd, D, E, M, self.gravity, fr, moving)

    def flight_from(self, k: ScalarKinematics, mass: tuple, q: float, thd: float):
        """(theta_ddot, z_ddot) from the terms of :meth:`point`."""
        A, B, D, E, M, _ = mass
        return flight_terms(A, B, q, thd, D, E, M, self.gravity)

    def _core(self, th, thd, xi1, xi2, f1_active):
        """(A, B, Q, D, E, M, y') at (th, thd): the integrators' inner loop, the same
        equations as :meth:`point` without building a ScalarKinematics."""
        (_, _, _, _, _, _, xb_d, xb_dd, _, xt_d, xt_dd, _, y_d, y_dd, x1, x1_d, x2, x2_d,
         m_leaf) = kinematic_terms(th, *self._geo)
        A, B, D, E, M, _ = mass_terms(self.m, self._extra, xb_d, xb_dd, xt_d, xt_dd, y_d, y_dd)
        f1 = self._force(x1, xi1) if f1_active else 0.0
        q = q_terms(self._moment(th), m_leaf, f1, x1_d, self._force(x2, xi2),
                    x2_d, self.gravity * D, thd, self.f2_count, self.f1_share, self.damping)
        return A, B, q, D, E, M, y_d

    def generalized_force(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                          f1_active: bool = True) -> float:
        """Q of the theta equation (prb.dynamics.generalized_force), N m."""
        return self._core(th, thd, xi1, xi2, f1_active)[2]

    def contact(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                f1_active: bool = True):
        """(theta_ddot, lam per foot): prb.dynamics.contact_acceleration."""
        A, B, q, D, E, M, y_d = self._core(th, thd, xi1, xi2, f1_active)
        fr, moving = self.slip(y_d, thd, q, M)
        return contact_terms(A, B, q, thd, D, E, M, self.gravity, fr, moving)

    def contact_power(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
                      f1_active: bool = True):
        """(theta_ddot, lam per foot, friction power fr lam thd >= 0, W per half)."""
        A, B, q, D, E, M, y_d = self._core(th, thd, xi1, xi2, f1_active)
        fr, moving = self.slip(y_d, thd, q, M)
        thdd, lam = contact_terms(A, B, q, thd, D, E, M, self.gravity, fr, moving)
        return thdd, lam, fr * lam * thd

    def flight(self, th: float, thd: float, xi1: float = 0.0, xi2: float = 0.0,
               f1_active: bool = True):
        """(theta_ddot, z_ddot): prb.dynamics.flight_acceleration."""
        A, B, q, D, E, M, _ = self._core(th, thd, xi1, xi2, f1_active)
        return flight_terms(A, B, q, thd, D, E, M, self.gravity)

    # -- energies ------------------------------------------------------------------------
    def kinetic_energy(self, th: float, thd: float, zd: float = 0.0) -> float:
        """T of the half model (prb.dynamics.kinetic_energy), J."""
        A, _, D, _, M, _ = self.mass(self.kinematics(th))
        return kinetic_terms(A, D, M, thd, zd)

    def mass_height(self, k: ScalarKinematics) -> float:
        """sum m_i u_i of the half model (prb.kinematics.mass_height), kg m."""
        return mass_height(self.m, self._extra, k.xb, k.xt, k.y_d)

    def strain_energy(self, th: float) -> float:
        """Leaf + two tape ends of the half model, J."""
        phi = self.kinematics(th).phi
        return leaf_law_energy(self.ei, self.a, phi) + 2.0 * self.tape.energy(th)

    def potential_energy(self, th: float, z: float = 0.0, xi1: float = 0.0, xi2: float = 0.0,
                         f1_active: bool = True) -> float:
        """V of the half model (prb.dynamics.potential_energy), J."""
        k = self.kinematics(th)
        e = self.actuator.energy_scalar
        v = self.strain_energy(th) + self.f2_count * e(k.x2, xi2)
        if f1_active:
            v += self.f1_share * e(k.x1, xi1)
        return v + self.gravity * (self.half_mass * z + self.mass_height(k))
