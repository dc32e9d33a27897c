"""The parts a beam structure (:class:`jumper_sim_node.models.beam.system.System`) is made
of, besides its elements: points rigidly attached to nodes, the masses, springs, rotary springs,
friction points and constraints attached there, and the one error type of the beam code.
Plain data with the small laws each part carries (no assembly)."""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass


class BeamError(RuntimeError):
    """Newton failure, step collapse or a bad model; the message names where and why."""


# ----------------------------------------------------------------------------------------
# Model pieces
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Point:
    """A point rigidly attached to ``node`` at reference offset ``d`` (m)."""

    node: int
    d: tuple = (0.0, 0.0)


@dataclass(frozen=True)
class AttachedMass:
    """Mass m (kg) at a rigidly attached point with rotary inertia J (kg m^2) about it."""

    point: Point
    m: float
    J: float = 0.0
    label: str = ''


@dataclass
class Friction:
    """Coulomb friction on the horizontal velocity v of a point, regularised:
    force -mu N clip(v / v_slip, -1, 1) with the normal force N (>= 0) that the caller
    sets before each step (lagged by one step: the ground force of its start)."""

    point: Point
    mu: float
    v_slip: float
    normal: float = 0.0


@dataclass
class PointConstraint:
    """sum_k sign_k * (coordinate comp_k of point_k) - value = 0 (comp 0 = x, 1 = z)."""

    terms: list            # [(Point, comp, sign), ...]
    value: float = 0.0
    label: str = ''
    active: bool = True


@dataclass
class LinearConstraint:
    """sum_k coef_k u[dof_k] - value = 0."""

    dofs: tuple
    coefs: tuple
    value: float = 0.0
    label: str = ''
    active: bool = True


@dataclass
class Spring:
    """Two-point spring of ``count`` identical members, force(x) in tension, x = l - l0.
    The assembly's compiled pass evaluates the same law on plain floats: its
    ``coefficients`` (laws.actuator.law_row) and ``state`` () -> (kind, xi) of
    laws.actuator.spring_law_scalar."""

    a: Point
    b: Point
    l0: float
    force: Callable
    stiffness: Callable
    energy: Callable
    coefficients: tuple
    state: Callable
    count: float = 1.0
    label: str = ''


@dataclass
class RotarySpring:
    """A moment law on one rotation dof: the angle is theta = theta0 + sign * u[dof] and the
    energy ``energy(theta)``, so the generalized force is sign * moment(theta) and the
    stiffness ``stiffness(theta)`` (sign^2 = 1). The tape ends of the cycle model; the
    assembly's compiled pass evaluates the same law on ``table``, the tape law's (rotations,
    moments, slopes) (laws.tape.moment_scalar, tangent_scalar)."""

    dof: int
    sign: float
    theta0: float
    moment: Callable
    stiffness: Callable
    energy: Callable
    table: tuple
    label: str = ''

    def angle(self, u):
        return self.theta0 + self.sign * u[..., self.dof]


def two_point_geometry(xa, za, ra, xb, zb, rb, Xa, Za, Xb, Zb, dax, daz, dbx, dbz):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """The segment between the points (node a, d_a) and (node b, d_b) at the node
    displacements (x, z, r) and reference positions (X, Z): its length l, direction
    (nx, nz) and the arms w = R(r) d of its ends, (l, nx, nz, wax, waz, wbx, wbz). On
    plain floats (System.spring_geometry; compiled in beam.kernels' spring pass)."""
    ca, sa = math.cos(ra), math.sin(ra)
    cb, sb = math.cos(rb), math.sin(rb)
    wax, waz = ca * dax - sa * daz, sa * dax + ca * daz
    wbx, wbz = cb * dbx - sb * dbz, sb * dbx + cb * dbz
    dxv = Xb + xb + wbx - Xa - xa - wax
    dzv = Zb + zb + wbz - Za - za - waz
    ln = math.hypot(dxv, dzv)
    return ln, dxv / ln, dzv / ln, wax, waz, wbx, wbz


def friction_law(r, vx, om, d0, d1, mu, normal, v_slip):  # noqa: PLR0917  (plain floats: compiled by numba)
    """The regularised Coulomb force of a friction point (Friction) at offset (d0, d1) of a
    node turned by r, moving at vx (node) and om (rotation): (force along x, lever wpx,
    the point's velocity v_x, slope of the regularisation or 0). On plain floats (the
    assembly's compiled pass and the friction power)."""
    c, s = math.cos(r), math.sin(r)
    wpx = -(s * d0 + c * d1)                       # d x_point / d rotation
    v = vx + om * wpx
    q = v / v_slip
    f = mu * normal * max(-1.0, min(1.0, q))
    return f, wpx, v, (mu * normal / v_slip if abs(q) < 1.0 else 0.0)


def rot(r):
    c, s = math.cos(r), math.sin(r)
    return c, s


# Element kernel in the 4 variables it depends on, q = (dx, dz, r1, r2) with (dx, dz) the
# chord vector X2 + u2 - X1 - u1: gradient (4,) and Hessian (10 unique entries) per element,
# expanded to the 6 element dofs (x1, z1, r1, x2, z2, r2) -> q index _MAP6, sign _SG6.
