"""The beam system's Newton matrix: sparsity pattern, reverse Cuthill-McKee order and
LAPACK band layout (:meth:`Assembly._build_pattern`), assembly of forces and tangent from the
element kernel, springs, attached masses, friction, rotary springs, damping and constraints
into it (:meth:`Assembly.assemble`, one ``np.bincount``), the banded solve and the static
Newton iteration. A mixin of :class:`jumper_sim_node.models.beam.system.System`, whose element
kernel and data it uses; see beam_core's docstring for the formulation."""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from jumper_sim_node.models.beam.parts import BeamError, Friction

_gbsv = scipy.linalg.lapack.dgbsv

# the element kernel's 4 variables (dx, dz, r1, r2) -> its 6 dofs, and its 10 unique
# Hessian entries -> the 36 of the element matrix, with signs
PAIR = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]])
MAP6 = np.array([0, 1, 2, 0, 1, 3])
SG6 = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, 1.0])
I36, J36 = np.divmod(np.arange(36), 6)
K36 = PAIR[MAP6[I36], MAP6[J36]]            # (36,) entry of the 10 unique ones
S36 = SG6[I36] * SG6[J36]                   # (36,) its sign


class Assembly:
    """Pattern, assembly and solves of a :class:`~jumper_sim_node.models.beam.system.System`."""

    # ---------------------------------------------------------------- sparsity & band
    def _build_pattern(self):
        """Sparsity, RCM order and LAPACK band layout of the Newton matrix for the active
        constraints (cached on their identity), with the flat index of every value that
        :meth:`assemble` writes, in the order it writes them."""
        pcs, lcs = self.active_constraints()
        key = (tuple(id(c) for c in pcs), tuple(id(c) for c in lcs), len(self.friction))
        if self._pattern is not None and self._pattern['key'] == key:
            return self._pattern
        if key in self._patterns:
            self._pattern = self._patterns[key]
            return self._pattern
        ndof = self.ndof
        ne = len(self.n1)
        npl = len(pcs) + len(lcs)
        nc = npl + (2 * ne if self.rigid_arcs else 0)
        ntot = ndof + nc
        spec = self.special_nodes()
        sdofs = np.array([3 * i + k for i in spec for k in range(3)], dtype=int)
        ns = len(sdofs)
        sidx = {int(dof): k for k, dof in enumerate(sdofs)}
        rows, cols, off = [], [], {}

        def put(name, r, c):
            off[name] = (sum(x.size for x in rows), sum(x.size for x in rows) + np.size(r))
            rows.append(np.asarray(r, dtype=int).ravel())
            cols.append(np.asarray(c, dtype=int).ravel())

        e6 = self._edofs6
        put('el', e6[I36], e6[J36])                      # (36, ne)
        put('diag', np.arange(ndof), np.arange(ndof))
        blk = self._special_block(pcs, sidx, ns)
        spec_i, spec_j = np.nonzero(blk)
        put('spec', sdofs[spec_i], sdofs[spec_j])
        # point constraints: the 3 dofs of each node they touch
        pc_plan, pr, pcc = [], [], []
        for j, pc in enumerate(pcs):
            nodes = sorted({t[0].node for t in pc.terms})
            dofs = [3 * i + k for i in nodes for k in range(3)]
            terms = [(pt.node, float(pt.d[0]), float(pt.d[1]), int(comp), float(sign),
                      3 * nodes.index(pt.node)) for (pt, comp, sign) in pc.terms]
            pc_plan.append((pc, dofs, terms, [sidx[d] for d in dofs]))
            pr += [ndof + j] * len(dofs)
            pcc += dofs
        pc_dofs = np.array(pcc, dtype=int)
        put('pc_row', pr, pcc)
        put('pc_col', pcc, pr)
        # linear constraints (constant gradients)
        lr, lcd, lco = [], [], []
        for j, lc in enumerate(lcs):
            lr += [j] * len(lc.dofs)
            lcd += [int(x) for x in lc.dofs]
            lco += [float(x) for x in lc.coefs]
        lc_row = np.array(lr, dtype=int)
        lc_dof = np.array(lcd, dtype=int)
        lc_coef = np.array(lco, dtype=float)
        put('lc_row', ndof + len(pcs) + lc_row, lc_dof)
        put('lc_col', lc_dof, ndof + len(pcs) + lc_row)
        if self.rigid_arcs:
            for k, name in enumerate(('S', 'eps')):
                m = np.broadcast_to(ndof + npl + k * ne + np.arange(ne), (6, ne))
                put(name + '_row', m, e6)
                put(name + '_col', e6, m)
        rows = np.concatenate(rows)
        cols = np.concatenate(cols)
        perm, inv, lower, upper, nrow, flat = _band_layout(rows, cols, ntot)
        spring_plan, att_plan, fric_plan = self._piece_plans(sidx)
        self._pattern = dict(key=key, ntot=ntot, nc=nc, npl=npl, perm=perm, inv=inv,
                             lower=lower, upper=upper, nrow=nrow, flat=flat, off=off,
                             nvals=rows.size, sdofs=sdofs, ns=ns, pc_plan=pc_plan,
                             spec_ij=(spec_i, spec_j),
                             pc_dofs=pc_dofs, lc_row=lc_row, lc_dof=lc_dof, lc_coef=lc_coef,
                             pcs=pcs, lcs=lcs, spring_plan=spring_plan, att_plan=att_plan,
                             fric_plan=fric_plan, shape=(nrow, ntot))
        self._patterns[key] = self._pattern
        return self._pattern

    def _special_block(self, pcs, sidx, ns):
        """The entries of the special nodes' block that some piece touches (a spring: its
        two nodes' dofs; an attached mass or a friction point: its node's; a point
        constraint's Hessian: the rotation dof), so that pieces on different nodes do not
        couple them in the band."""
        blk = np.zeros((ns, ns), dtype=bool)
        for sp in self.springs:
            si = [sidx[3 * i + k] for i in (sp.a.node, sp.b.node) for k in range(3)]
            blk[np.ix_(si, si)] = True
        for node in [am.point.node for am in self.attached] + [fr.point.node
                                                                for fr in self.friction]:
            si = [sidx[3 * node + k] for k in range(3)]
            blk[np.ix_(si, si)] = True
        for pc in pcs:
            for t in pc.terms:
                k = sidx[3 * t[0].node + 2]
                blk[k, k] = True
        return blk

    def _piece_plans(self, sidx):
        """What assemble needs of each spring, attached mass and friction point: its dofs
        and their places in the special block (a spring's: flat indices into it)."""
        ns = len(sidx)
        spring_plan = []
        for sp in self.springs:
            ia, ib = sp.a.node, sp.b.node
            dofs = np.array([3 * ia, 3 * ia + 1, 3 * ia + 2, 3 * ib, 3 * ib + 1, 3 * ib + 2])
            si = np.array([sidx[int(x)] for x in dofs])
            flat = (si[:, None] * ns + si[None, :]).ravel()     # the 6 x 6 block in Kx
            spring_plan.append((sp, dofs.tolist(), flat, int(si[2] * (ns + 1)),
                                int(si[5] * (ns + 1))))
        att_plan = []
        for am in self.attached:
            i = am.point.node
            si = [sidx[3 * i + k] for k in range(3)]
            att_plan.append((am, i, float(am.point.d[0]), float(am.point.d[1]),
                             np.ix_(si, si), si))
        fric_plan = [(fr, fr.point.node, [sidx[3 * fr.point.node + k] for k in range(3)])
                     for fr in self.friction]
        return spring_plan, att_plan, fric_plan

    # ---------------------------------------------------------------- assembly
    def assemble(self, u, lam, *, kstat=1.0, vel=None, acc=None, cm=0.0, cv=0.0,
                 scale=1.0, want_k=True, kcol=None, pattern=None):
        """Static part  F(u, lam) = dV/du - f_ext + G^T lam * scale  (times kstat) and, with
        ``vel``/``acc``, the inertia forces (unweighted), with the tangent
        kstat dF/du + inertia tangent (cm = da/du, cv = dv/du). Returns (F_static,
        F_inertia, g, band matrix (LAPACK gbsv layout, see _build_pattern) or None,
        pattern).

        Elements: one vectorised kernel and one bincount each for forces and band. The few
        springs, attached masses and point constraints: scalar code on Python floats into a
        small dense block over the special dofs. ``pattern``: the current
        :meth:`_build_pattern` (saves its check where the caller holds it)."""
        P = self._build_pattern() if pattern is None else pattern
        ndof = self.ndof
        ne = len(self.n1)
        npl = P['npl']
        mu = None
        if self.rigid_arcs:
            mu = (np.zeros((2, ne)) if lam is None
                  else scale * np.asarray(lam[npl:npl + 2 * ne]).reshape(2, ne))
        f4, K10, extra = self._element_kernel(u, want_k, mu)
        F = np.bincount(self._edofs6.ravel(), weights=f4.ravel().take(self._f_idx) * self._f_sg,
                        minlength=ndof)
        F -= self.f_ext
        dynamic = vel is not None
        Fi = self.mass_diag * acc if dynamic else None
        rot_k = self._rotary_and_damping(F, u, vel, want_k)
        ns = P['ns']
        Kx = np.zeros((ns, ns)) if want_k else None     # kstat * static + inertia tangent
        ul = u.tolist()
        self._add_springs(P, u, F, Kx, kstat)
        if P['att_plan']:
            self._add_attached(P, ul, vel, acc, F, Fi, Kx, kstat, cm, cv)
        if dynamic and P['fric_plan']:
            self._add_friction(P, ul, vel, F, Kx, kstat, cv)
        gval, gradcat = self._add_constraints(P, u, ul, lam, scale, F, Kx, kstat, extra)
        if not want_k:
            return F, Fi, gval, None, P
        ab = self._band(P, K10, Kx, gradcat, extra, rot_k, kstat=kstat, cm=cm, cv=cv,
                        scale=scale, kcol=kcol, dynamic=dynamic)
        return F, Fi, gval, ab, P

    def spring_geometry(self, u, sp) -> tuple:
        """A two-point spring at the displacements u (ndof,): its length l, direction
        (nx, nz) and the attachment arms w = R(r) d of its ends, (l, nx, nz, wax, waz, wbx,
        wbz). On Python floats: the springs' scalar code (assembly, energy, rates) costs
        half the instructions it does with small arrays."""
        ia, ib = sp.a.node, sp.b.node
        xa, za, ra = u[3 * ia:3 * ia + 3].tolist()
        xb, zb, rb = u[3 * ib:3 * ib + 3].tolist()
        (Xa, Za), (Xb, Zb) = self._X0l[ia], self._X0l[ib]
        ca, sa = math.cos(ra), math.sin(ra)
        cb, sb = math.cos(rb), math.sin(rb)
        dax, daz = sp.a.d
        dbx, dbz = sp.b.d
        wax, waz = ca * dax - sa * daz, sa * dax + ca * daz
        wbx, wbz = cb * dbx - sb * dbz, sb * dbx + cb * dbz
        dxv = Xb + xb + wbx - Xa - xa - wax
        dzv = Zb + zb + wbz - Za - za - waz
        ln = math.hypot(dxv, dzv)
        return ln, dxv / ln, dzv / ln, wax, waz, wbx, wbz

    def _add_springs(self, P, u, F, Kx, kstat):
        """Two-point springs (scalar): forces into F, kstat x tangent into Kx (or None)."""
        Kf = None if Kx is None else Kx.reshape(-1)          # a view of the block
        outer = np.multiply.outer
        for sp, dofs, flat, sa, sb in P['spring_plan']:
            ln, nx, nz, wax, waz, wbx, wbz = self.spring_geometry(u, sp)
            x = ln - sp.l0
            fo = sp.count * float(sp.force(x))
            # w_perp = (-wz, wx); columns of d dvec / d dofs: -e_x, -e_z, -wpa, e_x, e_z, wpb
            nwpa, nwpb = -nx * waz + nz * wax, -nx * wbz + nz * wbx
            dl = (-nx, -nz, -nwpa, nx, nz, nwpb)
            for k in range(6):
                F[dofs[k]] += fo * dl[k]
            if Kf is not None:
                kk = sp.count * float(sp.stiffness(x))
                mwpa, mwpb = nz * waz + nx * wax, nz * wbz + nx * wbx   # m = (-nz, nx)
                dla = np.array(dl)
                jm = np.array((nz, -nx, -mwpa, -nz, nx, mwpb))
                kl = (kstat * kk) * outer(dla, dla)
                kl += (kstat * fo / ln) * outer(jm, jm)
                Kf[flat] += kl.ravel()
                Kf[sa] += kstat * fo * (nx * wax + nz * waz)     # d2 dvec/dra2 = +wa
                Kf[sb] -= kstat * fo * (nx * wbx + nz * wbz)     # d2 dvec/drb2 = -wb

    def _add_attached(self, P, ul, vel, acc, F, Fi, Kx, kstat, cm, cv):
        """Attached masses (scalar): gravity into F and, with ``vel``, inertia into Fi;
        tangents (kstat x static + inertia) into Kx (or None)."""
        dynamic = vel is not None
        vl = vel.tolist() if dynamic else None
        al_ = acc.tolist() if dynamic else None
        grav = self.gravity
        for am, i, d0, d1, _, si in P['att_plan']:
            c, s = math.cos(ul[3 * i + 2]), math.sin(ul[3 * i + 2])
            wx, wz = c * d0 - s * d1, s * d0 + c * d1
            wpx, wpz = -wz, wx
            m = am.m
            if grav:
                mg = m * grav
                F[3 * i + 1] += mg
                F[3 * i + 2] += mg * wpz
                if Kx is not None:
                    Kx[si[2], si[2]] += kstat * mg * (-wz)
            if dynamic:
                om, al = vl[3 * i + 2], al_[3 * i + 2]
                atx, atz = al_[3 * i], al_[3 * i + 1]
                om2 = om * om
                Fi[3 * i] += m * (atx + al * wpx - om2 * wx)
                Fi[3 * i + 1] += m * (atz + al * wpz - om2 * wz)
                ww = wx * wx + wz * wz
                Fi[3 * i + 2] += m * (wpx * atx + wpz * atz) + (m * ww + am.J) * al
                if Kx is not None:
                    # d f/d u (via w) + cv d f/d v + cm d f/d a
                    kq0 = m * (-al * wx - om2 * wpx) + cv * (-2.0 * m * om * wx) \
                        + cm * m * wpx
                    kq1 = m * (-al * wz - om2 * wpz) + cv * (-2.0 * m * om * wz) \
                        + cm * m * wpz
                    sx_, sz_, sr_ = si
                    cmm = cm * m
                    Kx[sx_, sx_] += cmm
                    Kx[sz_, sz_] += cmm
                    Kx[sx_, sr_] += kq0
                    Kx[sz_, sr_] += kq1
                    Kx[sr_, sx_] += cmm * wpx
                    Kx[sr_, sz_] += cmm * wpz
                    Kx[sr_, sr_] += m * (-wx * atx - wz * atz) + cm * (m * ww + am.J)

    def _friction_force(self, fr: Friction, ul, vl):
        """(force along x, lever wpx, v_x, slope of the regularisation or 0) of one point."""
        i = fr.point.node
        d0, d1 = fr.point.d
        c, s = math.cos(ul[3 * i + 2]), math.sin(ul[3 * i + 2])
        wpx = -(s * d0 + c * d1)                       # d x_point / d rotation
        v = vl[3 * i] + vl[3 * i + 2] * wpx
        r = v / fr.v_slip
        f = fr.mu * fr.normal * max(-1.0, min(1.0, r))
        return f, wpx, v, (fr.mu * fr.normal / fr.v_slip if abs(r) < 1.0 else 0.0)

    def _add_friction(self, P, ul, vel, F, Kx, kstat, cv):
        """Friction forces (resisting: + f, as the viscous C v) into F; their velocity
        tangent kstat cv df/dv into Kx (the rotation's lever is taken as fixed in u: the
        Newton matrix is then approximate there, the residual exact)."""
        vl = vel.tolist()
        for fr, i, si in P['fric_plan']:
            f, wpx, _v, slope = self._friction_force(fr, ul, vl)
            F[3 * i] += f
            F[3 * i + 2] += f * wpx
            if Kx is not None and slope:
                k = kstat * cv * slope
                sx_, sr_ = si[0], si[2]
                Kx[sx_, sx_] += k
                Kx[sx_, sr_] += k * wpx
                Kx[sr_, sx_] += k * wpx
                Kx[sr_, sr_] += k * wpx * wpx

    def friction_power(self, u, v) -> float:
        """Power the friction points dissipate at (u, v) with their current normals (W)."""
        ul, vl = u.tolist(), v.tolist()
        return sum(f * vx for f, _w, vx, _s in
                   (self._friction_force(fr, ul, vl) for fr in self.friction))

    def _add_constraints(self, P, u, ul, lam, scale, F, Kx, kstat, extra):
        """Constraint values g (nc,) and the point constraints' gradients; with ``lam`` their
        forces G^T lam scale into F and the point constraints' Hessians into Kx."""
        ndof, ne, npl = self.ndof, len(self.n1), P['npl']
        npc = len(P['pcs'])
        X0l = self._X0l
        nc = P['nc']
        gval = np.empty(nc)
        grads = []
        lamrep = []
        laml = lam[:npc].tolist() if lam is not None else None
        for j, (pc, dofs, terms, sis) in enumerate(P['pc_plan']):
            grad = [0.0] * len(dofs)
            gv = -pc.value
            lj = laml[j] * scale if lam is not None else 0.0
            for (node, d0, d1, comp, sign, k0) in terms:
                r = ul[3 * node + 2]
                c, s = math.cos(r), math.sin(r)
                wc = (c * d0 - s * d1) if comp == 0 else (s * d0 + c * d1)
                wpc = -(s * d0 + c * d1) if comp == 0 else (c * d0 - s * d1)
                gv += sign * (X0l[node][comp] + ul[3 * node + comp] + wc)
                grad[k0 + comp] += sign
                grad[k0 + 2] += sign * wpc
                if Kx is not None and lj != 0.0:
                    Kx[sis[k0 + 2], sis[k0 + 2]] += kstat * lj * sign * (-wc)
            gval[j] = gv
            grads += grad
            lamrep += [lj] * len(dofs)
        gradcat = np.array(grads)
        if lam is not None and npc:
            F += np.bincount(P['pc_dofs'], weights=np.array(lamrep) * gradcat, minlength=ndof)
        lcs = P['lcs']
        if lcs:
            lc_row, lc_dof, lc_coef = P['lc_row'], P['lc_dof'], P['lc_coef']
            gval[npc:npl] = np.bincount(lc_row, weights=lc_coef * u[lc_dof],
                                        minlength=len(lcs)) - [c.value for c in lcs]
            if lam is not None:
                F += np.bincount(lc_dof, weights=(scale * lc_coef) * lam[npc:npl][lc_row],
                                 minlength=ndof)
        if self.rigid_arcs:
            S, eps, dS4, de4 = extra
            gval[npl:npl + ne] = S
            gval[npl + ne:npl + 2 * ne] = eps
        return gval, gradcat

    def _band(self, P, K10, Kx, gradcat, extra, rot_k, *, kstat, cm, cv, scale, kcol,
              dynamic):
        """The Newton matrix in LAPACK band layout: every value in the pattern's order,
        one bincount."""
        npc, lcs = len(P['pcs']), P['lcs']
        off = P['off']
        vals = np.empty(P['nvals'])
        o0, o1 = off['el']
        if self._k_sg_scaled[0] != kstat:
            self._k_sg_scaled = (kstat, kstat * self._k_sg)
        np.multiply(K10.ravel().take(self._k_idx), self._k_sg_scaled[1], out=vals[o0:o1])
        o0, o1 = off['diag']
        if dynamic:
            np.multiply(self.mass_diag, cm, out=vals[o0:o1])
        else:
            vals[o0:o1] = 0.0
        if rot_k is not None:
            vals[o0:o1] += kstat * (rot_k if not dynamic or self.damp_diag is None
                                    else rot_k + cv * self.damp_diag)
        o0, o1 = off['spec']
        vals[o0:o1] = Kx[P['spec_ij']]
        kc = kstat if kcol is None else kcol
        if npc:
            vals[slice(*off['pc_row'])] = scale * gradcat
            vals[slice(*off['pc_col'])] = (kc * scale) * gradcat
        if lcs:
            vals[slice(*off['lc_row'])] = scale * P['lc_coef']
            vals[slice(*off['lc_col'])] = (kc * scale) * P['lc_coef']
        if self.rigid_arcs:
            _, _, dS4, de4 = extra
            for name, dg in (('S', dS4), ('eps', de4)):
                d6 = (dg[MAP6] * SG6[:, None]).ravel()
                vals[slice(*off[name + '_row'])] = scale * d6
                vals[slice(*off[name + '_col'])] = (kc * scale) * d6
        ab = np.bincount(P['flat'], weights=vals, minlength=P['nrow'] * P['ntot'])
        return ab.reshape(P['ntot'], P['nrow']).T


    def _rotary_and_damping(self, F, u, vel, want_k):
        """Adds the rotary springs' moments and, in dynamic assembly, the viscous forces
        C v to F; returns their diagonal tangent (ndof,) without the damping (None when
        there is neither or ``want_k`` is False)."""
        damp = self.damp_diag is not None and vel is not None
        if not (self.rotary or damp):
            return None
        if damp:
            F += self.damp_diag * vel
        k = np.zeros(self.ndof) if want_k else None
        for rs in self.rotary:
            th = rs.theta0 + rs.sign * float(u[rs.dof])
            F[rs.dof] += rs.sign * rs.moment(th)
            if want_k:
                k[rs.dof] += rs.stiffness(th)
        return k

    def solve(self, ab, P, rhs):
        """Solve the band system (overwrites ``ab``) with LAPACK gbsv directly."""
        _, _, x, info = _gbsv(P['lower'], P['upper'], ab, rhs[P['perm']],
                              overwrite_ab=1, overwrite_b=1)
        if info != 0:
            raise BeamError(f'singular tangent (LAPACK gbsv info {info})')
        return x[P['inv']]

    # ---------------------------------------------------------------- statics
    def solve_static(self, u0, lam0=None, *, tol=1e-11, max_iter=30, scale=None, where=''):
        """Newton on F(u, lam) = 0, g(u) = 0. Returns (u, lam, iterations)."""
        P = self._build_pattern()
        nc = P['nc']
        ndof = self.ndof
        u = np.array(u0, dtype=float)
        lam = np.zeros(nc) if lam0 is None or len(lam0) != nc else np.array(lam0, dtype=float)
        s = self.constraint_scale() if scale is None else scale
        res = math.inf
        for it in range(1, max_iter + 1):
            F, _, g, ab, P = self.assemble(u, lam, scale=s, pattern=P)
            rhs = np.concatenate([F, s * g])
            np.negative(rhs, out=rhs)
            res = float(np.abs(rhs).max())
            dx = self.solve(ab, P, rhs)
            u += dx[:ndof]
            lam += dx[ndof:]
            if float((np.abs(dx[:ndof]) * self._du_w).max()) < tol:
                return u, lam, it
        raise BeamError(f'static Newton did not converge{where} after {max_iter} '
                        f'iterations (residual {res:.3e})')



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
    return perm, inv, lower, upper, nrow, flat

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
