"""Static equilibria of the pseudo-rigid-body model (no rclpy).

The one equilibrium solver of the PRB model: the roots of the generalised force Q(theta) at
rest in contact (prb.dynamics.generalized_force, fixed actuator fractions), bracketed on a
grid and refined by Brent's method. Stable roots are those where Q falls through zero.
The residual per corner, r = -Q/2 (:func:`corner_residual`: Fig. 1a's tape moment minus
leaf moment, with the actuators and the weight), is the model's one equilibrium residual;
the design tools (jumper_analysis.design.equilibria) take theirs from it.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb.dynamics import PrbParameters, generalized_force
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics, leaf_moment_at

GRID_POINTS = 400


def generalized_force_at_rest(p: PrbParameters, theta, xi1=0.0, xi2=0.0, f1_active=True):
    """Q(theta) at rest in contact (N m per half), scalar or array theta."""
    return generalized_force(p, kinematics(p.geometry, theta), 0.0, xi1, xi2, f1_active)


def corner_residual(p: PrbParameters, theta, xi1=0.0, xi2=0.0, f1_active=True):
    """r(theta) = -Q/2 at rest in contact, N m per corner: M_tape - M_ls plus the moments
    of the actuators (and of the weight, with p's gravity) resisting theta; its roots are
    the equilibria, stable where it rises. Scalar or array theta."""
    return -0.5 * generalized_force_at_rest(p, theta, xi1, xi2, f1_active)


def roots_on_grid(fun, grid, direction: int = 0, xtol: float = 1e-15) -> list:
    """The roots of the vectorised ``fun`` bracketed by sign changes between neighbouring
    points of ``grid`` (ascending), refined by Brent's method, ascending. ``direction``
    -1: only where fun falls through zero (> 0 then <= 0); 0: every sign change (a grid
    point where fun is exactly 0 is a root)."""
    grid = np.asarray(grid, dtype=float)
    v = np.asarray(fun(grid), dtype=float)
    if direction < 0:
        idx = np.nonzero((v[:-1] > 0.0) & (v[1:] <= 0.0))[0]
    else:
        idx = np.nonzero((v[:-1] == 0.0) | (v[:-1] * v[1:] < 0.0))[0]
    return [float(grid[i]) if v[i] == 0.0 else bracketed_root(fun, grid[i], grid[i + 1], xtol)
            for i in idx]


def bracketed_root(fun, lo: float, hi: float, xtol: float = 1e-15) -> float:
    """Brent's root of ``fun`` in [lo, hi], where fun(lo) and fun(hi) differ in sign."""
    return float(brentq(lambda x: float(fun(x)), lo, hi, xtol=xtol,
                        rtol=4 * np.finfo(float).eps))


def root_along_force(fun, x: float, max_shift: float, first_step: float) -> float | None:
    """The stable root of ``fun`` (a generalised force) that the structure at rest at ``x``
    moves to quasistatically: searched from x in the direction of fun(x), by steps doubling
    from ``first_step``, no further than ``max_shift``; the first bracket where fun changes
    sign is refined by Brent's method. None if there is no sign change within max_shift (a
    fold: the equilibrium is lost)."""
    q = float(fun(x))
    if q == 0.0:
        return float(x)
    d = 1.0 if q > 0.0 else -1.0
    a, step = float(x), float(first_step)
    while True:
        b = x + d * min(step, max_shift)
        qb = float(fun(b))
        if (qb <= 0.0) if d > 0.0 else (qb >= 0.0):
            return b if qb == 0.0 else bracketed_root(fun, min(a, b), max(a, b))
        if step >= max_shift:
            return None
        a, step = b, 2.0 * step


def bisect_increasing(f, lo, hi, iters=60):
    """The batch form of the root finding: vectorised bisection for an increasing f with
    f(lo) < 0 < f(hi) (arrays of designs)."""
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        pos = f(mid) > 0.0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    return 0.5 * (lo + hi)


def stable_roots(p: PrbParameters, lo: float, hi: float, xi1=0.0, xi2=0.0,
                 f1_active=True, n=GRID_POINTS) -> list:
    """Every stable root of Q in [lo, hi] (Q falling through 0), ascending."""
    return roots_on_grid(lambda th: generalized_force_at_rest(p, th, xi1, xi2, f1_active),
                         np.linspace(lo, hi, n), direction=-1)


def equilibrium_angle(p: PrbParameters, branch: str, xi1: float = 0.0, xi2: float = 0.0,
                      f1_active: bool = True):
    """Stable equilibrium theta (rad) in contact, at rest, for fixed fractions, or None.

    ``branch`` 's1': on the tape's rising branch (below its peak rotation), the root nearest
    the peak; 's2': beyond the foot of the drop (post-buckled plateau), the first root."""
    lock = p.tape_law.lock_rotation
    if branch == 's1':
        roots = stable_roots(p, lock - 0.35, lock, xi1, xi2, f1_active)[::-1]
    elif branch == 's2':
        roots = stable_roots(p, tape_spring(p.tape_law).buckled_rotation,
                             min(float(p.tape_law.rotation[-1]), 1.4), xi1, xi2, f1_active)
    else:
        raise ValueError(f"branch must be 's1' or 's2', got {branch!r}")
    return roots[0] if roots else None


def equilibria_batch(geo: Geometry, tape_law):
    """(theta_s1, theta_s2, reason) per design, vectorised (Fig. 1a, no actuators; a
    Geometry of floats: one design, 0-d arrays): the check of the bare structure that the
    batches (jumper_analysis.design.feasibility) and the cycle engine's start (make_cycle)
    both make. S1 on the rising branch [rotation[0], lock rotation], S2 on the post-buckled
    branch [regain, straight leaf]; the residual M_tape - EI phi/a increases on both."""
    straight = geo.straight_leaf_angle

    def r(th):
        return np.asarray(tape_spring(tape_law).moment(th)) - leaf_moment_at(geo, th)

    n = np.broadcast(geo.alpha, geo.ei, geo.a).shape
    lo1 = np.full(n, float(tape_law.rotation[0]))
    hi1 = np.minimum(np.full(n, tape_law.lock_rotation), straight)
    lo2 = np.full(n, tape_law.regain_stiffness_rotation)
    hi2 = straight
    reason = np.full(n, '', dtype=object)
    with np.errstate(all='ignore'):
        ok1 = (r(lo1) < 0.0) & (r(hi1) > 0.0)
        ok2 = (r(lo2) < 0.0) & (hi2 > lo2)
        s1 = np.where(ok1, bisect_increasing(r, lo1, hi1), np.nan)
        s2 = np.where(ok2, bisect_increasing(r, lo2, np.maximum(hi2, lo2)),
                      np.nan)
    reason[~ok2] = 'no S2 (leaf moment below M* where the tape regains stiffness)'
    reason[~ok1] = 'no S1 (tape and leaf curves do not cross before the lock)'
    return s1, s2, reason
