"""Planar geometrically nonlinear beam core: corotational elements, rigid attachments,
constraints with Lagrange multipliers, a banded Newton solver, statics and HHT-alpha.

Pure numerics (no rclpy, no description): :mod:`jumper_sim_node.beam` builds the jumper on it.

Unknowns. Each node has (x, z, r): displacement from its reference position and the rotation
of its cross-section (counter-clockwise, rad). Multipliers lambda enforce constraints
g(u) = 0; the generalized constraint force on the structure is ``-G^T lambda``.

Element (initially straight, length L, 2 nodes). Corotational frame along the chord (length
l, rigid rotation rho = beta - beta0). Local rotations rb_i = r_i - rho. Three strain
measures:

    Delta = rb_2 - rb_1 = r_2 - r_1            (turning angle of the element)
    S     = rb_1 + rb_2                        (antisymmetric bending mode)
    eps   = l * g(Delta) / L - 1,   g(D) = (D/2) / sin(D/2)

``l g(Delta)`` is the arc length of the circular arc with chord l and turning Delta, so a
state of constant curvature is represented EXACTLY (nodes on the circle, any element size);
the strain energy is the linear Euler-Bernoulli one in these measures:

    U = EA L eps^2 / 2 + EI Delta^2 / (2 L) + 3 EI S^2 / (2 L)

(with eps from the chord alone this is the classical corotational Euler-Bernoulli beam;
the two agree to O(Delta^2)). Forces and the consistent tangent are the exact first and
second derivatives of U, vectorised over elements.

Rigid attachments. A point P = (node, d) moves with the node: p = X + u + R(r) d. Masses
attached at such points (tape links, their rotary inertia) give a configuration-dependent
mass matrix; their inertia forces and tangent are exact.

Linear algebra. The pattern (elements, attachments, constraints) is reordered once by
reverse Cuthill-McKee and every Newton system is solved with ``scipy.linalg.solve_banded``;
assembly is ``np.bincount`` into the band storage (no Python loop over elements or dofs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.linalg
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee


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
    """Two-point spring of ``count`` identical members, force(x) in tension, x = l - l0."""

    a: Point
    b: Point
    l0: float
    force: Callable
    stiffness: Callable
    energy: Callable
    count: float = 1.0
    label: str = ''


def _rot(r):
    c, s = math.cos(r), math.sin(r)
    return c, s


@dataclass
class System:
    """The assembled structure."""

    X0: np.ndarray                 # (n, 2) reference node positions
    n1: np.ndarray                 # element first nodes
    n2: np.ndarray                 # element second nodes
    EA: np.ndarray
    EI: np.ndarray
    node_mass: np.ndarray          # (n,) translational lumped mass
    node_inertia: np.ndarray       # (n,) rotary lumped inertia
    f_ext: np.ndarray              # (3n,) constant generalized loads (moments, weights)
    attached: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    pconstraints: list = field(default_factory=list)
    lconstraints: list = field(default_factory=list)
    gravity: float = 0.0
    rigid_arcs: bool = False       # constrain S = 0 and eps = 0 in every element

    def __post_init__(self):
        self.X0 = np.asarray(self.X0, dtype=float)
        self.n = len(self.X0)
        self.ndof = 3 * self.n
        d = self.X0[self.n2] - self.X0[self.n1]
        self.L = np.hypot(d[:, 0], d[:, 1])
        self.beta0 = np.arctan2(d[:, 1], d[:, 0])
        self.c0, self.s0 = np.cos(self.beta0), np.sin(self.beta0)
        self.mass_diag = np.zeros(self.ndof)
        self.mass_diag[0::3] = self.node_mass
        self.mass_diag[1::3] = self.node_mass
        self.mass_diag[2::3] = self.node_inertia
        # element dof map (ne, 6)
        self.edofs = np.column_stack([3 * self.n1, 3 * self.n1 + 1, 3 * self.n1 + 2,
                                      3 * self.n2, 3 * self.n2 + 1, 3 * self.n2 + 2])
        self._pattern = None

    # ---------------------------------------------------------------- special nodes
    def special_nodes(self):
        nodes = set()
        for am in self.attached:
            nodes.add(am.point.node)
        for sp in self.springs:
            nodes.update((sp.a.node, sp.b.node))
        for pc in self.pconstraints:
            nodes.update(t[0].node for t in pc.terms)
        return sorted(nodes)

    def active_constraints(self):
        return ([c for c in self.pconstraints if c.active],
                [c for c in self.lconstraints if c.active])

    # ---------------------------------------------------------------- points
    def point_state(self, u, p: Point):
        """(position, w, w_perp) of a point: p = X + u + w, w = R(r) d, w_perp = dw/dr."""
        i = p.node
        c, s = _rot(u[3 * i + 2])
        w = np.array([c * p.d[0] - s * p.d[1], s * p.d[0] + c * p.d[1]])
        wp = np.array([-w[1], w[0]])
        pos = self.X0[i] + u[3 * i:3 * i + 2] + w
        return pos, w, wp

    def point_kinematics(self, u, v, a, p: Point):
        """(position, velocity, acceleration) of an attached point."""
        i = p.node
        pos, w, wp = self.point_state(u, p)
        om, al = v[3 * i + 2], a[3 * i + 2]
        vel = v[3 * i:3 * i + 2] + om * wp
        acc = a[3 * i:3 * i + 2] + al * wp - om * om * w
        return pos, vel, acc

    # ---------------------------------------------------------------- elements
    def element_strains(self, u):
        x = self.X0[:, 0] + u[0::3]
        z = self.X0[:, 1] + u[1::3]
        r = u[2::3]
        dx = x[self.n2] - x[self.n1]
        dz = z[self.n2] - z[self.n1]
        l = np.hypot(dx, dz)
        c, s = dx / l, dz / l
        r1, r2 = r[self.n1], r[self.n2]
        # rigid rotation of the chord, taken on the branch nearest the mean node rotation
        rm = 0.5 * (r1 + r2)
        cb, sb = np.cos(self.beta0 + rm), np.sin(self.beta0 + rm)
        rho = rm + np.arctan2(s * cb - c * sb, c * cb + s * sb)
        D = r2 - r1
        S = r1 + r2 - 2.0 * rho
        g, g1, g2 = _arc_factor(D)
        eps = l * g / self.L - 1.0
        return l, c, s, D, S, g, g1, g2, eps

    def strain_energy(self, u):
        l, c, s, D, S, g, g1, g2, eps = self.element_strains(u)
        return float(np.sum(0.5 * self.EA * self.L * eps * eps + 0.5 * self.EI * D * D / self.L
                            + 1.5 * self.EI * S * S / self.L))

    def element_force_tangent(self, u, want_k=True, mu=None):
        """Element internal forces (ne, 6) and tangents (ne, 6, 6). With ``mu`` (scaled
        multipliers of the rigid-arc constraints S = 0, eps = 0, shape (2, ne)) their forces
        and Hessians are included and (f, K, gS, geps, dS, de) is returned."""
        l, c, s, D, S, g, g1, g2, eps = self.element_strains(u)
        ne = len(l)
        L, EA, EI = self.L, self.EA, self.EI
        z = np.zeros(ne)
        o = np.ones(ne)
        dl = np.stack([-c, -s, z, c, s, z], axis=1)
        db = np.stack([s / l, -c / l, z, -s / l, c / l, z], axis=1)
        dD = np.stack([z, z, -o, z, z, o], axis=1)
        dS = np.stack([z, z, o, z, z, o], axis=1) - 2.0 * db
        de = (g[:, None] * dl + (l * g1)[:, None] * dD) / L[:, None]
        N = EA * eps                         # axial force
        kD = EI / L
        kS = 3.0 * EI / L
        f = (L * N)[:, None] * de + (kD * D)[:, None] * dD + (kS * S)[:, None] * dS
        Ne = L * N                            # coefficient of d2 eps
        Sc = kS * S                           # coefficient of d2 S = -2 d2 beta
        if mu is not None:
            f = f + mu[0][:, None] * dS + mu[1][:, None] * de
            Ne = Ne + mu[1]
            Sc = Sc + mu[0]
        if not want_k:
            if mu is not None:
                return f, None, S, eps, dS, de
            return f, None
        # K = V^T C V + translational geometric block, V = [d eps, d Delta, d S, d l]:
        #   EA L de de + EI/L dD dD + 3EI/L dS dS            (material)
        #   + Ne (g d2l + g1 (dl dD + dD dl) + l g2 dD dD)/L   (Ne d2 eps)
        #   - 2 Sc d2beta                                     (Sc d2 S)
        V = np.empty((ne, 4, 6))
        V[:, 0] = de
        V[:, 1] = dD
        V[:, 2] = dS
        V[:, 3] = dl
        C = np.zeros((ne, 4, 4))
        C[:, 0, 0] = EA * L
        C[:, 1, 1] = kD + Ne * l * g2 / L
        C[:, 2, 2] = kS
        C[:, 1, 3] = C[:, 3, 1] = Ne * g1 / L
        K = np.matmul(V.transpose(0, 2, 1), np.matmul(C, V))
        # d2 l = [[A,-A],[-A,A]] with A = zz^T / l, d2 beta = [[H,-H],[-H,H]]
        ca = Ne * g / (L * l)
        ch = -2.0 * Sc / (l * l)
        cs2 = c * s
        T = np.empty((ne, 2, 2))
        T[:, 0, 0] = ca * s * s + ch * 2.0 * cs2
        T[:, 0, 1] = T[:, 1, 0] = -ca * cs2 - ch * (c * c - s * s)
        T[:, 1, 1] = ca * c * c - ch * 2.0 * cs2
        K[:, 0:2, 0:2] += T
        K[:, 3:5, 3:5] += T
        K[:, 0:2, 3:5] -= T
        K[:, 3:5, 0:2] -= T
        if mu is not None:
            return f, K, S, eps, dS, de
        return f, K

    # ---------------------------------------------------------------- energies
    def potential_energy(self, u):
        """Strain + springs + constant loads + gravity of attached masses, J."""
        v = self.strain_energy(u) - float(self.f_ext @ u)
        for sp in self.springs:
            pa, _, _ = self.point_state(u, sp.a)
            pb, _, _ = self.point_state(u, sp.b)
            v += sp.count * float(sp.energy(float(np.hypot(*(pb - pa))) - sp.l0))
        for am in self.attached:
            pos, _, _ = self.point_state(u, am.point)
            v += am.m * self.gravity * pos[1]
        return v

    def kinetic_energy(self, u, vel):
        t = 0.5 * float(np.sum(self.mass_diag * vel * vel))
        for am in self.attached:
            _, pv, _ = self.point_kinematics(u, vel, vel * 0.0, am.point)
            om = vel[3 * am.point.node + 2]
            t += 0.5 * am.m * float(pv @ pv) + 0.5 * am.J * om * om
        return t

    # ---------------------------------------------------------------- sparsity & band
    def _build_pattern(self):
        pcs, lcs = self.active_constraints()
        key = (tuple(id(c) for c in pcs), tuple(id(c) for c in lcs))
        if self._pattern is not None and self._pattern['key'] == key:
            return self._pattern
        ndof = self.ndof
        nc = len(pcs) + len(lcs)
        ntot = ndof + nc
        spec = self.special_nodes()
        sdofs = np.array([3 * i + k for i in spec for k in range(3)], dtype=int)
        rows, cols = [], []
        # elements
        rows.append(np.repeat(self.edofs, 6, axis=1).ravel())
        cols.append(np.tile(self.edofs, (1, 6)).ravel())
        n_el = rows[-1].size
        # diagonal
        diag = np.arange(ndof)
        rows.append(diag)
        cols.append(diag)
        # dense special block
        rows.append(np.repeat(sdofs, len(sdofs)))
        cols.append(np.tile(sdofs, len(sdofs)))
        # constraints: point constraints touch the 3 dofs of their nodes
        pc_dofs = []
        for j, pc in enumerate(pcs):
            nodes = sorted({t[0].node for t in pc.terms})
            dofs = np.array([3 * i + k for i in nodes for k in range(3)], dtype=int)
            pc_dofs.append((nodes, dofs))
            m = ndof + j
            rows.append(np.full(len(dofs), m))
            cols.append(dofs)
            rows.append(dofs)
            cols.append(np.full(len(dofs), m))
        lc_pos = []
        for j, lc in enumerate(lcs):
            m = ndof + len(pcs) + j
            dofs = np.asarray(lc.dofs, dtype=int)
            rows.append(np.full(len(dofs), m))
            cols.append(dofs)
            rows.append(dofs)
            cols.append(np.full(len(dofs), m))
            lc_pos.append(dofs)
        ne = len(self.n1)
        if self.rigid_arcs:
            base = ndof + len(pcs) + len(lcs)
            for k in range(2):
                m = np.repeat(base + k * ne + np.arange(ne), 6)
                rows += [m, self.edofs.ravel()]
                cols += [self.edofs.ravel(), m]
            nc += 2 * ne
            ntot += 2 * ne
        rows = np.concatenate(rows)
        cols = np.concatenate(cols)
        mat = scipy.sparse.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(ntot, ntot))
        mat = (mat + mat.T).tocsr()
        perm = reverse_cuthill_mckee(mat, symmetric_mode=True)
        inv = np.empty_like(perm)
        inv[perm] = np.arange(ntot)
        pr, pc_ = inv[rows], inv[cols]
        lower = int(np.max(pr - pc_))
        upper = int(np.max(pc_ - pr))
        flat = (upper + pr - pc_) * ntot + pc_
        self._pattern = dict(key=key, ntot=ntot, nc=nc, perm=perm, inv=inv, lower=lower,
                             upper=upper, flat=flat, n_el=n_el, sdofs=sdofs,
                             pc_dofs=pc_dofs, lc_dofs=lc_pos, pcs=pcs, lcs=lcs,
                             shape=(lower + upper + 1, ntot))
        return self._pattern

    # ---------------------------------------------------------------- assembly
    def assemble(self, u, lam, *, kstat=1.0, vel=None, acc=None, cm=0.0, cv=0.0,
                 scale=1.0, want_k=True, kcol=None):
        """Static part  F(u, lam) = dV/du - f_ext + G^T lam * scale  (times kstat) and, with
        ``vel``/``acc``, the inertia forces (unweighted), with the tangent
        kstat dF/du + inertia tangent (cm = da/du, cv = dv/du). Returns (F_static,
        F_inertia, g, band matrix or None, pattern)."""
        P = self._build_pattern()
        pcs, lcs = P['pcs'], P['lcs']
        ndof = self.ndof
        ne = len(self.n1)
        npl = len(pcs) + len(lcs)
        if self.rigid_arcs:
            mu = (np.zeros((2, ne)) if lam is None
                  else scale * np.asarray(lam[npl:npl + 2 * ne]).reshape(2, ne))
            fe, Ke, gS, geps, dS, de = self.element_force_tangent(u, want_k, mu=mu)
        else:
            fe, Ke = self.element_force_tangent(u, want_k)
        F = np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=ndof)
        F -= self.f_ext
        ns = len(P['sdofs'])
        sidx = {int(dof): k for k, dof in enumerate(P['sdofs'])}
        Ks = np.zeros((ns, ns))          # static tangent on special dofs
        Ki = np.zeros((ns, ns))          # inertia tangent on special dofs
        Fi = None
        dynamic = vel is not None
        if dynamic:
            Fi = self.mass_diag * acc
        # springs
        for sp in self.springs:
            pa, wa, wpa = self.point_state(u, sp.a)
            pb, wb, wpb = self.point_state(u, sp.b)
            dvec = pb - pa
            ln = float(np.hypot(*dvec))
            nvec = dvec / ln
            x = ln - sp.l0
            fo = sp.count * float(sp.force(x))
            kk = sp.count * float(sp.stiffness(x))
            # Jacobian of dvec w.r.t. the (up to 6) node dofs
            ia, ib = sp.a.node, sp.b.node
            dofs = [3 * ia, 3 * ia + 1, 3 * ia + 2, 3 * ib, 3 * ib + 1, 3 * ib + 2]
            J = np.zeros((2, 6))
            J[:, 0:2] = -np.eye(2)
            J[:, 2] = -wpa
            J[:, 3:5] = np.eye(2)
            J[:, 5] = wpb
            dl = nvec @ J
            np.add.at(F, dofs, fo * dl)
            if want_k:
                Pm = (np.eye(2) - np.outer(nvec, nvec)) / ln
                kl = kk * np.outer(dl, dl) + fo * (J.T @ Pm @ J)
                kl[2, 2] += fo * float(nvec @ wa)       # d2 dvec/dra2 = +wa
                kl[5, 5] += fo * float(nvec @ (-wb))    # d2 dvec/drb2 = -wb
                si = [sidx[d] for d in dofs]
                Ks[np.ix_(si, si)] += kl
        # attached masses: gravity (static) and inertia (dynamic)
        for am in self.attached:
            i = am.point.node
            pos, w, wp = self.point_state(u, am.point)
            d3 = [3 * i, 3 * i + 1, 3 * i + 2]
            si = [sidx[d] for d in d3]
            if self.gravity:
                mg = am.m * self.gravity
                F[3 * i + 1] += mg
                F[3 * i + 2] += mg * wp[1]
                if want_k:
                    Ks[si[2], si[2]] += mg * (-w[1])
            if dynamic:
                om, al = vel[3 * i + 2], acc[3 * i + 2]
                at = acc[3 * i:3 * i + 2]
                ap = at + al * wp - om * om * w
                fx = am.m * ap
                fr = am.m * float(wp @ at) + (am.m * float(w @ w) + am.J) * al
                Fi[3 * i:3 * i + 2] += fx
                Fi[3 * i + 2] += fr
                if want_k:
                    m = am.m
                    Kq = np.zeros((3, 3))     # d f / d u (positional, via w)
                    Kq[0:2, 2] = m * (-al * w - om * om * wp)
                    Kq[2, 2] = m * float(-w @ at)
                    Kv = np.zeros((3, 3))
                    Kv[0:2, 2] = -2.0 * m * om * w
                    Ka = np.zeros((3, 3))
                    Ka[0:2, 0:2] = m * np.eye(2)
                    Ka[0:2, 2] = m * wp
                    Ka[2, 0:2] = m * wp
                    Ka[2, 2] = m * float(w @ w) + am.J
                    Ki[np.ix_(si, si)] += Kq + cv * Kv + cm * Ka
        # constraints
        nc = P['nc']
        gval = np.zeros(nc)
        G_vals = []
        for j, pc in enumerate(pcs):
            nodes, dofs = P['pc_dofs'][j]
            grad = np.zeros(len(dofs))
            gv = -pc.value
            lj = lam[j] * scale if lam is not None else 0.0
            for (pt, comp, sign) in pc.terms:
                pos, w, wp = self.point_state(u, pt)
                gv += sign * pos[comp]
                k0 = 3 * nodes.index(pt.node)
                grad[k0 + comp] += sign
                grad[k0 + 2] += sign * wp[comp]
                if want_k and lj != 0.0:
                    Ks[sidx[dofs[k0 + 2]], sidx[dofs[k0 + 2]]] += lj * sign * (-w[comp])
            gval[j] = gv
            if lam is not None:
                np.add.at(F, dofs, lj * grad)
            G_vals.append(grad)
        for j, lc in enumerate(lcs):
            k = len(pcs) + j
            dofs = P['lc_dofs'][j]
            co = np.asarray(lc.coefs, dtype=float)
            gval[k] = float(co @ u[dofs]) - lc.value
            if lam is not None:
                np.add.at(F, dofs, lam[k] * scale * co)
            G_vals.append(co)
        if self.rigid_arcs:
            gval[npl:npl + ne] = gS
            gval[npl + ne:npl + 2 * ne] = geps
        if not want_k:
            return F, Fi, gval, None, P
        # band assembly (order as in _build_pattern)
        diag = np.zeros(ndof)
        if dynamic:
            diag += cm * self.mass_diag
        parts = [kstat * Ke.ravel(), diag, (kstat * Ks + Ki).ravel()]
        for j, grad in enumerate(G_vals):
            parts.append(scale * np.asarray(grad))           # constraint row: s * G
            parts.append((kstat if kcol is None else kcol) * scale * np.asarray(grad))
        if self.rigid_arcs:
            kc = kstat if kcol is None else kcol
            for dg in (dS, de):
                parts += [scale * dg.ravel(), kc * scale * dg.ravel()]
        vals = np.concatenate(parts)
        ab = np.bincount(P['flat'], weights=vals, minlength=P['shape'][0] * P['shape'][1])
        return F, Fi, gval, ab.reshape(P['shape']), P

    def solve(self, ab, P, rhs):
        rp = rhs[P['perm']]
        try:
            x = scipy.linalg.solve_banded((P['lower'], P['upper']), ab, rp,
                                          overwrite_ab=True, overwrite_b=True,
                                          check_finite=False)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise BeamError(f'singular tangent ({exc})') from None
        out = np.empty_like(x)
        out[P['perm']] = x
        return out

    # ---------------------------------------------------------------- statics
    def solve_static(self, u0, lam0=None, *, tol=1e-11, max_iter=30, scale=None, where=''):
        """Newton on F(u, lam) = 0, g(u) = 0. Returns (u, lam, iterations)."""
        P = self._build_pattern()
        nc = P['nc']
        u = np.array(u0, dtype=float)
        lam = np.zeros(nc) if lam0 is None or len(lam0) != nc else np.array(lam0, dtype=float)
        s = self.constraint_scale() if scale is None else scale
        lref = self.length_scale()
        res = math.inf
        for it in range(1, max_iter + 1):
            F, _, g, ab, P = self.assemble(u, lam, scale=s)
            rhs = -np.concatenate([F, s * g])
            res = float(np.max(np.abs(rhs)))
            dx = self.solve(ab, P, rhs)
            u += dx[:self.ndof]
            lam += dx[self.ndof:]
            du = np.abs(dx[:self.ndof])
            if max(np.max(du[0::3]), np.max(du[1::3])) < tol * lref and \
                    np.max(du[2::3]) < tol:
                return u, lam, it
        raise BeamError(f'static Newton did not converge{where} after {max_iter} '
                        f'iterations (residual {res:.3e})')

    def constraint_scale(self):
        return float(np.max(self.EA / self.L))

    def length_scale(self):
        return float(np.sum(self.L))

    def constraint_forces(self, u, lam, scale):
        """-G^T lam scale (the generalized reaction forces on the structure)."""
        F0, _, _, _, _ = self.assemble(u, None, want_k=False)
        F1, _, _, _, _ = self.assemble(u, lam, scale=scale, want_k=False)
        return -(F1 - F0)


def _arc_factor(D):
    """g(D) = (D/2)/sin(D/2) and its first two derivatives (series near 0)."""
    D = np.asarray(D, dtype=float)
    h = 0.5 * D
    small = np.abs(h) < 0.02
    hs = np.where(small, 1.0, h)
    sn, cs = np.sin(hs), np.cos(hs)
    h2 = h * h
    g = np.where(small, 1.0 + h2 * (1.0 / 6.0 + h2 * (7.0 / 360.0 + h2 * 31.0 / 15120.0)),
                 hs / sn)
    dg_dh = np.where(small, h * (1.0 / 3.0 + h2 * (7.0 / 90.0 + h2 * 31.0 / 2520.0)),
                     (sn - hs * cs) / (sn * sn))
    d2g_dh2 = np.where(small, 1.0 / 3.0 + h2 * (7.0 / 30.0 + h2 * 31.0 / 504.0),
                       (hs * sn * sn - 2.0 * cs * (sn - hs * cs)) / sn ** 3)
    return g, 0.5 * dg_dh, 0.25 * d2g_dh2


def band_to_dense(ab, P):
    """Dense matrix (original ordering) of a band matrix built by :meth:`System.assemble`."""
    n = P['ntot']
    lo, up = P['lower'], P['upper']
    Ap = np.zeros((n, n))
    for k in range(-up, lo + 1):          # diagonal offsets i - j = k
        j = np.arange(max(0, -k), min(n, n - k))
        Ap[j + k, j] = ab[up + k, j]
    A = np.empty_like(Ap)
    A[np.ix_(P['perm'], P['perm'])] = Ap
    return A


def inertia_force(sys: System, u, vel, acc):
    """Generalized inertia forces (d/dt dT/dv - dT/du), (3n,)."""
    fi = sys.mass_diag * acc
    for am in sys.attached:
        i = am.point.node
        _, w, wp = sys.point_state(u, am.point)
        om, al = vel[3 * i + 2], acc[3 * i + 2]
        at = acc[3 * i:3 * i + 2]
        fi[3 * i:3 * i + 2] += am.m * (at + al * wp - om * om * w)
        fi[3 * i + 2] += am.m * float(wp @ at) + (am.m * float(w @ w) + am.J) * al
    return fi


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
    zero = np.zeros(ndof)
    F, _, g, ab, P = sys.assemble(u, None, kstat=0.0, vel=zero, acc=zero, cm=1.0, cv=0.0,
                                  scale=1.0, kcol=1.0)
    m_ref = max(float(np.max(sys.mass_diag[0::3])), 1e-30)
    lref = sys.length_scale()
    reg = np.zeros(ndof)
    reg[0::3] = reg[1::3] = 1e-9 * m_ref
    reg[2::3] = 1e-9 * m_ref * lref * lref
    reg = np.where(sys.mass_diag > 0.0, 0.0, reg)
    ab2 = ab.copy()
    dpos = P['upper'] * P['ntot'] + P['inv'][:ndof]
    ab2.ravel()[dpos] += reg
    rhs = np.concatenate([-F, np.zeros(P['nc'])])
    x = sys.solve(ab2, P, rhs)
    A = band_to_dense(ab, P)
    resid = float(np.max(np.abs(A @ x - rhs)))
    fscale = max(float(np.max(np.abs(F))), 1e-30)
    if resid > 1e-5 * fscale:
        raise BeamError(f'inconsistent initial accelerations{where}: residual {resid:.3e} N '
                        '(a massless dof carries an unbalanced force)')
    a, lam = x[:ndof], x[ndof:] / scale
    Fs, _, _, _, _ = sys.assemble(u, lam, scale=scale, want_k=False)
    return HhtState(0.0, np.array(u, dtype=float), np.zeros(ndof), a, lam, Fs)


def hht_step(sys: System, st: HhtState, h: float, alpha: float, *, scale: float,
             tol: float = 1e-10, max_iter: int = 12):
    """One HHT-alpha step (SAMCEF convention: 0 <= alpha <= 1/3, beta = (1+alpha)^2/4,
    gamma = 1/2 + alpha) of

        M a_{n+1} + (1-alpha) F(u_{n+1}, lam_{n+1}) + alpha F(u_n, lam_n) = 0,  g(u_{n+1}) = 0

    with Newton iterations on the consistent tangent. Returns (new state, iterations) or
    (None, iterations) when Newton fails."""
    beta = 0.25 * (1.0 + alpha) ** 2
    gamma = 0.5 + alpha
    cm = 1.0 / (beta * h * h)
    cv = gamma / (beta * h)
    ndof = sys.ndof
    lref = sys.length_scale()
    u0, v0, a0 = st.u, st.v, st.a
    base = u0 + h * v0 + h * h * (0.5 - beta) * a0
    u = u0 + h * v0 + 0.5 * h * h * a0
    lam = st.lam.copy()
    k1 = 1.0 - alpha
    for it in range(1, max_iter + 1):
        a = (u - base) * cm
        v = v0 + h * (1.0 - gamma) * a0 + gamma * h * a
        Fs, Fi, g, ab, P = sys.assemble(u, lam, kstat=k1, vel=v, acc=a, cm=cm, cv=cv,
                                        scale=scale)
        R = Fi + k1 * Fs + alpha * st.Fs
        rhs = np.concatenate([-R, -scale * g])
        dx = sys.solve(ab, P, rhs)
        if not np.all(np.isfinite(dx)):
            return None, it
        u = u + dx[:ndof]
        lam = lam + dx[ndof:]
        du = np.abs(dx[:ndof])
        if max(np.max(du[0::3]), np.max(du[1::3])) < tol * lref and np.max(du[2::3]) < tol:
            a = (u - base) * cm
            v = v0 + h * (1.0 - gamma) * a0 + gamma * h * a
            fi = inertia_force(sys, u, v, a)
            Fs_new = -(fi + alpha * st.Fs) / k1
            return HhtState(st.t + h, u, v, a, lam, Fs_new), it
    return None, max_iter
