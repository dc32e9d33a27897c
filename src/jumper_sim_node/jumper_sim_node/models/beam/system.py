"""Planar geometrically nonlinear beam core: corotational elements, rigid attachments,
rotary springs, viscous damping, constraints with Lagrange multipliers, a banded Newton
solver and statics (HHT-alpha in :mod:`jumper_sim_node.models.beam.hht`). The parts attached to
the elements are in :mod:`jumper_sim_node.models.beam.parts`, the Newton matrix's pattern,
assembly and solves in :mod:`jumper_sim_node.models.beam.assembly`.

Pure numerics (no rclpy, no description): :mod:`jumper_sim_node.models.beam.structure`
builds the jumper on it.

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

import numpy as np

from jumper_sim_node.models.beam.assembly import K36, MAP6, S36, SG6, Assembly
from jumper_sim_node.models.beam.parts import Point, rot


@dataclass
class System(Assembly):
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
        self._f_idx = (MAP6[:, None] * ne + ar).ravel()
        self._f_sg = np.repeat(SG6, ne)
        self._k_idx = (K36[:, None] * ne + ar).ravel()
        self._k_sg = np.repeat(S36, ne)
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
        c, s = rot(u[3 * i + 2])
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
        f = (f4[MAP6] * SG6[:, None]).T
        K = None if K10 is None else (K10[K36] * S36[:, None]).T.reshape(ne, 6, 6)
        if mu is not None:
            S, eps, dS4, de4 = extra
            return (f, K, S, eps, (dS4[MAP6] * SG6[:, None]).T,
                    (de4[MAP6] * SG6[:, None]).T)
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
        val = float if u.ndim == 1 else _floats      # one state on Python floats: the
        v = self.strain_energy(u) - val(u @ self.f_ext)   # cycle's ledger asks every step
        for sp in self.springs:
            v = v + sp.count * val(sp.energy(self._spring_length(u, sp) - sp.l0))
        for am in self.attached:
            v = v + am.m * self.gravity * self._height(u, am.point)
        for rs in self.rotary:
            v = v + val(rs.energy(val(rs.angle(u))))
        return v

    def _spring_length(self, u, sp):
        """A two-point spring's length: u (ndof,) -> float (spring_geometry), (m, ndof) ->
        (m,)."""
        if u.ndim == 1:
            return self.spring_geometry(u, sp)[0]
        pa, _ = self._points(u, sp.a)
        pb, _ = self._points(u, sp.b)
        d = pb - pa
        return np.hypot(d[0], d[1])

    def _height(self, u, p: Point):
        """A point's height: u (ndof,) -> float, (m, ndof) -> (m,)."""
        if u.ndim == 1:
            return float(self.point_state(u, p)[0][1])
        return self._points(u, p)[0][1]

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

    def constraint_scale(self):
        return float(np.max(self.EA / self.L))

    def length_scale(self):
        return float(np.sum(self.L))


def _floats(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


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
