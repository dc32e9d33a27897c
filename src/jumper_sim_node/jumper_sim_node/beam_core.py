"""Planar geometrically nonlinear beam core: corotational elements, rigid attachments,
rotary springs, viscous damping, constraints with Lagrange multipliers, a banded Newton
solver and statics (HHT-alpha in :mod:`jumper_sim_node.beam_hht`).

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
reverse Cuthill-McKee and every Newton system is solved by LAPACK ``dgbsv`` on a band layout
precomputed with the flat index of every value; assembly is one ``np.bincount`` into it (no
Python loop over elements or dofs). The element kernel works in the 4 variables an element
depends on (chord dx, dz and the end rotations: 10 Hessian entries, expanded to the 6 dofs
by a signed gather); the few springs, attached masses and point constraints are scalar code.
The cost is numpy call overhead on short arrays, so the kernel is written for few calls.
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
class Friction:
    """Coulomb friction on the horizontal velocity v of a point, regularised:
    force -mu N clip(v / v_slip, -1, 1) with the normal force N (>= 0) that the caller
    sets before each step (lagged by one step: the ground force of its start)."""

    point: Point
    mu: float
    v_slip: float
    normal: float = 0.0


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


@dataclass
class RotarySpring:
    """A moment law on one rotation dof: the angle is theta = theta0 + sign * u[dof] and the
    energy ``energy(theta)``, so the generalized force is sign * moment(theta) and the
    stiffness ``stiffness(theta)`` (sign^2 = 1). The tape ends of the cycle model."""

    dof: int
    sign: float
    theta0: float
    moment: Callable
    stiffness: Callable
    energy: Callable
    label: str = ''

    def angle(self, u):
        return self.theta0 + self.sign * u[..., self.dof]


def _rot(r):
    c, s = math.cos(r), math.sin(r)
    return c, s


# Element kernel in the 4 variables it depends on, q = (dx, dz, r1, r2) with (dx, dz) the
# chord vector X2 + u2 - X1 - u1: gradient (4,) and Hessian (10 unique entries) per element,
# expanded to the 6 element dofs (x1, z1, r1, x2, z2, r2) -> q index _MAP6, sign _SG6.
_PAIR = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]])
_MAP6 = np.array([0, 1, 2, 0, 1, 3])
_SG6 = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, 1.0])
_I36, _J36 = np.divmod(np.arange(36), 6)
_K36 = _PAIR[_MAP6[_I36], _MAP6[_J36]]            # (36,) entry of the 10 unique ones
_S36 = _SG6[_I36] * _SG6[_J36]                   # (36,) its sign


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
    rotary: list = field(default_factory=list)     # RotarySpring moment laws
    #: viscous coefficients per dof (ndof,) or None: force C v, part of the static forces
    #: (weighted by HHT's alpha like the stiffness), only in dynamic assembly
    damp_diag: np.ndarray | None = None
    #: Friction points (horizontal, regularised Coulomb), only in dynamic assembly
    friction: list = field(default_factory=list)

    def __post_init__(self):
        self.X0 = np.asarray(self.X0, dtype=float)
        self.n1 = np.asarray(self.n1, dtype=int)
        self.n2 = np.asarray(self.n2, dtype=int)
        self.EA = np.asarray(self.EA, dtype=float)
        self.EI = np.asarray(self.EI, dtype=float)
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
        # element constants of the kernel
        self._dx0, self._dz0 = d[:, 0].copy(), d[:, 1].copy()
        self._iL = 1.0 / self.L
        self._EAL = self.EA * self.L
        self._kD = self.EI / self.L
        self._kS = 3.0 * self.EI / self.L
        self._edofs6 = np.ascontiguousarray(self.edofs.T)          # (6, ne)
        ne = len(self.n1)
        ar = np.arange(ne)
        # flat gathers (with signs) of the kernel's f4 (4, ne) -> (6, ne), K10 -> (36, ne)
        self._f_idx = (_MAP6[:, None] * ne + ar).ravel()
        self._f_sg = np.repeat(_SG6, ne)
        self._k_idx = (_K36[:, None] * ne + ar).ravel()
        self._k_sg = np.repeat(_S36, ne)
        self._k_sg_scaled = (1.0, self._k_sg)
        self._DA = np.zeros((2 * ne, self.n))     # node values -> element difference, mean
        self._DA[np.arange(ne), self.n2] += 1.0
        self._DA[np.arange(ne), self.n1] -= 1.0
        self._DA[ne + np.arange(ne), self.n1] += 0.5
        self._DA[ne + np.arange(ne), self.n2] += 0.5
        self._X0l = self.X0.tolist()
        # convergence weights: |du| / (lref, lref, 1)
        self._du_w = np.tile([1.0 / self.length_scale(), 1.0 / self.length_scale(), 1.0],
                             self.n)
        self._pattern = None
        self._patterns = {}            # active-constraint key -> pattern (contact / flight)

    # ---------------------------------------------------------------- special nodes
    def special_nodes(self):
        nodes = set()
        for am in self.attached:
            nodes.add(am.point.node)
        for sp in self.springs:
            nodes.update((sp.a.node, sp.b.node))
        for pc in self.pconstraints:
            nodes.update(t[0].node for t in pc.terms)
        nodes.update(fr.point.node for fr in self.friction)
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
    def _element_geometry(self, u):
        """Chord (dx, dz), its length l and direction (c, s), D, S of every element."""
        U3 = u.reshape(u.shape[:-1] + (self.n, 3))        # u: (ndof,) or (m, ndof)
        q = self._DA @ U3                # rows: u2 - u1 of every element, then (u1 + u2)/2
        ne = len(self.n1)
        dx = self._dx0 + q[..., :ne, 0]
        dz = self._dz0 + q[..., :ne, 1]
        l = np.hypot(dx, dz)
        il = 1.0 / l
        c, s = dx * il, dz * il
        # rigid rotation of the chord beta - beta0, taken on the branch nearest the mean node
        # rotation rm: S = 2 (rm - rho) with rho - rm = wrap(beta - beta0 - rm)
        dr = np.arctan2(dz, dx) - (self.beta0 + q[..., ne:, 2])
        if np.abs(dr).max() > math.pi:
            dr = np.remainder(dr + math.pi, 2.0 * math.pi) - math.pi
        S = -2.0 * dr
        D = q[..., :ne, 2]
        return l, il, c, s, D, S

    def element_strains(self, u):
        l, il, c, s, D, S = self._element_geometry(u)
        g, g1, g2 = _arc_factor(D)
        eps = l * g * self._iL - 1.0
        return l, c, s, D, S, g, g1, g2, eps

    def strain_energy(self, u):
        """Strain energy, J (u: (ndof,) -> float, or (m, ndof) -> (m,))."""
        u = np.asarray(u, dtype=float)
        l, c, s, D, S, g, g1, g2, eps = self.element_strains(u)
        e = np.sum(0.5 * self._EAL * eps * eps + 0.5 * self._kD * D * D
                   + 0.5 * self._kS * S * S, axis=-1)
        return float(e) if u.ndim == 1 else e

    def _element_kernel(self, u, want_k=True, mu=None):
        """Gradient f4 (4, ne) and Hessian entries K10 (10, ne) (None without want_k) of the
        element energies in q = (dx, dz, r1, r2); with ``mu`` (scaled multipliers of S = 0,
        eps = 0) their terms included, and (S, eps, dS4, de4) for the rigid-arc rows.

        U = EA L eps^2/2 + kD D^2/2 + kS S^2/2, eps = l g(D)/L - 1, S = r1 + r2 - 2 rho:
            d eps = (g c/L, g s/L, -l g1/L, l g1/L)     d S = (2s/l, -2c/l, 1, 1)
            d D = (0, 0, -1, 1)
            d2 eps: pp g/(L l) m m^T (m = (-s, c)), pD g1/L n, DD l g2/L
            d2 S: pp -2 d2 beta = [[-4cs, 2(c^2-s^2)], [., 4cs]] / l^2
        """
        l, il, c, s, D, S = self._element_geometry(u)
        g, g1, g2 = _arc_factor(D)
        iL, EAL, kD, kS = self._iL, self._EAL, self._kD, self._kS
        lgL = l * iL
        eps = g * lgL - 1.0
        Ne = EAL * eps                       # coefficient of d eps (L N)
        Sc = kS * S                          # coefficient of d S
        if mu is not None:
            Ne = Ne + mu[1]
            Sc = Sc + mu[0]
        MD = kD * D
        giL = g * iL
        e2 = g1 * lgL                        # d eps / d r2
        al = Ne * giL
        bt = 2.0 * Sc * il
        Ne2 = Ne * e2 + MD
        f4 = np.array([al * c + bt * s, al * s - bt * c, Sc - Ne2, Sc + Ne2])
        extra = None
        if mu is not None:
            o = np.ones_like(l)
            sx, sz = 2.0 * s * il, -2.0 * c * il
            extra = (S, eps, np.array([sx, sz, o, o]), np.array([giL * c, giL * s, -e2, e2]))
        if not want_k:
            return f4, None, extra
        # pp block: P n n^T + Q m m^T + T (n m^T + m n^T) with n = (c, s), m = (-s, c)
        A = EAL
        Pn = A * giL * giL                                # EA L (g/L)^2
        kSl = kS * il
        Qm = 4.0 * kSl * il + al * il                     # 4 kS / l^2 + Ne g / (L l)
        Tt = 2.0 * Sc * il * il                           # -Sc d2 beta cross term
        cc, ss, cs = c * c, s * s, c * s
        # p-r blocks: kS dS_p (1, 1) + (EA L e2 g/L + Ne g1/L) n (-1, 1)
        ks2 = 2.0 * kSl
        R = (A * giL * e2 + Ne * g1 * iL)
        Rc, Rs = R * c, R * s
        ksx, ksz = ks2 * s, -ks2 * c
        B = A * e2 * e2 + kD + Ne * lgL * g2
        K11 = B + kS
        K10 = np.array([
            Pn * cc + Qm * ss - 2.0 * Tt * cs,            # xx
            (Pn - Qm) * cs + Tt * (cc - ss),              # xz
            ksx - Rc,                                     # x r1
            ksx + Rc,                                     # x r2
            Pn * ss + Qm * cc + 2.0 * Tt * cs,            # zz
            ksz - Rs,                                     # z r1
            ksz + Rs,                                     # z r2
            K11,                                          # r1 r1
            kS - B,                                       # r1 r2
            K11,                                          # r2 r2
        ])
        return f4, K10, extra

    def element_force_tangent(self, u, want_k=True, mu=None):
        """Element internal forces (ne, 6) and tangents (ne, 6, 6). With ``mu`` (scaled
        multipliers of the rigid-arc constraints S = 0, eps = 0, shape (2, ne)) their forces
        and Hessians are included and (f, K, gS, geps, dS, de) is returned."""
        f4, K10, extra = self._element_kernel(u, want_k, mu)
        ne = f4.shape[1]
        f = (f4[_MAP6] * _SG6[:, None]).T
        K = None if K10 is None else (K10[_K36] * _S36[:, None]).T.reshape(ne, 6, 6)
        if mu is not None:
            S, eps, dS4, de4 = extra
            return (f, K, S, eps, (dS4[_MAP6] * _SG6[:, None]).T,
                    (de4[_MAP6] * _SG6[:, None]).T)
        return f, K

    # ---------------------------------------------------------------- energies
    def _points(self, u, p: Point):
        """Position (2, m) and w = R(r) d (2, m) of a point in the states u (m, ndof)."""
        i = p.node
        r = u[:, 3 * i + 2]
        c, s = np.cos(r), np.sin(r)
        w = np.array([c * p.d[0] - s * p.d[1], s * p.d[0] + c * p.d[1]])
        return self.X0[i][:, None] + u[:, 3 * i:3 * i + 2].T + w, w

    def potential_energy(self, u):
        """Strain + springs + constant loads + gravity of attached masses, J
        (u: (ndof,) -> float, or (m, ndof) -> (m,))."""
        u = np.asarray(u, dtype=float)
        U = np.atleast_2d(u)
        v = self.strain_energy(U) - U @ self.f_ext
        for sp in self.springs:
            pa, _ = self._points(U, sp.a)
            pb, _ = self._points(U, sp.b)
            d = pb - pa
            v = v + sp.count * np.asarray(sp.energy(np.hypot(d[0], d[1]) - sp.l0), dtype=float)
        for am in self.attached:
            pos, _ = self._points(U, am.point)
            v = v + am.m * self.gravity * pos[1]
        for rs in self.rotary:
            v = v + np.asarray(rs.energy(rs.angle(U)), dtype=float)
        return float(v[0]) if u.ndim == 1 else v

    def kinetic_energy(self, u, vel):
        """Kinetic energy, J (u, vel: (ndof,) -> float, or (m, ndof) -> (m,))."""
        u = np.asarray(u, dtype=float)
        U, V = np.atleast_2d(u), np.atleast_2d(np.asarray(vel, dtype=float))
        t = 0.5 * np.sum(self.mass_diag * V * V, axis=-1)
        for am in self.attached:
            i = am.point.node
            _, w = self._points(U, am.point)
            om = V[:, 3 * i + 2]
            pvx = V[:, 3 * i] - om * w[1]
            pvz = V[:, 3 * i + 1] + om * w[0]
            t = t + 0.5 * am.m * (pvx * pvx + pvz * pvz) + 0.5 * am.J * om * om
        return float(t[0]) if u.ndim == 1 else t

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
        put('el', e6[_I36], e6[_J36])                      # (36, ne)
        put('diag', np.arange(ndof), np.arange(ndof))
        # special block: only the entries some piece touches (a spring: its two nodes' dofs;
        # an attached mass: its node's; a point constraint's Hessian: the rotation dof), so
        # that pieces on different nodes do not couple them in the band
        blk = np.zeros((ns, ns), dtype=bool)
        for sp in self.springs:
            si = [sidx[3 * i + k] for i in (sp.a.node, sp.b.node) for k in range(3)]
            blk[np.ix_(si, si)] = True
        for am in self.attached:
            si = [sidx[3 * am.point.node + k] for k in range(3)]
            blk[np.ix_(si, si)] = True
        for fr in self.friction:
            si = [sidx[3 * fr.point.node + k] for k in range(3)]
            blk[np.ix_(si, si)] = True
        for pc in pcs:
            for t in pc.terms:
                k = sidx[3 * t[0].node + 2]
                blk[k, k] = True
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
        spring_plan = []
        for sp in self.springs:
            ia, ib = sp.a.node, sp.b.node
            dofs = np.array([3 * ia, 3 * ia + 1, 3 * ia + 2, 3 * ib, 3 * ib + 1, 3 * ib + 2])
            si = [sidx[int(x)] for x in dofs]
            spring_plan.append((sp, dofs, np.ix_(si, si), si[2], si[5]))
        att_plan = []
        for am in self.attached:
            i = am.point.node
            si = [sidx[3 * i + k] for k in range(3)]
            att_plan.append((am, i, float(am.point.d[0]), float(am.point.d[1]),
                             np.ix_(si, si), si))
        fric_plan = [(fr, fr.point.node, [sidx[3 * fr.point.node + k] for k in range(3)])
                     for fr in self.friction]
        self._pattern = dict(key=key, ntot=ntot, nc=nc, npl=npl, perm=perm, inv=inv,
                             lower=lower, upper=upper, nrow=nrow, flat=flat, off=off,
                             nvals=rows.size, sdofs=sdofs, ns=ns, pc_plan=pc_plan,
                             spec_ij=(spec_i, spec_j),
                             pc_dofs=pc_dofs, lc_row=lc_row, lc_dof=lc_dof, lc_coef=lc_coef,
                             pcs=pcs, lcs=lcs, spring_plan=spring_plan, att_plan=att_plan,
                             fric_plan=fric_plan, shape=(nrow, ntot))
        self._patterns[key] = self._pattern
        return self._pattern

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
        self._add_springs(P, ul, F, Kx, kstat)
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

    def _add_springs(self, P, ul, F, Kx, kstat):
        """Two-point springs (scalar): forces into F, kstat x tangent into Kx (or None)."""
        X0l = self._X0l
        for sp, dofs, ix, sa, sb in P['spring_plan']:
            ia, ib = sp.a.node, sp.b.node
            ca, sa_ = math.cos(ul[3 * ia + 2]), math.sin(ul[3 * ia + 2])
            cb, sb_ = math.cos(ul[3 * ib + 2]), math.sin(ul[3 * ib + 2])
            dax, daz = sp.a.d
            dbx, dbz = sp.b.d
            wax, waz = ca * dax - sa_ * daz, sa_ * dax + ca * daz
            wbx, wbz = cb * dbx - sb_ * dbz, sb_ * dbx + cb * dbz
            dxv = X0l[ib][0] + ul[3 * ib] + wbx - X0l[ia][0] - ul[3 * ia] - wax
            dzv = X0l[ib][1] + ul[3 * ib + 1] + wbz - X0l[ia][1] - ul[3 * ia + 1] - waz
            ln = math.hypot(dxv, dzv)
            nx, nz = dxv / ln, dzv / ln
            x = ln - sp.l0
            fo = sp.count * float(sp.force(x))
            # w_perp = (-wz, wx); columns of d dvec / d dofs: -e_x, -e_z, -wpa, e_x, e_z, wpb
            nwpa, nwpb = -nx * waz + nz * wax, -nx * wbz + nz * wbx
            dl = np.array([-nx, -nz, -nwpa, nx, nz, nwpb])
            F[dofs] += fo * dl
            if Kx is not None:
                kk = sp.count * float(sp.stiffness(x))
                mwpa, mwpb = nz * waz + nx * wax, nz * wbz + nx * wbx   # m = (-nz, nx)
                jm = np.array([nz, -nx, -mwpa, -nz, nx, mwpb])
                kl = (kstat * kk) * np.multiply.outer(dl, dl) + \
                    (kstat * fo / ln) * np.multiply.outer(jm, jm)
                Kx[ix] += kl
                Kx[sa, sa] += kstat * fo * (nx * wax + nz * waz)     # d2 dvec/dra2 = +wa
                Kx[sb, sb] -= kstat * fo * (nx * wbx + nz * wbz)     # d2 dvec/drb2 = -wb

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
                d6 = (dg[_MAP6] * _SG6[:, None]).ravel()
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

    def constraint_scale(self):
        return float(np.max(self.EA / self.L))

    def length_scale(self):
        return float(np.sum(self.L))

    def constraint_forces(self, u, lam, scale):
        """-G^T lam scale (the generalized reaction forces on the structure)."""
        F0, _, _, _, _ = self.assemble(u, None, want_k=False)
        F1, _, _, _, _ = self.assemble(u, lam, scale=scale, want_k=False)
        return -(F1 - F0)


_gbsv = scipy.linalg.lapack.dgbsv


# series of g, (dg/dh) / h and (d2g/dh2) / 4 in powers of h^2 (h = D/2)
_ARC_SERIES = np.array([[1.0, 1.0 / 6.0, 7.0 / 360.0, 31.0 / 15120.0],
                        [1.0 / 3.0, 7.0 / 90.0, 31.0 / 2520.0, 0.0],
                        [1.0 / 12.0, 7.0 / 120.0, 31.0 / 2016.0, 0.0]])


def _arc_factor(D):
    """g(D) = (D/2)/sin(D/2) and its first two derivatives (series near 0)."""
    D = np.asarray(D, dtype=float)
    h = 0.5 * D
    h2 = h * h
    if D.size and float(h2.max()) < 0.0004:          # all |h| < 0.02: series only
        if D.ndim == 1:
            pw = np.empty((4, D.size))                    # 1, h^2, h^4, h^6
            pw[0] = 1.0
            pw[1] = h2
            np.multiply(h2, h2, out=pw[2])
            np.multiply(pw[2], h2, out=pw[3])
            g = _ARC_SERIES @ pw
            return g[0], 0.5 * h * g[1], g[2]
        return (1.0 + h2 * (1.0 / 6.0 + h2 * (7.0 / 360.0 + h2 * 31.0 / 15120.0)),
                0.5 * h * (1.0 / 3.0 + h2 * (7.0 / 90.0 + h2 * 31.0 / 2520.0)),
                0.25 * (1.0 / 3.0 + h2 * (7.0 / 30.0 + h2 * 31.0 / 504.0)))
    small = np.abs(h) < 0.02
    hs = np.where(small, 1.0, h)
    sn, cs = np.sin(hs), np.cos(hs)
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
        Ap[j + k, j] = ab[lo + up + k, j]
    A = np.empty_like(Ap)
    A[np.ix_(P['perm'], P['perm'])] = Ap
    return A
