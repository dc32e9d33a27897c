"""The compiled march of prb.batch: every design's paper-mode snap, one design at a time in
machine code (numba, through :mod:`jumper_sim_node.integrators.jit`).

Nothing here rewrites an equation. :func:`contact` composes, for one state of one design,
the same functions :class:`jumper_sim_node.models.prb.dynamics.ScalarPrb` composes (its
``contact`` with F1 off): prb.kinematics' kinematic_terms and mass_terms on FLOAT_OPS,
laws.tape's segment_moment, laws.actuator's force_scalar (on niti's scalar Eqs. 1-2),
prb.dynamics' q_terms, slip_terms and contact_terms; the step is
integrators.explicit.rk4_second_order_step. integrators.jit compiles those very functions
(test_prb_batch_kernel holds :func:`contact` equal to ScalarPrb's to the bit).

A design's march stops at its own liftoff (no step is spent on designs that are done, no
per-step work on the others) and its liftoff is located inside the crossing step by the
Illinois iteration of prb.batch, design by design, with the same arithmetic.

``python -m jumper_sim_node.models.prb.batch`` compiles the kernel into the cache
(``make build`` runs it; prb.batch.warm_cache).
"""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.integrators import jit
from jumper_sim_node.integrators.explicit import rk4_second_order_step
from jumper_sim_node.laws.actuator import force_scalar
from jumper_sim_node.laws.actuator import spring_fields as actuator_spring_fields
from jumper_sim_node.laws.tape import segment_moment
from jumper_sim_node.models.prb.dynamics import (
    contact_terms,
    q_terms,
    slip_direction_scalar,
    slip_terms,
)
from jumper_sim_node.models.prb.kinematics import FLOAT_OPS, kinematic_terms, mass_terms

#: the spring's coefficients as the kernel takes them (laws.actuator's, by prb.batch's name)
spring_fields = actuator_spring_fields
SIN, COS, SINC3 = FLOAT_OPS
#: the Illinois iteration's cap and its tolerance on s, relative to the step (prb.batch's)
LOCATE_MAX_ITER = 50
LOCATE_TOL = 1e-12


def contact(th, thd, geo, m, extra, table, spring, unilateral, n2, s1, gravity, damping,  # noqa: PLR0913, PLR0917  (plain floats: compiled by numba, where a record costs a call)
            friction, mu_lever, slip_rate):
    """(theta_ddot, lam per foot) of one design in contact, F1 off, F2 at xi = 0 (cold, or
    no force ``unilateral``): ScalarPrb.contact(th, thd, 0, 0, f1_active=False) on plain
    floats. ``geo``: (a, b, alpha, l1, l2, l0, ei); ``extra``: None or the 7 floats of
    Geometry.extra_masses; ``table``: laws.tape's (rotations, moments, slopes)."""
    a, b, alpha, l1, l2, l0, ei = geo
    (_, _, _, _, _, _, xb_d, xb_dd, _, xt_d, xt_dd, _, y_d, y_dd, _, x1_d, x2, x2_d,
     m_leaf) = kinematic_terms(th, a, b, alpha, l1, l2, l0, ei, SIN, COS, SINC3)
    A, B, D, E, M, _ = mass_terms(m, extra, xb_d, xb_dd, xt_d, xt_dd, y_d, y_dd)
    r, mo, k = table
    i = np.searchsorted(r, th, side='right') - 1       # laws.tape's segment lookup
    i = max(i, 0)
    q = q_terms(segment_moment(r, mo, k, i, th), m_leaf, 0.0, x1_d,
                force_scalar(spring, unilateral, x2, 0.0), x2_d, gravity * D, thd, n2, s1,
                damping)
    if friction == 0.0:                                 # prb.dynamics.friction_of
        fr, moving = 0.0, 1.0
    else:
        fr, moving = slip_terms(mu_lever, y_d, thd, q, M, gravity, slip_rate,
                                slip_direction_scalar)
    return contact_terms(A, B, q, thd, D, E, M, gravity, fr, moving)


def march(th0, args, dt, n_max, friction):
    """RK4 steps of one design from rest at th0 until its ground force crosses zero.
    (status, theta, theta_dot, theta_ddot, t0, steps) with prb.batch's status codes: 0
    lifted off (the state at the start of the crossing step, which starts at t0), 1 no
    positive acceleration at release, 2 no positive ground force, 3 no liftoff in n_max
    steps, 4 a bad state (theta below the start or past 90 deg, non-finite, feet sliding
    back under friction: the state after the step)."""
    th, w = th0, 0.0
    a, lam = contact(th, w, *args)
    if not a > 0.0:
        return 1, th, w, a, 0.0, 0
    if not lam > 0.0:
        return 2, th, w, a, 0.0, 0
    for step in range(n_max):
        th1, w1 = rk4_second_order_step(contact, th, w, a, dt, *args)
        a1, lam1 = contact(th1, w1, *args)
        if lam1 <= 0.0:
            return 0, th, w, a, step * dt, step + 1
        if not ((th1 >= th0 - 1e-12) and (th1 < 0.5 * math.pi) and math.isfinite(th1)
                and math.isfinite(w1) and ((w1 >= 0.0) or (friction == 0.0))):
            return 4, th1, w1, a, 0.0, step + 1
        th, w, a = th1, w1, a1
    return 3, th, w, a, 0.0, n_max


def locate(th, w, a, dt, args):
    """The Illinois (modified regula falsi) root s in [0, dt] of lam(RK4 step of length s)
    from (th, w, a) with lam(0) > 0 >= lam(dt): prb.batch's iteration, design by design
    (stops when the bracket is below LOCATE_TOL dt or the estimate has settled)."""
    lo, hi = 0.0, dt
    flo = contact(th, w, *args)[1]
    x, v = rk4_second_order_step(contact, th, w, a, dt, *args)
    fhi = contact(x, v, *args)[1]
    if fhi == 0.0:
        return dt
    s, side, tol = 0.5 * dt, 0, LOCATE_TOL * dt
    for _ in range(LOCATE_MAX_ITER):
        den = flo - fhi
        sn = (lo * (-fhi) + hi * flo) / den if den > 0.0 else 0.5 * (lo + hi)
        if sn < lo:  # noqa: PLR1730  (np.clip(sn, lo, hi) with NaN kept, as compiled)
            sn = lo
        sn = min(sn, hi)
        x, v = rk4_second_order_step(contact, th, w, a, sn, *args)
        fs = contact(x, v, *args)[1]
        right = fs <= 0.0                      # root in [lo, sn]
        if right:                              # Illinois: halve the end kept twice
            fhi, hi = fs, sn
            if side == 1:
                flo = 0.5 * flo
        else:
            flo, lo = fs, sn
            if side == -1:
                fhi = 0.5 * fhi
        settled = (abs(sn - s) <= tol) or (hi - lo <= tol) or (fs == 0.0)
        side, s = (1 if right else -1), sn
        if settled:
            break
    return s


FILES = jit.compile_source(contact, march, locate, rk4_second_order_step) + (__file__,)


@jit.kernel(FILES)
def snap_designs(th0, geo, m, extras, table, spring, unilateral, f2, s1, gravity, damping,  # noqa: PLR0913, PLR0917  (plain floats: compiled by numba, where a record costs a call)
                 friction, mu_lever, slip_rate, dt, n_max):
    """The march and the located liftoff of every design (arrays of shape (N,); ``geo``:
    the 7 arrays of the kinematics, ``extras``: None or a (7, N) array of the extra
    masses). Returns (status, theta, theta_dot, t_liftoff, steps): status 0 with the
    located liftoff (an RK4 step of length s from the start of the crossing step), the
    others with the state where the design stopped and t_liftoff NaN; steps the most
    steps any design took."""
    n = th0.size
    status = np.empty(n, dtype=np.int64)
    th, w, t_lift = np.empty(n), np.empty(n), np.full(n, np.nan)
    steps = 0
    for j in range(n):
        g = (geo[0][j], geo[1][j], geo[2][j], geo[3][j], geo[4][j], geo[5][j], geo[6][j])
        ex = None if extras is None else (extras[0, j], extras[1, j], extras[2, j],
                                          extras[3, j], extras[4, j], extras[5, j],
                                          extras[6, j])
        args = (g, m[j], ex, table, spring, unilateral, f2[j], s1, gravity, damping,
                friction, mu_lever[j], slip_rate)
        st, th_j, w_j, a_j, t0, taken = march(th0[j], args, dt, n_max, friction)
        status[j] = st
        steps = max(steps, taken)
        if st == 0:
            sj = locate(th_j, w_j, a_j, dt, args)
            t_lift[j] = t0 + sj
            th_j, w_j = rk4_second_order_step(contact, th_j, w_j, a_j, sj, *args)
        th[j], w[j] = th_j, w_j
    return status, th, w, t_lift, steps

