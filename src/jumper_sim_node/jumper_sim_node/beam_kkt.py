"""Saddle-point solves of the beam core at a moving state: consistent accelerations and
multipliers after a change of the force law or the constraints, and the touchdown impulse.

Both use the matrix [[M, G^T], [G, 0]] (M the configuration-dependent mass matrix, G the
gradients of the active constraints) that :func:`beam_core.consistent_acceleration` builds,
with the same tiny regularising mass on massless directions and the same check against the
unregularised equations.

* :func:`consistent_state`: M a + G^T lam = -(F(u, v) + gyroscopic(u, v)),
  G a = -gamma(u, v), gamma = d2g/dt2 at a = 0: the velocity terms of the constraints'
  second derivative. For a point constraint on p = X + u + R(r) d, gamma = -sign w_c r_dot^2
  (w = R(r) d); linear constraints have none; the rigid-arc rows (S, eps of every element)
  take it from a central second difference of g along v.
* :func:`impulse`: M dv + G^T Lam = 0, G (v + dv) = target (the active constraints' velocity
  after the impact: -e times the feet's vertical velocity before, 0 for the bilateral ones).
"""
from __future__ import annotations

import math

import numpy as np

from .beam_core import BeamError, HhtState, System, band_to_dense


def _mass_kkt(sys: System, u):
    """Band and dense forms of [[M + reg, G^T], [G, 0]] at u (regularised on massless
    dofs as consistent_acceleration does)."""
    ndof = sys.ndof
    zero = np.zeros(ndof)
    _, _, _, ab, P = sys.assemble(u, None, kstat=0.0, vel=zero, acc=zero, cm=1.0, cv=0.0,
                                  scale=1.0, kcol=1.0)
    A = band_to_dense(ab, P)
    m_ref = max(float(np.max(sys.mass_diag[0::3])), 1e-30)
    lref = sys.length_scale()
    reg = np.zeros(ndof)
    reg[0::3] = reg[1::3] = 1e-9 * m_ref
    reg[2::3] = 1e-9 * m_ref * lref * lref
    reg = np.where(sys.mass_diag > 0.0, 0.0, reg)
    ab2 = ab.copy(order='F')
    ab2[P['lower'] + P['upper'], P['inv'][:ndof]] += reg
    return ab2, A, P


def constraint_gamma(sys: System, u, v):
    """Velocity part of the active constraints' second time derivative, (nc,)."""
    P = sys._build_pattern()
    gam = np.zeros(P['nc'])
    ul, vl = u.tolist(), v.tolist()
    for j, (pc, _, terms, _) in enumerate(P['pc_plan']):
        acc = 0.0
        for (node, d0, d1, comp, sign, _) in terms:
            r = ul[3 * node + 2]
            c, s = math.cos(r), math.sin(r)
            wc = (c * d0 - s * d1) if comp == 0 else (s * d0 + c * d1)
            om = vl[3 * node + 2]
            acc -= sign * wc * om * om
        gam[j] = acc
    if sys.rigid_arcs:
        npl = P['npl']
        vmax = float(np.max(np.abs(v) * sys._du_w)) if len(v) else 0.0
        if vmax > 0.0:
            eps = 1e-4 / vmax
            g = [sys.assemble(u + k * eps * v, None, want_k=False)[2][npl:]
                 for k in (1.0, 0.0, -1.0)]
            gam[npl:] = (g[0] - 2.0 * g[1] + g[2]) / (eps * eps)
    return gam


def consistent_state(sys: System, t: float, u, v, scale: float, where: str = ''):
    """The HhtState at (u, v) whose accelerations and multipliers satisfy the equations of
    motion and the acceleration-level constraints exactly (see the module doc)."""
    ndof = sys.ndof
    ab2, A, P = _mass_kkt(sys, u)
    F, Fi, _, _, _ = sys.assemble(u, None, vel=v, acc=np.zeros(ndof), scale=1.0,
                                  want_k=False)
    rhs = np.concatenate([-(F + Fi), -constraint_gamma(sys, u, v)])
    x = sys.solve(ab2, P, rhs)
    resid = float(np.max(np.abs(A @ x - rhs)))
    fscale = max(float(np.max(np.abs(F + Fi))), 1e-30)
    if resid > 1e-5 * fscale:
        raise BeamError(f'inconsistent accelerations{where} at t = {t:.6e} s: residual '
                        f'{resid:.3e} N (a massless dof carries an unbalanced force)')
    a, lam = x[:ndof], x[ndof:] / scale
    Fs, _, _, _, _ = sys.assemble(u, lam, scale=scale, vel=v, acc=a, want_k=False)
    return HhtState(t, np.array(u, dtype=float), np.array(v, dtype=float), a, lam, Fs)


def impulse(sys: System, u, v, target):
    """Velocity after an impulsive constraint change: (v + dv, Lam) with the active
    constraints' velocities G (v + dv) = target (nc,) and no impulse elsewhere."""
    ndof = sys.ndof
    ab2, A, P = _mass_kkt(sys, u)
    G = A[ndof:, :ndof]
    rhs = np.concatenate([np.zeros(ndof), np.asarray(target, dtype=float) - G @ v])
    x = sys.solve(ab2, P, rhs)
    return v + x[:ndof], x[ndof:]
