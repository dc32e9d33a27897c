"""HHT-alpha time integration on the beam core (beam.system.System), and the saddle-point
solves of a moving state.

* :func:`hht_step`: one HHT-alpha step (SAMCEF convention) with Newton on the consistent
  tangent; :class:`StepControl`: its automated step size (the paper-mode snap's and the
  cycle's); :func:`consistent_acceleration`: the start at rest.
* :func:`consistent_state`: accelerations and multipliers consistent with a new force law
  or constraint set at the same (u, v); :func:`impulse`: the velocity jump of an impulsive
  constraint change (touchdown).

Both saddle-point solves use the matrix [[M, G^T], [G, 0]] (M the configuration-dependent
mass matrix, G the gradients of the active constraints) with a tiny regularising mass on
massless directions, checked against the unregularised equations.

* consistent_state: M a + G^T lam = -(F(u, v) + gyroscopic(u, v)), G a = -gamma(u, v),
  gamma = d2g/dt2 at a = 0: the velocity terms of the constraints' second derivative. For a
  point constraint on p = X + u + R(r) d, gamma = -sign w_c r_dot^2 (w = R(r) d); linear
  constraints have none; the rigid-arc rows (S, eps of every element) take it from a
  central second difference of g along v.
* impulse: M dv + G^T Lam = 0, G (v + dv) = target (the active constraints' velocity after
  the impact: -e times the feet's vertical velocity before, 0 for the bilateral ones).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumper_sim_node.models.beam import assembly_kernel, kernels, newton, saddle_kernel
from jumper_sim_node.models.beam.assembly import band_to_dense
from jumper_sim_node.models.beam.parts import BeamError
from jumper_sim_node.models.beam.system import System


def inertia_force(sys: System, u, vel, acc):
    """Generalized inertia forces (d/dt dT/dv - dT/du), (3n,) (assembly_kernel.inertia)."""
    return assembly_kernel.inertia(u, vel, acc, sys.mass_diag, sys.pattern()['kernel_plan'][3])


@dataclass
class HhtState:
    t: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    lam: np.ndarray        # scaled multipliers (lambda = scale * lam)
    Fs: np.ndarray         # static force F(u, lam) incl. constraint forces


def consistent_acceleration(sys: System, u, scale, where=''):
    """Start at rest: accelerations and multipliers from
    [[M, G^T], [G, 0]] [a; lam] = [-F(u); 0]. Massless directions (a massless leaf, its
    rotations) carry no force at a placed equilibrium; a tiny regularising mass there makes
    the system solvable, and the result is checked against the unregularised equations."""
    ndof = sys.ndof
    F, ab2, ab, P = _mass_kkt(sys, u)
    rhs = np.concatenate([-F, np.zeros(P['nc'])])
    x = sys.solve(ab2, P, rhs)
    resid = float(np.max(np.abs(_matvec(ab, P, x) - rhs)))
    fscale = max(float(np.max(np.abs(F))), 1e-30)
    if resid > 1e-5 * fscale:
        raise BeamError(f'inconsistent initial accelerations{where}: residual {resid:.3e} N '
                        '(a massless dof carries an unbalanced force)')
    a, lam = x[:ndof], x[ndof:] / scale
    Fs, _, _, _, _ = sys.assemble(u, lam, scale=scale, want_k=False)
    return HhtState(0.0, np.array(u, dtype=float), np.zeros(ndof), a, lam, Fs)


def hht_step(sys: System, st: HhtState, h: float, alpha: float, *, scale: float,
             tol: float = 1e-10, max_iter: int = 12, guess=None):
    """One HHT-alpha step (SAMCEF convention: 0 <= alpha <= 1/3, beta = (1+alpha)^2/4,
    gamma = 1/2 + alpha) of

        M a_{n+1} + (1-alpha) F(u_{n+1}, lam_{n+1}) + alpha F(u_n, lam_n) = 0,  g(u_{n+1}) = 0

    with Newton iterations on the consistent tangent, stopped by :func:`newton.converged
    <jumper_sim_node.models.beam.newton.converged>`, from
    a = a_n, lam = lam_n, or with ``guess`` = (dofs, u1, u2, h1, h2) on those dofs (int64)
    the quadratic through u_n, u1 (h1 before t_n) and u2 (h1 + h2 before) at t_n + h (u1,
    u2 float arrays). Returns (new state, iterations) or (None, iterations) when Newton fails."""
    P = sys.pattern()
    g = _NO_GUESS if guess is None else guess
    # one compiled call (newton.hht: the step's predictor, the Newton iterations on the
    # assembly, the solve and the update, the state at the step's end)
    outcome, its, info, u, v, a, lam, Fs = newton.hht(
        (st.u, st.v, st.a, st.lam, st.Fs), float(h), float(alpha), g, sys.du_weights,
        float(tol), int(max_iter), float(scale), sys.assembly.kernel_args(P),
        P['kernel_plan'], P['band'])
    if outcome == newton.SINGULAR:
        raise BeamError(f'singular tangent (LAPACK gbsv info {info})')
    if outcome != newton.CONVERGED:
        return None, its
    return HhtState(st.t + h, u, v, a, lam, Fs), its


_NO_GUESS = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0), 0.0, 0.0)


class StepControl:
    """HHT's automated step size, one rule for the paper-mode snap and the cycle: Newmark's
    local error estimate of a step h, |beta - 1/6| h^2 da / lref (da: the largest change of
    acceleration over the step on the dofs with inertia, lref: the leaf length), at most
    ``tol``; a rejected step shrinks by 0.9 (tol / err)^(1/3) (at least 0.2 x), a Newton
    failure by 4 x, neither below a floor; an accepted one proposes the next size
    0.9 (tol / err)^(1/3) x (0.5 x to ``growth`` x), at most ``h_max``."""

    def __init__(self, alpha: float, tol: float, lref: float, h_max: float, growth: float):
        self.err_c = abs(0.25 * (1.0 + alpha) ** 2 - 1.0 / 6.0)
        self.tol, self.lref, self.h_max, self.growth = tol, lref, h_max, growth

    def error(self, h: float, da: float) -> float:
        """The local error estimate of a step h with acceleration change da."""
        return self.err_c * h * h * da / self.lref

    def rejects(self, h: float, err: float, h_min: float) -> bool:
        """Whether the step h of error err is rejected (steps of h_min or less never are)."""
        return err > self.tol and h > h_min

    def after_rejection(self, h: float, err: float, floor: float = 0.0) -> float:
        """The size to retry a rejected step h of error err with."""
        return max(h * max(0.2, 0.9 * (self.tol / err) ** (1.0 / 3.0)), floor)

    def after_failure(self, h: float, floor: float = 0.0) -> float:
        """The size to retry a step h whose Newton iteration failed with."""
        return max(0.25 * h, floor)

    def next_size(self, h: float, err: float) -> float:
        """The size to try after an accepted step h of error err."""
        fac = 0.9 * (self.tol / max(err, 1e-300)) ** (1.0 / 3.0)
        return min(h * min(self.growth, max(0.5, fac)), self.h_max)


def _matvec(ab, P, x):
    """A x for the band matrix ab (nrow, ntot) of the pattern P (original ordering)."""
    return kernels.band_matvec(ab.T.ravel(), P['lower'], P['upper'], P['perm'], x)


def _mass_kkt(sys: System, u):
    """(F(u) at rest, [[M + reg, G^T], [G, 0]] at u and the same without reg, both in band
    form, pattern): the mass matrix regularised on massless dofs by :func:`_regularising_mass`
    (saddle_kernel.mass_kkt), so that the saddle-point system is solvable."""
    P = sys.pattern()
    nrow, ntot = P['shape']
    F, ab2, ab = saddle_kernel.mass_kkt(u, _regularising_mass(sys, P),
                                        sys.assembly.kernel_args(P), P['kernel_plan'],
                                        P['band'])
    return F, ab2.reshape(ntot, nrow).T, ab.reshape(ntot, nrow).T, P


def _regularising_mass(sys: System, P) -> np.ndarray:
    """1e-9 of the corner mass (of its length-squared on rotations) on the dofs without
    mass, 0 elsewhere (ndof,); kept in the pattern P (it depends on the system only)."""
    reg = P.get('mass_reg')
    if reg is None:
        m_ref = max(float(np.max(sys.mass_diag[0::3])), 1e-30)
        lref = sys.length_scale()
        reg = np.zeros(sys.ndof)
        reg[0::3] = reg[1::3] = 1e-9 * m_ref
        reg[2::3] = 1e-9 * m_ref * lref * lref
        reg = P['mass_reg'] = np.where(sys.mass_diag > 0.0, 0.0, reg)
    return reg


def constraint_gamma(sys: System, u, v):
    """Velocity part of the active constraints' second time derivative, (nc,)."""
    P = sys.pattern()
    gam = np.zeros(P['nc'])
    ul, vl = u.tolist(), v.tolist()
    for j, (_pc, _, terms, _) in enumerate(P['pc_plan']):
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
        vmax = float(np.max(np.abs(v) * sys.du_weights)) if len(v) else 0.0
        if vmax > 0.0:
            eps = 1e-4 / vmax
            g = [sys.assemble(u + k * eps * v, None, want_k=False)[2][npl:]
                 for k in (1.0, 0.0, -1.0)]
            gam[npl:] = (g[0] - 2.0 * g[1] + g[2]) / (eps * eps)
    return gam


def consistent_state(sys: System, t: float, u, v, scale: float, where: str = '',
                     unchecked=(), *, static_force: bool = True):
    """The HhtState at (u, v) whose accelerations and multipliers satisfy the equations of
    motion and the acceleration-level constraints exactly (see the module doc; one compiled
    call, saddle_kernel.consistent). Rows ``unchecked`` (massless dofs whose small static
    imbalance the regularising mass may take; their accelerations are the caller's to
    discard) are left out of the check. Without ``static_force`` the state's Fs is None
    (not computed: a state to read, not to step from)."""
    P = sys.pattern()
    mask = np.zeros(sys.ndof, dtype=np.bool_)
    mask[np.asarray(unchecked, dtype=int)] = True
    info, resid, fscale, a, lam, Fs = saddle_kernel.consistent(
        u, v, constraint_gamma(sys, u, v), float(scale), _regularising_mass(sys, P), mask,
        static_force, sys.assembly.kernel_args(P), P['kernel_plan'], P['band'])
    if info != 0:
        raise BeamError(f'singular tangent (LAPACK gbsv info {info})')
    if resid > 1e-5 * fscale:
        raise BeamError(f'inconsistent accelerations{where} at t = {t:.6e} s: residual '
                        f'{resid:.3e} N (a massless dof carries an unbalanced force)')
    return HhtState(t, np.array(u, dtype=float), np.array(v, dtype=float), a, lam,
                    Fs if static_force else None)


def impulse(sys: System, u, v, target):
    """Velocity after an impulsive constraint change: (v + dv, Lam) with the active
    constraints' velocities G (v + dv) = target (nc,) and no impulse elsewhere."""
    ndof = sys.ndof
    _, ab2, ab, P = _mass_kkt(sys, u)
    G = band_to_dense(ab, P)[ndof:, :ndof]
    rhs = np.concatenate([np.zeros(ndof), np.asarray(target, dtype=float) - G @ v])
    x = sys.solve(ab2, P, rhs)
    return v + x[:ndof], x[ndof:]
