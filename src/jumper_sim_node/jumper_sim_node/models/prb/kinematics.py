"""Kinematics of the pseudo-rigid-body (PRB) half model, Santer Sec. 3.4, Eqs. 6-12.

The configuration is the absolute corner rotation ``theta`` = psi_eq + psi (rad, from the
horizontal; 0 = tapes straight). psi_eq only shifts origins and cancels from the dynamics
(shared/physics-notes.md), so every quantity here is a function of theta, with its exact
first and second derivatives (no finite differences).

Half model (cut on the vertical symmetry axis): two lumped masses m (top and bottom
corner), one leaf spring (circular arc, turning angle phi = pi - 2 alpha - 2 theta), two tape
halves hinged on the axis, ONE F2 spring by default and half of F1 (both counts explicit).
Heights are measured from the foot tip, which is the tape line extended L2 beyond the
bottom corner:

    x_b(theta) = L2 sin(theta)                     (Eq. 9 up to a constant)
    x_t(theta) = L2 sin(theta) + c(theta)          (Eq. 10 up to a constant)
    y(theta)   = -(b/2) cos(theta)                 (Eq. 11 up to a constant)
    c(theta)   = 2a/phi sin(phi/2)                 (Eq. 8, the leaf chord)
    x1(theta)  = c - b sin(theta) - L0             (Eq. 6, F1 between the tape midpoints)
    x2(theta)  = c + 2 L1 sin(theta) - L0          (Eq. 7, F2 between the attachment points)
    M_ls       = EI phi / a                        (Eq. 12, jumper_sim_node.laws.leaf)
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from jumper_description.design.description import Description, eq15_factor, leaf_turning_angle
from jumper_sim_node.laws.leaf import leaf_energy as leaf_law_energy
from jumper_sim_node.laws.leaf import leaf_moment


@dataclass(frozen=True)
class Geometry:
    """The numbers of the description that the PRB kinematics use (SI)."""

    a: float        # leaf length
    b: float        # tape length
    alpha: float    # corner angle
    l1: float       # F2 attachment offset
    l2: float       # foot length
    l0: float       # NiTi unstretched length
    ei: float       # leaf bending stiffness
    m: float        # lumped mass at each corner (total / 4 unless spring mass moved out)
    # point masses beyond the two corner lumps, PER HALF MODEL (kg; losses, all 0 default)
    m_top: float = 0.0          # added at the top corner
    m_bottom: float = 0.0       # added at the bottom corner
    m_top_mid: float = 0.0      # at the top tape's mid-span (on the axis: half of it here)
    m_bottom_mid: float = 0.0   # at the bottom tape's mid-span
    m_f2_top: float = 0.0       # at the top F2 attachment point (L1 beyond the corner)
    m_f2_bottom: float = 0.0    # at the bottom F2 attachment point

    @classmethod
    def from_description(cls, d: Description) -> Geometry:
        """The description's geometry and mass distribution: the corner lumps of the 1-DOF
        model, the parasitic masses and the share of each NiTi spring's mass moved to its
        ends (desc.losses; F1 ends at the tape mid-spans, F2 ends at the attachment points)."""
        lo, act = d.losses, d.actuation
        f1, n2 = act.f1_share_per_half, act.f2_springs_per_half
        end = lo.spring_end_mass                               # mass at each spring end
        moved = 2.0 * end * (f1 + n2)                          # per half model
        return cls(a=d.leaf.length, b=d.tape.length, alpha=d.corner.alpha, l1=d.corner.l1,
                   l2=d.corner.l2, l0=d.actuation.niti.unstretched_length,
                   ei=d.leaf.bending_stiffness, m=d.masses.lumped - 0.5 * moved,
                   m_top=lo.parasitic_top_corners, m_bottom=lo.parasitic_bottom_corners,
                   m_top_mid=0.5 * lo.parasitic_top_midspan + f1 * end,
                   m_bottom_mid=0.5 * lo.parasitic_bottom_midspan + f1 * end,
                   m_f2_top=n2 * end, m_f2_bottom=n2 * end)

    @cached_property
    def extra_masses(self):
        """The point masses beyond the corner lumps as the ``extra`` argument of
        :func:`mass_terms` (None when there are none: the lumped model of the paper). Cached:
        the test for none costs ~90 us and the dynamics ask for it at every evaluation."""
        ms = (self.m_top, self.m_bottom, self.m_top_mid, self.m_bottom_mid, self.m_f2_top,
              self.m_f2_bottom)
        if not any(np.any(np.asarray(v) != 0.0) for v in ms):
            return None
        return ms + (self.l1 / (0.5 * self.b),)

    @property
    def half_mass(self):
        """Mass of the half model, kg."""
        return (2.0 * self.m + self.m_top + self.m_bottom + self.m_top_mid + self.m_bottom_mid
                + self.m_f2_top + self.m_f2_bottom)

    @property
    def foot_arm(self):
        """b/2 + L2, m: the axis to the foot tip along the bottom tape's line (the tip's
        horizontal distance from the axis is foot_arm * cos(theta))."""
        return 0.5 * self.b + self.l2

    @property
    def foot_lever(self):
        """foot_arm / (b/2): the foot tip's horizontal rate is foot_lever * y' per unit
        theta_dot."""
        return self.foot_arm / (0.5 * self.b)

    @property
    def straight_leaf_angle(self) -> float:
        return 0.5 * math.pi - self.alpha

    @property
    def eq15_factor(self):
        """b / (b + 2 L2) of Eq. 15."""
        return eq15_factor(self.b, self.l2)


def _sinc_and_derivatives(u):
    """S(u) = sin(u)/u and its first two derivatives, accurate through u = 0 (arrays)."""
    u = np.asarray(u, dtype=float)
    small = np.abs(u) < 1e-3
    us = np.where(small, 1.0, u)
    s, co = np.sin(us), np.cos(us)
    S = np.where(small, 1.0 - u * u / 6.0 + u ** 4 / 120.0, s / us)
    S1 = np.where(small, -u / 3.0 + u ** 3 / 30.0, (us * co - s) / us ** 2)
    S2 = np.where(small, -1.0 / 3.0 + u * u / 10.0,
                  (-us * us * s - 2.0 * us * co + 2.0 * s) / us ** 3)
    return S, S1, S2


def _sinc_and_derivatives_float(u: float):
    """:func:`_sinc_and_derivatives` at one float (plain math)."""
    if abs(u) < 1e-3:
        uu = u * u
        return 1.0 - uu / 6.0 + uu * uu / 120.0, -u / 3.0 + u * uu / 30.0, -1.0 / 3.0 + uu / 10.0
    s, co = math.sin(u), math.cos(u)
    return s / u, (u * co - s) / (u * u), (-u * u * s - 2.0 * u * co + 2.0 * s) / (u * u * u)


class Ops(NamedTuple):
    """The non-arithmetic operations the equations need: on floats (plain math, the scalar
    fast path) or on numpy arrays (designs and time series)."""

    sin: Callable
    cos: Callable
    sinc3: Callable        # u -> (sin(u)/u, its first and second derivative)


FLOAT_OPS = Ops(math.sin, math.cos, _sinc_and_derivatives_float)
ARRAY_OPS = Ops(np.sin, np.cos, _sinc_and_derivatives)


def kinematic_terms(th, a, b, alpha, l1, l2, l0, ei, sin, cos, sinc3) -> tuple:  # noqa: PLR0913, PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """Eqs. 6-12 with exact derivatives at theta: the fields of :class:`Kinematics`, in
    order, as a tuple (the one place these equations are written). ``sin, cos, sinc3``:
    the fields of FLOAT_OPS or ARRAY_OPS (passed one by one: this is the hot loop)."""
    phi = leaf_turning_angle(alpha, th)
    S, S1, S2 = sinc3(0.5 * phi)                      # du/dtheta = -1
    c, c_d, c_dd = a * S, -a * S1, a * S2
    sn, cs = sin(th), cos(th)
    xb, xb_d, xb_dd = l2 * sn, l2 * cs, -l2 * sn
    hb = 0.5 * b
    return (th, phi, c, c_d, c_dd, xb, xb_d, xb_dd, xb + c, xb_d + c_d, xb_dd + c_dd,
            -hb * cs, hb * sn, hb * cs, c - b * sn - l0, c_d - b * cs,
            c + 2.0 * l1 * sn - l0, c_d + 2.0 * l1 * cs, leaf_moment(ei, a, phi))


def mass_terms(m, extra, xb_d, xb_dd, xt_d, xt_dd, y_d, y_dd) -> tuple:  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """(A, B, D, E, M, A_h) of the half model's mass distribution: point masses m_i at heights
    z + u_i(theta) and horizontal distances w_i(theta) from the axis,

        A = sum m_i (u_i'^2 + w_i'^2),  B = sum m_i (u_i' u_i'' + w_i' w_i''),
        D = sum m_i u_i',  E = sum m_i u_i'',  M = sum m_i,  A_h = sum m_i w_i'^2

    (kinetic energy 1/2 A thd^2 + D thd zd + 1/2 M zd^2; A - A_h is the vertical share).
    The two corner lumps m (u = x_b, x_t; w = (b/2) cos theta, so w' = y') give Eq. 14's
    A = m (xb'^2 + xt'^2 + 2 y'^2), B = m (xb' xb'' + xt' xt'' + 2 y' y''). ``extra``: None
    or (m_top, m_bottom, m_top_mid, m_bottom_mid, m_f2_top, m_f2_bottom, r = L1/(b/2)) (see
    Geometry): added corner masses; the tape mid-spans on the axis, u = x_t - (b/2) sin
    theta and x_b + (b/2) sin theta, w = 0; the F2 attachment points L1 beyond the corners on
    the tape lines, u = x_t + L1 sin theta and x_b - L1 sin theta, w = (b/2 + L1) cos theta
    ((b/2) sin theta = y', (b/2) cos theta = y'')."""
    A = m * (xb_d * xb_d + xt_d * xt_d + 2.0 * y_d * y_d)
    B = m * (xb_d * xb_dd + xt_d * xt_dd + 2.0 * y_d * y_dd)
    D, E, M = m * (xb_d + xt_d), m * (xb_dd + xt_dd), 2.0 * m
    yy = y_d * y_d
    A_h = 2.0 * m * yy
    if extra is None:
        return A, B, D, E, M, A_h
    mt, mb, mtm, mbm, m2t, m2b, r = extra
    yyd = y_d * y_dd
    w2 = (1.0 + r) * (1.0 + r)
    hz = (mt + mb) * yy + (m2t + m2b) * w2 * yy          # horizontal motion of the extras
    # (u', u'', mass) of each extra point
    pts = ((xt_d, xt_dd, mt), (xb_d, xb_dd, mb), (xt_d - y_dd, xt_dd + y_d, mtm),
           (xb_d + y_dd, xb_dd - y_d, mbm), (xt_d + r * y_dd, xt_dd - r * y_d, m2t),
           (xb_d - r * y_dd, xb_dd + r * y_d, m2b))
    for u_d, u_dd, mi in pts:
        A = A + mi * u_d * u_d
        B = B + mi * u_d * u_dd
        D = D + mi * u_d
        E = E + mi * u_dd
        M = M + mi
    A = A + hz
    B = B + ((mt + mb) + (m2t + m2b) * w2) * yyd
    return A, B, D, E, M, A_h + hz


def mass_height(m, extra, xb, xt, y_d):
    """sum m_i u_i (kg m) of the half model's point masses (:func:`mass_terms`): their
    gravity energy is g (M z + this), their centre of mass z + this / M."""
    h = m * (xb + xt)
    if extra is None:
        return h
    mt, mb, mtm, mbm, m2t, m2b, r = extra
    return (h + mt * xt + mb * xb + mtm * (xt - y_d) + mbm * (xb + y_d)
            + m2t * (xt + r * y_d) + m2b * (xb - r * y_d))


def centre_of_mass(height, D, E, M, z, z_dot, z_ddot, theta_dot, theta_ddot) -> tuple:  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """(z, v, a) of the half model's centre of mass from its point masses' sums
    (:func:`mass_height`, :func:`mass_terms`): z + height / M, z' + D thd / M,
    z'' + (D thdd + E thd^2) / M. Floats or arrays."""
    return (z + height / M, z_dot + D * theta_dot / M,
            z_ddot + (D * theta_ddot + E * theta_dot * theta_dot) / M)


@dataclass(frozen=True)
class Kinematics:
    """Values and exact theta-derivatives (``_d`` first, ``_dd`` second) at theta."""

    theta: np.ndarray
    phi: np.ndarray
    c: np.ndarray
    c_d: np.ndarray
    c_dd: np.ndarray
    xb: np.ndarray
    xb_d: np.ndarray
    xb_dd: np.ndarray
    xt: np.ndarray
    xt_d: np.ndarray
    xt_dd: np.ndarray
    y: np.ndarray
    y_d: np.ndarray
    y_dd: np.ndarray
    x1: np.ndarray
    x1_d: np.ndarray
    x2: np.ndarray
    x2_d: np.ndarray
    m_leaf: np.ndarray      # M_ls, N m (Eq. 12)


def kinematics(g: Geometry, theta) -> Kinematics:
    """All PRB kinematic quantities at theta (scalar or array)."""
    th = np.asarray(theta, dtype=float)
    return Kinematics(*kinematic_terms(th, g.a, g.b, g.alpha, g.l1, g.l2, g.l0, g.ei,
                                       *ARRAY_OPS))


def generalized_mass(g: Geometry, k: Kinematics):
    """A(theta) and B(theta) of Eq. 14 (:func:`mass_terms`)."""
    return mass_matrix(g, k)[:2]


def mass_matrix(g: Geometry, k: Kinematics):
    """(A, B, D, E, M, A_h) of :func:`mass_terms` at k."""
    return mass_terms(g.m, g.extra_masses, k.xb_d, k.xb_dd, k.xt_d, k.xt_dd, k.y_d, k.y_dd)


def leaf_moment_at(g: Geometry, theta):
    """M_ls at theta (Eq. 12, the ``m_leaf`` of :func:`kinematics`, the same operations)
    without the rest of the kinematics: the equilibria's bisection asks for nothing else."""
    return leaf_moment(g.ei, g.a, leaf_turning_angle(g.alpha, np.asarray(theta, dtype=float)))


def leaf_energy(g: Geometry, theta):
    """Strain energy of the one leaf of the half model, EI phi^2 / (2a), J; its theta
    derivative is -2 M_ls (two corners)."""
    phi = leaf_turning_angle(g.alpha, np.asarray(theta, dtype=float))
    return leaf_law_energy(g.ei, g.a, phi)
