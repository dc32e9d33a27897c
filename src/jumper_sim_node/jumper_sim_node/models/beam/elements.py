"""The corotational beam elements of the beam core (see
:mod:`jumper_sim_node.models.beam.system` for the formulation): their geometry, strains and
energy, and the element kernel, the exact gradient and Hessian of the element energies in
the 4 variables an element depends on (chord dx, dz and the end rotations: 10 Hessian
entries), vectorised over elements and scattered to the 6 element dofs by a signed gather.
The kernel is written for few calls (numpy call overhead on short arrays is its cost)."""
from __future__ import annotations

import math

import numpy as np

# the element kernel's 4 variables (dx, dz, r1, r2) -> its 6 dofs, and its 10 unique
# Hessian entries -> the 36 of the element matrix, with signs
PAIR = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]])
MAP6 = np.array([0, 1, 2, 0, 1, 3])
SG6 = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, 1.0])
I36, J36 = np.divmod(np.arange(36), 6)
K36 = PAIR[MAP6[I36], MAP6[J36]]            # (36,) entry of the 10 unique ones
S36 = SG6[I36] * SG6[J36]                   # (36,) its sign


class Elements:
    """The straight 2-node elements n1[e] -> n2[e] of the nodes X0 (n, 2) with axial and
    bending stiffness EA, EI (per element)."""

    def __init__(self, X0, n1, n2, EA, EI):
        self.n = n = len(X0)
        self.ndof = 3 * n
        self.n1, self.n2 = n1, n2
        d = X0[n2] - X0[n1]
        self.L = np.hypot(d[:, 0], d[:, 1])
        self.beta0 = np.arctan2(d[:, 1], d[:, 0])
        # element dof map (ne, 6)
        self.edofs = np.column_stack([3 * n1, 3 * n1 + 1, 3 * n1 + 2,
                                      3 * n2, 3 * n2 + 1, 3 * n2 + 2])
        # element constants of the kernel
        self._dx0, self._dz0 = d[:, 0].copy(), d[:, 1].copy()
        self._iL = 1.0 / self.L
        self._EAL = EA * self.L
        self._kD = EI / self.L
        self._kS = 3.0 * EI / self.L
        #: (6, ne): the dofs of every element, row by row (the pattern's element block)
        self.edofs6 = np.ascontiguousarray(self.edofs.T)
        ne = len(n1)
        ar = np.arange(ne)
        # flat gathers (with signs) of the kernel's f4 (4, ne) -> (6, ne), K10 -> (36, ne)
        self._f_idx = (MAP6[:, None] * ne + ar).ravel()
        self._f_sg = np.repeat(SG6, ne)
        self._k_idx = (K36[:, None] * ne + ar).ravel()
        self._k_sg = np.repeat(S36, ne)
        self._k_sg_scaled = (1.0, self._k_sg)
        self._DA = np.zeros((2 * ne, n))     # node values -> element difference, mean
        self._DA[np.arange(ne), n2] += 1.0
        self._DA[np.arange(ne), n1] -= 1.0
        self._DA[ne + np.arange(ne), n1] += 0.5
        self._DA[ne + np.arange(ne), n2] += 0.5

    def forces(self, f4) -> np.ndarray:
        """The kernel's gradients f4 (4, ne) scattered to the nodal forces (ndof,)."""
        return np.bincount(self.edofs6.ravel(), weights=f4.ravel().take(self._f_idx)
                           * self._f_sg, minlength=self.ndof)

    def tangent_values(self, K10, kstat: float, out) -> None:
        """kstat x the element matrices' 36 entries per element, in the pattern's element
        order (rows of :data:`I36`, :data:`J36` over the elements), into ``out``."""
        if self._k_sg_scaled[0] != kstat:
            self._k_sg_scaled = (kstat, kstat * self._k_sg)
        np.multiply(K10.ravel().take(self._k_idx), self._k_sg_scaled[1], out=out)

    def geometry(self, u):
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

    def strains(self, u):
        l, il, c, s, D, S = self.geometry(u)
        g, g1, g2 = _arc_factor(D)
        eps = l * g * self._iL - 1.0
        return l, c, s, D, S, g, g1, g2, eps

    def strain_energy(self, u):
        """Strain energy, J (u: (ndof,) -> float, or (m, ndof) -> (m,))."""
        u = np.asarray(u, dtype=float)
        l, c, s, D, S, g, g1, g2, eps = self.strains(u)
        e = np.sum(0.5 * self._EAL * eps * eps + 0.5 * self._kD * D * D
                   + 0.5 * self._kS * S * S, axis=-1)
        return float(e) if u.ndim == 1 else e

    def kernel(self, u, want_k=True, mu=None):
        """Gradient f4 (4, ne) and Hessian entries K10 (10, ne) (None without want_k) of the
        element energies in q = (dx, dz, r1, r2); with ``mu`` (scaled multipliers of S = 0,
        eps = 0) their terms included, and (S, eps, dS4, de4) for the rigid-arc rows.

        U = EA L eps^2/2 + kD D^2/2 + kS S^2/2, eps = l g(D)/L - 1, S = r1 + r2 - 2 rho:
            d eps = (g c/L, g s/L, -l g1/L, l g1/L)     d S = (2s/l, -2c/l, 1, 1)
            d D = (0, 0, -1, 1)
            d2 eps: pp g/(L l) m m^T (m = (-s, c)), pD g1/L n, DD l g2/L
            d2 S: pp -2 d2 beta = [[-4cs, 2(c^2-s^2)], [., 4cs]] / l^2
        """
        l, il, c, s, D, S = self.geometry(u)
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

    def force_tangent(self, u, want_k=True, mu=None):
        """Element internal forces (ne, 6) and tangents (ne, 6, 6). With ``mu`` (scaled
        multipliers of the rigid-arc constraints S = 0, eps = 0, shape (2, ne)) their forces
        and Hessians are included and (f, K, gS, geps, dS, de) is returned."""
        f4, K10, extra = self.kernel(u, want_k, mu)
        ne = f4.shape[1]
        f = (f4[MAP6] * SG6[:, None]).T
        K = None if K10 is None else (K10[K36] * S36[:, None]).T.reshape(ne, 6, 6)
        if mu is not None:
            S, eps, dS4, de4 = extra
            return (f, K, S, eps, (dS4[MAP6] * SG6[:, None]).T,
                    (de4[MAP6] * SG6[:, None]).T)
        return f, K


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
