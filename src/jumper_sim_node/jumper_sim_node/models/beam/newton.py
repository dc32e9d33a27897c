"""The beam system's Newton iterations, each one compiled call (integrators.jit):

* :func:`hht`: HHT-alpha's step (the iterate's (a, v) by kernels.hht_predict, the
  assembly by assembly_kernel.assemble, the residual in the band's order by
  kernels.hht_residual, LAPACK's banded solve band_solve.gbsv, the update by
  kernels.newton_update) until :func:`converged`;
  :func:`jumper_sim_node.models.beam.hht.hht_step` sets the step up and builds its state;
* :func:`static`: static equilibrium F(u, lam) = 0, g(u) = 0
  (Assembly.solve_static).

The operations are those the Python loops did, in their order: the same bits."""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.integrators.jit import compile_source, kernel
from jumper_sim_node.models.beam import assembly_kernel, band_solve
from jumper_sim_node.models.beam.assembly_kernel import assemble, inertia, runtime
from jumper_sim_node.models.beam.band_solve import gbsv
from jumper_sim_node.models.beam.kernels import hht_predict, hht_residual, newton_update

#: the outcomes of :func:`hht` and :func:`static`
CONVERGED, NOT_FINITE, NO_CONVERGENCE, SINGULAR = 0, 1, 2, 3


def converged(e, prev, tol):
    """Stop of the HHT Newton iterations on the size e of the last correction (relative to
    the leaf length for displacements, rad for rotations; prev: the one before): e < tol, or,
    converging quadratically (e < prev / 10), the next correction e^3 / prev^2 estimated
    < tol (the iterate's error is that next correction). Saves the confirming iteration.
    Checked on every model (simplified, distributed, full, circular, alpha = 0): the true
    remaining error of an iterate accepted this way is <= 0.3 tol. Not used for statics,
    whose first corrections (large rotations, stiff axial terms) converge erratically."""
    return e < tol or (prev < math.inf and e < 0.1 * prev and e * e * e < tol * prev * prev)


FILES = tuple(sorted(set(assembly_kernel.FILES) | set(band_solve.FILES)
                     | set(compile_source(converged)) | {__file__}))


@kernel(FILES)
def hht(st, h, alpha, guess, w, tol, max_iter, scale, model, plan_, band):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """One HHT-alpha step (hht.hht_step) of size h from the state st = (u, v, a, lam, Fs)
    by Newton on M a + k1 F(u, lam) + alpha Fs_n = 0, g(u) = 0 (k1 = 1 - alpha) from
    u_n + h v_n + h^2 a_n / 2, lam = lam_n, with ``guess`` = (dofs, u1, u2, h1, h2) on the
    dofs given (none: size 0) the quadratic through their values u_n, u1 one step (h1) and
    u2 two steps (h1 + h2) before, extrapolated by h. model: (f_ext, mass, damp, gravity) as
    Assembly.kernel_args gives them; band: (perm, inv, lower, upper, nrow). Returns
    (outcome, iterations, LAPACK's info, u, v, a, lam, Fs) at the step's end."""
    u0, v0, a0, lam0, Fs0 = st
    f_ext, mass, damp, grav = model
    perm, inv, lower, upper, nrow = band
    beta = 0.25 * (1.0 + alpha) ** 2
    gamma = 0.5 + alpha
    cm = 1.0 / (beta * h * h)
    cv = gamma / (beta * h)
    gh = gamma * h
    # the numpy expressions of the Python step, element by element
    cb, cvb, cu = h * h * (0.5 - beta), h * (1.0 - gamma), 0.5 * h * h
    n = u0.size
    base, vbase, u = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        hv = u0[i] + h * v0[i]
        base[i] = hv + cb * a0[i]
        vbase[i] = v0[i] + cvb * a0[i]
        u[i] = hv + cu * a0[i]
    dofs, u1, u2, h1, h2 = guess
    if dofs.size:                   # Lagrange's weights of the three values at t_n + h
        l0 = (h + h1) * (h + h1 + h2) / (h1 * (h1 + h2))
        l1 = -h * (h + h1 + h2) / (h1 * h2)
        l2 = h * (h + h1) / ((h1 + h2) * h2)
        for k in range(dofs.size):
            i = dofs[k]
            u[i] = l0 * u0[i] + l1 * u1[k] + l2 * u2[k]
    lam = lam0.copy()
    k1 = 1.0 - alpha
    aFs = alpha * Fs0
    prev = math.inf
    outcome, its = NO_CONVERGENCE, max_iter
    yes = runtime(True)
    for it in range(1, max_iter + 1):
        a, v = hht_predict(u, base, cm, vbase, gh)
        Fs, Fi, g, ab = assemble(u, lam, yes, v, a, yes, yes, k1, cm, cv, scale, k1,
                                 f_ext, mass, damp, grav, plan_)
        x = hht_residual(Fi, Fs, aFs, k1, g, scale, perm)
        info = gbsv(lower, upper, nrow, ab, x)
        if info != 0:
            return SINGULAR, it, info, u, v, a, lam, Fs
        e = newton_update(u, lam, x, inv, w)
        if not math.isfinite(e):                     # a NaN or inf anywhere
            return NOT_FINITE, it, 0, u, v, a, lam, Fs
        if converged(e, prev, tol):
            outcome, its = CONVERGED, it
            break
        prev = e
    a, v = hht_predict(u, base, cm, vbase, gh)
    Fs_new = -(inertia(u, v, a, mass, plan_[3]) + aFs) / k1
    return outcome, its, 0, u, v, a, lam, Fs_new


@kernel(FILES)
def static(u, lam, scale, w, tol, max_iter, model, plan_, band):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """Newton on F(u, lam) = 0, scale g(u) = 0 from (u, lam), both updated in place,
    until the displacements' correction max |du| w < tol. model, band: as :func:`hht`.
    A correction that is not finite leaves (u, lam) as they are and does not converge.
    Returns (outcome, iterations, LAPACK's info, the last residual max |[F; scale g]|)."""
    f_ext, mass, damp, grav = model
    perm, inv, lower, upper, nrow = band
    ndof = u.size
    no = np.zeros(0)
    yes, not_ = runtime(True), runtime(False)
    res = math.inf
    for it in range(1, max_iter + 1):
        F, _, g, ab = assemble(u, lam, yes, no, no, not_, yes, 1.0, 0.0, 0.0, scale, 1.0,
                               f_ext, mass, damp, grav, plan_)
        x = np.empty(perm.size)              # -[F; scale g] in the band's order
        res = 0.0
        for k in range(perm.size):
            i = perm[k]
            x[k] = -F[i] if i < ndof else -(scale * g[i - ndof])
            res = max(res, abs(x[k]))
        info = gbsv(lower, upper, nrow, ab, x)
        if info != 0:
            return SINGULAR, it, info, res
        if newton_update(u, lam, x, inv, w) < tol:    # (nan, not finite: not converged)
            return CONVERGED, it, 0, res
    return NO_CONVERGENCE, max_iter, 0, res
