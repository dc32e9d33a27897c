"""Per-corner moment-rotation of tape and leaf (Santer Fig. 1a), the equilibria S1, U, S2,
their stability, and the Sec. 2.2 check that no state with one tape bent is stable.

Per corner, as a function of the absolute corner rotation theta (rad, 0 = tapes straight):

* tape:  M_tape(theta), the description's piecewise-linear law (``jumper_sim_node.laws.tape``);
* leaf:  M_ls(theta) = EI phi / a, phi = pi - 2 alpha - 2 theta (Eq. 12).

Equilibria are the roots of the per-corner residual r(theta) = M_tape - M_ls (Fig. 1a's
intersections), the PRB model's (``prb.equilibria.corner_residual`` = -Q/2 at rest, gravity
0; without actuators no spring acts). With ``actuators=True`` the cold NiTi springs join
(F1 share and F2 count per half from the description, both cold: xi = 0). An equilibrium
is stable when the stiffness dr/dtheta > 0 (= d2V/dtheta2 / 2 of the half model); without
actuators that is k_tape + 2 EI / a.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from jumper_description.design.description import Description
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb import dynamics as prb_dynamics
from jumper_sim_node.models.prb.equilibria import corner_residual, roots_on_grid
from jumper_sim_node.models.prb.kinematics import kinematics


class EquilibriumError(ValueError):
    """The design does not have the bistable S1 / U / S2 structure."""


def leaf_moment(desc: Description, theta):
    """M_ls = EI phi / a per corner, N m (Eq. 12)."""
    phi = desc.leaf_turning_angle(theta)
    return desc.leaf.bending_stiffness * phi / desc.leaf.length


def tape_moment(desc: Description, theta):
    """M_tape(theta) per corner, N m."""
    return tape_spring(desc.tape_law).moment(theta)


def _params(desc: Description, f2_springs_per_half=None):
    return prb_dynamics.PrbParameters.from_description(
        desc, case='with', gravity=0.0, f2_springs_per_half=f2_springs_per_half)


def actuator_moment(desc: Description, theta, *, f2_springs_per_half=None):
    """Per-corner moment of the cold actuators resisting theta, (n2 F2 x2' + s1 F1 x1') / 2,
    N m (F1 and F2 cold, Eq. 2)."""
    p = _params(desc, f2_springs_per_half)
    k = kinematics(p.geometry, theta)
    zero = np.zeros_like(np.asarray(theta, dtype=float))
    full = prb_dynamics.generalized_force(p, k, zero, 0.0, 0.0, f1_active=True)
    bare = 2.0 * k.m_leaf - 2.0 * tape_spring(p.tape_law).moment(k.theta)
    return -(full - bare) / 2.0


def residual(desc: Description, theta, *, actuators=False, f2_springs_per_half=None):
    """r(theta) = M_tape - M_ls (+ actuator moment), N m; equilibria are its roots (the PRB
    model's corner_residual)."""
    p = _params(desc, f2_springs_per_half)
    if not actuators:
        p = replace(p, f2_count=0)
    return corner_residual(p, theta, f1_active=actuators)


def stiffness(desc: Description, theta, *, actuators=False, f2_springs_per_half=None,
              h=1e-7):
    """dr/dtheta, N m/rad (> 0: stable). Exact for tape and leaf; the smooth actuator part by
    a central difference."""
    k = (np.asarray(tape_spring(desc.tape_law).stiffness(theta))
         + 2.0 * desc.leaf.bending_stiffness / desc.leaf.length)
    if actuators:
        th = np.asarray(theta, dtype=float)
        k = k + (actuator_moment(desc, th + h, f2_springs_per_half=f2_springs_per_half)
                 - actuator_moment(desc, th - h, f2_springs_per_half=f2_springs_per_half)
                 ) / (2.0 * h)
    return k


@dataclass(frozen=True)
class Equilibrium:
    theta: float            # rad
    moment: float           # tape moment there, N m
    stiffness: float        # N m/rad
    stable: bool


@dataclass(frozen=True)
class Equilibria:
    s1: Equilibrium
    u: Equilibrium
    s2: Equilibrium
    roots: tuple            # every root found, ascending
    actuators: bool

    def as_dict(self) -> dict:
        def one(e):
            return {'theta_deg': math.degrees(e.theta), 'moment_nmm': e.moment * 1e3,
                    'stiffness_nmm_per_rad': e.stiffness * 1e3, 'stable': e.stable}
        return {'S1': one(self.s1), 'U': one(self.u), 'S2': one(self.s2),
                'actuators': self.actuators}


def find_roots(desc: Description, *, actuators=False, f2_springs_per_half=None,
               lo=None, hi=None, step_deg=0.01):
    """All sign changes of the residual on [lo, hi] (default: -5 deg .. the straight-leaf
    angle), refined by Brent's method. The grid includes the tape law's break points."""
    lo = math.radians(-5.0) if lo is None else lo
    hi = desc.straight_leaf_angle if hi is None else hi
    grid = np.unique(np.concatenate([
        np.arange(lo, hi, math.radians(step_deg)), [hi],
        [r for r in desc.tape_law.rotation if lo < r < hi]]))

    return roots_on_grid(lambda x: residual(desc, x, actuators=actuators,
                                            f2_springs_per_half=f2_springs_per_half),
                         grid, xtol=1e-14)


def equilibria(desc: Description, *, actuators=False, f2_springs_per_half=None) -> Equilibria:
    """S1 (first stable root), U (the unstable root after it) and S2 (the last stable root).
    Raises :class:`EquilibriumError` with a one-line reason when the design is not bistable."""
    roots = find_roots(desc, actuators=actuators, f2_springs_per_half=f2_springs_per_half)
    eqs = []
    for r in roots:
        k = float(stiffness(desc, r, actuators=actuators,
                            f2_springs_per_half=f2_springs_per_half))
        eqs.append(Equilibrium(r, float(tape_moment(desc, r)), k, k > 0.0))
    stable = [e for e in eqs if e.stable]
    if not stable:
        raise EquilibriumError('no stable equilibrium between -5 deg and the straight leaf')
    s1 = stable[0]
    later_stable = [e for e in stable if e.theta > s1.theta]
    if not later_stable:
        raise EquilibriumError(
            f'no S2: the only stable state is at {math.degrees(s1.theta):.3f} deg '
            f'(M_ls never falls to the post-buckled moment before the leaf is straight)')
    s2 = later_stable[-1]
    unstable = [e for e in eqs if not e.stable and s1.theta < e.theta < s2.theta]
    if not unstable:
        raise EquilibriumError('no unstable equilibrium between S1 and S2')
    return Equilibria(s1=s1, u=unstable[0], s2=s2, roots=tuple(roots), actuators=actuators)


def s2_closed_form(desc: Description) -> float:
    """S2 on the post-buckled plateau, where M* = EI phi / a: theta = (pi - 2 alpha - M* a /
    EI) / 2, rad."""
    return 0.5 * (math.pi - 2.0 * desc.corner.alpha
                  - desc.tape_law.post_buckled_moment * desc.leaf.length
                  / desc.leaf.bending_stiffness)


# ----------------------------------------------------------------------------------------
# Sec. 2.2: no stable state with one tape bent.
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OneTapeBentCheck:
    """Sec. 2.2: "the moment exerted by the leaf springs on the straight tape spring when the
    other tape spring is bent is greater than M_lock".

    Formulation (linear slope-deflection of each leaf, no sway: the horizontal positions of
    a leaf's two ends stay equal, as both tapes are symmetric about the vertical axis):
    end rotations relative to the (vertical) chord phi_s = (pi/2 - alpha) - theta_s at the
    straight-tape corner, phi_b = (pi/2 - alpha) - theta_b at the bent one, and

        M_s = (2 EI / a) (2 phi_s - phi_b),   M_b = (2 EI / a) (2 phi_b - phi_s)

    (equal rotations give the circular arc of Eq. 12, M = EI phi / a). The straight tape is
    held straight (theta_s = 0), the bent tape sits in its own equilibrium on the
    post-buckled branch, M_tape(theta_b) = M_b; the criterion is M_s > M_lock.

    ``compliant_*``: the same two-corner system with the straight tape free to rotate on its
    pre-buckling branch (M_tape(theta_s) = M_s); when its solution has theta_s below the lock
    rotation, that state would be an equilibrium on the rising (stable) branch. Reported for
    information: for the paper's design it lands just below M_lock, i.e. the criterion is
    sensitive to the tape's pre-buckling stiffness, which Fig. 1a only shows roughly.
    """

    theta_bent: float           # rad, bent tape's corner rotation
    moment_on_straight: float   # M_s, N m
    lock_moment: float          # M_lock, N m
    passes: bool                # M_s > M_lock: no stable one-tape-bent state
    compliant_theta_straight: float   # rad (nan if none on the rising branch)
    compliant_moment: float     # N m (nan if none)

    @property
    def margin(self) -> float:
        """M_s / M_lock - 1."""
        return self.moment_on_straight / self.lock_moment - 1.0

    def as_dict(self) -> dict:
        return {'theta_bent_deg': math.degrees(self.theta_bent),
                'moment_on_straight_nmm': self.moment_on_straight * 1e3,
                'lock_moment_nmm': self.lock_moment * 1e3, 'margin': self.margin,
                'passes': self.passes,
                'compliant_theta_straight_deg': math.degrees(self.compliant_theta_straight),
                'compliant_moment_nmm': self.compliant_moment * 1e3}


def _bent_equilibrium(desc: Description, theta_s: float) -> float:
    """theta_b on the post-buckled branch with M_tape(theta_b) = M_b(theta_s, theta_b)."""
    ei_a = desc.leaf.bending_stiffness / desc.leaf.length
    q = desc.straight_leaf_angle

    def f(tb):
        return (float(tape_spring(desc.tape_law).moment(tb))
                - 2.0 * ei_a * (2.0 * (q - tb) - (q - theta_s)))

    lo, hi = desc.tape_law.regain_stiffness_rotation, q + 0.5 * (math.pi / 2 - q)
    if f(lo) * f(hi) > 0.0:
        return float('nan')
    return float(brentq(f, lo, hi, xtol=1e-14))


def one_tape_bent_check(desc: Description) -> OneTapeBentCheck:
    ei_a = desc.leaf.bending_stiffness / desc.leaf.length
    q = desc.straight_leaf_angle
    law = desc.tape_law
    tb = _bent_equilibrium(desc, 0.0)
    m_s = 2.0 * ei_a * (2.0 * q - (q - tb)) if math.isfinite(tb) else float('nan')

    def g(ts):
        tb_ = _bent_equilibrium(desc, ts)
        return float(tape_spring(law).moment(ts)) - 2.0 * ei_a * (2.0 * (q - ts) - (q - tb_))

    ts_c, m_c = float('nan'), float('nan')
    lock = law.lock_rotation
    try:
        if g(0.0) * g(lock) < 0.0:
            ts_c = float(brentq(g, 0.0, lock, xtol=1e-14))
            m_c = float(tape_spring(law).moment(ts_c))
    except ValueError:
        pass
    return OneTapeBentCheck(theta_bent=tb, moment_on_straight=m_s,
                            lock_moment=law.lock_moment,
                            passes=bool(math.isfinite(m_s) and m_s > law.lock_moment),
                            compliant_theta_straight=ts_c, compliant_moment=m_c)


__all__ = ['Equilibria', 'Equilibrium', 'EquilibriumError', 'OneTapeBentCheck',
           'actuator_moment', 'equilibria', 'find_roots', 'leaf_moment',
           'one_tape_bent_check', 'residual', 's2_closed_form', 'stiffness', 'tape_moment']
