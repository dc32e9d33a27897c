"""The saddle-point systems [[M, G^T], [G, 0]] of a moving beam state as compiled calls
(integrators.jit), for :mod:`jumper_sim_node.models.beam.hht`: :func:`mass_kkt` (the
matrix, with the regularising mass on massless dofs and without) and :func:`consistent`
(the accelerations and multipliers consistent with the equations of motion and the
acceleration-level constraints: hht.consistent_state, asked at every contact event and
mode change). The operations are those of the numpy code they replaced, in its order: the
same bits."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.integrators.jit import kernel
from jumper_sim_node.models.beam import assembly_kernel, band_solve
from jumper_sim_node.models.beam.assembly_kernel import assemble, runtime
from jumper_sim_node.models.beam.band_solve import gbsv
from jumper_sim_node.models.beam.kernels import band_matvec

FILES = tuple(sorted(set(assembly_kernel.FILES) | set(band_solve.FILES) | {__file__}))


@kernel(FILES)
def mass_kkt(u, reg, model, plan_, band):
    """(F(u) at rest, the band of [[M + reg, G^T], [G, 0]] at u, the same without reg):
    the assembly with kstat = 0, cm = 1 at rest; reg (ndof,) on the diagonal (hht's
    regularising mass of the massless dofs). model, band: as newton.hht."""
    f_ext, mass, damp, grav = model
    _, inv, lower, upper, nrow = band
    zero = np.zeros(u.size)
    yes = runtime(True)
    F, _, _, ab = assemble(u, np.zeros(0), runtime(False), zero, zero, yes, yes, 0.0, 1.0, 0.0,
                           1.0, 1.0, f_ext, mass, damp, grav, plan_)
    ab2 = ab.copy()
    d = lower + upper
    for i in range(u.size):
        ab2[inv[i] * nrow + d] += reg[i]
    return F, ab2, ab


@kernel(FILES)
def consistent(u, v, gam, scale, reg, unchecked, want_fs, model, plan_, band):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """The state at (u, v) consistent with the equations of motion and the constraints'
    accelerations (hht.consistent_state): [[M + reg, G^T], [G, 0]] [a; lam] =
    [-(F + Fi); -gam], checked against the unregularised matrix on all rows but
    ``unchecked`` (a mask). Returns (LAPACK's info, the check's residual, the force scale
    max |F + Fi|, a, lam (scaled by 1 / scale), the static force Fs at (u, lam, v, a), or
    without ``want_fs`` size 0: its assembly is a third of the call, and the contact force
    asks only for lam)."""
    f_ext, mass, damp, grav = model
    perm, inv, lower, upper, nrow = band
    ndof = u.size
    no = np.zeros(0)
    _, ab2, ab = mass_kkt(u, reg, model, plan_, band)
    yes, not_ = runtime(True), runtime(False)
    F, Fi, _, _ = assemble(u, no, not_, v, np.zeros(ndof), yes, not_, 1.0, 0.0, 0.0, 1.0,
                           1.0, f_ext, mass, damp, grav, plan_)
    n = perm.size
    rhs = np.empty(n)
    fscale = 0.0
    for i in range(ndof):
        f = F[i] + Fi[i]
        rhs[i] = -f
        fscale = max(fscale, abs(f))
    for j in range(n - ndof):
        rhs[ndof + j] = -gam[j]
    b = rhs[perm]
    info = gbsv(lower, upper, nrow, ab2, b)
    x = b[inv]
    y = band_matvec(ab, lower, upper, perm, x)
    resid = 0.0
    for i in range(n):
        if not (i < ndof and unchecked[i]):
            resid = max(resid, abs(y[i] - rhs[i]))
    a = x[:ndof].copy()
    lam = x[ndof:] / scale
    if not want_fs:
        return info, resid, max(fscale, 1e-30), a, lam, no
    Fs, _, _, _ = assemble(u, lam, yes, v, a, yes, not_, 1.0, 0.0, 0.0, scale, 1.0,
                           f_ext, mass, damp, grav, plan_)
    return info, resid, max(fscale, 1e-30), a, lam, Fs
