"""The beam system's Newton matrix (composed into
:class:`jumper_sim_node.models.beam.system.System`): sparsity pattern, reverse Cuthill-McKee
order and LAPACK band layout (:meth:`Assembly.pattern`, with the plans of the pieces:
:mod:`jumper_sim_node.models.beam.pieces`), the assembly of forces and tangent as one
compiled call on them (:meth:`Assembly.assemble`:
:mod:`jumper_sim_node.models.beam.assembly_kernel`), the banded solve
(:mod:`jumper_sim_node.models.beam.band_solve`) and the static Newton iteration
(:mod:`jumper_sim_node.models.beam.newton`); see :mod:`jumper_sim_node.models.beam.system`
for the formulation."""
from __future__ import annotations

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from jumper_sim_node.models.beam import assembly_kernel, band_solve, newton, pieces
from jumper_sim_node.models.beam.corotational import I36, J36
from jumper_sim_node.models.beam.parts import BeamError

_NONE = np.zeros(0)


class Assembly:
    """Pattern, assembly and solves of the System ``sys`` (its data, elements and pieces)."""

    def __init__(self, sys):
        self.sys = sys
        self._pattern = None
        self._patterns = {}            # active-constraint key -> pattern (contact / flight)

    # ---------------------------------------------------------------- sparsity & band
    def pattern(self):
        """Sparsity, RCM order and LAPACK band layout of the Newton matrix for the active
        constraints (cached on their identity), with the flat index of every value that
        :meth:`assemble` writes, in the order it writes them."""
        key = self._key()
        P = self._pattern
        if P is not None and P['key'] == key:
            return P
        P = self._patterns.get(key)
        if P is None:
            P = self._patterns[key] = self._build(key)
        self._pattern = P
        return P

    def _key(self) -> tuple:
        """Which of the structure's constraints are active: their lists, as they are, and
        the flags (asked at every assembly, so without building the lists)."""
        sys = self.sys
        return (id(sys.pconstraints), len(sys.pconstraints), id(sys.lconstraints),
                len(sys.lconstraints), tuple([c.active for c in sys.pconstraints]),
                tuple([c.active for c in sys.lconstraints]), len(sys.friction))

    def _build(self, key) -> dict:
        """The pattern of :meth:`pattern` for the constraints active now."""
        sys = self.sys
        pcs, lcs = sys.active_constraints()
        ndof, ne = sys.ndof, len(sys.n1)
        npl = len(pcs) + len(lcs)
        nc = npl + (2 * ne if sys.rigid_arcs else 0)
        ntot = ndof + nc
        sdofs = np.array([3 * i + k for i in sys.special_nodes() for k in range(3)],
                         dtype=int)
        ns = len(sdofs)
        sidx = {int(dof): k for k, dof in enumerate(sdofs)}
        ent = _Entries()
        e6 = sys.elements.edofs6
        ent.put('el', e6[I36], e6[J36])                      # (36, ne)
        ent.put('diag', np.arange(ndof), np.arange(ndof))
        spec_i, spec_j = np.nonzero(pieces.special_block(sys, pcs, sidx, ns))
        ent.put('spec', sdofs[spec_i], sdofs[spec_j])
        pc_plan, pr, pcc = pieces.point_constraint_plan(pcs, ndof, sidx)
        ent.put('pc_row', pr, pcc)
        ent.put('pc_col', pcc, pr)
        lc_row, lc_dof, lc_coef = pieces.linear_constraint_arrays(lcs)
        ent.put('lc_row', ndof + len(pcs) + lc_row, lc_dof)
        ent.put('lc_col', lc_dof, ndof + len(pcs) + lc_row)
        if sys.rigid_arcs:
            for k, name in enumerate(('S', 'eps')):
                m = np.broadcast_to(ndof + npl + k * ne + np.arange(ne), (6, ne))
                ent.put(name + '_row', m, e6)
                ent.put(name + '_col', e6, m)
        rows, cols = np.concatenate(ent.rows), np.concatenate(ent.cols)
        perm, inv, lower, upper, nrow, flat = _band_layout(rows, cols, ntot)
        spring_plan, att_plan, fric_plan = pieces.piece_plans(sys, sidx)
        springs = pieces.spring_arrays(sys, spring_plan)
        P = dict(key=key, ntot=ntot, nc=nc, npl=npl, perm=perm, inv=inv, lower=lower,
                 upper=upper, nrow=nrow, flat=flat, off=ent.off, nvals=rows.size,
                 sdofs=sdofs, ns=ns, pc_plan=pc_plan, spec_ij=(spec_i, spec_j),
                 pc_dofs=np.array(pcc, dtype=np.int64), lc_row=lc_row, lc_dof=lc_dof,
                 lc_coef=lc_coef, pcs=pcs, lcs=lcs, spring_plan=spring_plan,
                 att_plan=att_plan, fric_plan=fric_plan, shape=(nrow, ntot),
                 spring_pass=pieces.spring_pass(springs), **springs,
                 **pieces.rotary_arrays(sys), **pieces.point_constraint_arrays(pc_plan),
                 pc_values=np.zeros(len(pcs)), lc_values=np.zeros(len(lcs)),
                 fric_normal=np.zeros(len(sys.friction)))
        P['kernel_plan'] = assembly_kernel.plan(P, sys.elements, sys.X0, sys.rigid_arcs)
        P['band'] = (perm, inv, int(lower), int(upper), int(nrow))
        return P

    # ---------------------------------------------------------------- assembly
    def assemble(self, u, lam, *, kstat=1.0, vel=None, acc=None, cm=0.0, cv=0.0,  # noqa: PLR0913  (options by keyword, each with its default)
                 scale=1.0, want_k=True, kcol=None, pattern=None):
        """Static part  F(u, lam) = dV/du - f_ext + G^T lam * scale  (times kstat) and, with
        ``vel``/``acc``, the inertia forces (unweighted), with the tangent
        kstat dF/du + inertia tangent (cm = da/du, cv = dv/du). Returns (F_static,
        F_inertia, g, band matrix (LAPACK gbsv layout, see pattern) or None,
        pattern).

        One compiled call (assembly_kernel.assemble) on the pattern's arrays, after the
        few values the parts hold and the caller may change between calls (the springs'
        law states, the friction normals, the constraints' values). ``pattern``: the
        current :meth:`pattern` (saves its check where the caller holds it)."""
        P = self.pattern() if pattern is None else pattern
        dynamic = vel is not None
        F, Fi, g, ab = assembly_kernel.assemble(
            u, _NONE if lam is None else lam, lam is not None,
            vel if dynamic else _NONE, acc if dynamic else _NONE, dynamic, want_k,
            float(kstat), float(cm), float(cv), float(scale),
            float(kstat if kcol is None else kcol), *self.kernel_args(P), P['kernel_plan'])
        if not want_k:
            return F, Fi if dynamic else None, g, None, P
        return F, Fi if dynamic else None, g, ab.reshape(P['ntot'], P['nrow']).T, P

    def kernel_args(self, P) -> tuple:
        """(f_ext, mass diagonal, damping diagonal (size 0 without), gravity) of the
        compiled assembly, after the values the parts hold and the caller may change
        between calls are copied into P's arrays: the springs' law states, the friction
        normals, the constraints' values."""
        sys = self.sys
        kind, xi = P['spring_kind'], P['spring_xi']
        for s, sp in enumerate(P['spring_list']):
            kind[s], xi[s] = sp.state()
        for k, fr in enumerate(sys.friction):
            P['fric_normal'][k] = fr.normal
        for values, cs in ((P['pc_values'], P['pcs']), (P['lc_values'], P['lcs'])):
            for j, c in enumerate(cs):
                values[j] = c.value
        damp = sys.damp_diag
        return sys.f_ext, sys.mass_diag, _NONE if damp is None else damp, float(sys.gravity)

    def solve(self, ab, P, rhs):
        """Solve the band system (overwrites ``ab``) with LAPACK gbsv directly."""
        return self.solve_band(ab, P, rhs[P['perm']])[P['inv']]

    def solve_band(self, ab, P, rhs_band):
        """:meth:`solve` in the band's order: rhs_band = rhs[perm] (overwritten), the
        solution x[perm] (LAPACK dgbsv: band_solve.gbsv, as the compiled HHT iteration)."""
        info = band_solve.gbsv(P['lower'], P['upper'], P['nrow'], ab.T.reshape(-1),
                               rhs_band)
        if info != 0:
            raise BeamError(f'singular tangent (LAPACK gbsv info {info})')
        return rhs_band

    # ---------------------------------------------------------------- statics
    def solve_static(self, u0, lam0=None, *, tol=1e-11, max_iter=30, scale=None, where=''):
        """Newton on F(u, lam) = 0, g(u) = 0 (one compiled call: newton.static). Returns
        (u, lam, iterations)."""
        P = self.pattern()
        nc = P['nc']
        u = np.array(u0, dtype=float)
        lam = np.zeros(nc) if lam0 is None or len(lam0) != nc else np.array(lam0, dtype=float)
        s = self.sys.constraint_scale() if scale is None else scale
        outcome, its, info, res = newton.static(
            u, lam, float(s), self.sys.du_weights, float(tol), int(max_iter),
            self.kernel_args(P), P['kernel_plan'], P['band'])
        if outcome == newton.SINGULAR:
            raise BeamError(f'singular tangent (LAPACK gbsv info {info})')
        if outcome != newton.CONVERGED:
            raise BeamError(f'static Newton did not converge{where} after {max_iter} '
                            f'iterations (residual {res:.3e})')
        return u, lam, its


class _Entries:
    """The Newton matrix's (row, col) entries in the order :meth:`Assembly.assemble` writes
    their values, with each piece's (start, end) in that order."""

    def __init__(self):
        self.rows, self.cols, self.off, self.n = [], [], {}, 0

    def put(self, name, r, c):
        r = np.asarray(r, dtype=int).ravel()
        self.off[name] = (self.n, self.n + r.size)
        self.n += r.size
        self.rows.append(r)
        self.cols.append(np.asarray(c, dtype=int).ravel())


def _band_layout(rows, cols, ntot):
    """Reverse Cuthill-McKee order of the symmetric pattern (rows, cols) and its LAPACK
    gbsv band layout: (perm, inv, lower, upper, nrow, flat index of every entry)."""
    mat = scipy.sparse.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(ntot, ntot))
    mat = (mat + mat.T).tocsr()
    perm = reverse_cuthill_mckee(mat, symmetric_mode=True)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(ntot)
    pr_, pc_ = inv[rows], inv[cols]
    lower = int(np.max(pr_ - pc_))
    upper = int(np.max(pc_ - pr_))
    nrow = 2 * lower + upper + 1       # LAPACK gbsv layout: lower extra rows for fill-in
    # A[i, j] at ab[lower + upper + i - j, j]; ab Fortran-ordered (column j contiguous)
    flat = pc_ * nrow + (lower + upper + pr_ - pc_)
    return perm, inv, lower, upper, nrow, flat.astype(np.int64)

def band_to_dense(ab, P):
    """Dense matrix (original ordering) of a band matrix built by :meth:`System.assemble`."""
    n = P['ntot']
    lo, up = P['lower'], P['upper']
    Ap = np.zeros((n, n))
    for k in range(-up, lo + 1):          # diagonal offsets i - j = k
        j = np.arange(max(0, -k), min(n, n - k))
        Ap[j + k, j] = ab[lo + up + k, j]
    A = np.empty_like(Ap)
    A[np.ix_(P['perm'], P['perm'])] = Ap
    return A
