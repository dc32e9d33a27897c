"""The corotational beam element's equations, once, on plain floats (see
:mod:`jumper_sim_node.models.beam.system` for the formulation): its geometry, strains and
energy, and the exact gradient and Hessian of its energy in the 4 variables it depends on
(chord dx, dz and the end rotations: 10 Hessian entries). The loops over the elements that
call them are compiled (:mod:`jumper_sim_node.models.beam.kernels`, on
integrators.jit.compile_source: these functions, not a copy of them).

An element's constants are a column of ``consts`` (7, ne): chord (dx0, dz0), its angle beta0,
1/L, EA L, EI/L, 3 EI/L; ``nodes`` (2, ne) its end nodes."""
from __future__ import annotations

import math

import numpy as np

# the element's 4 variables (dx, dz, r1, r2) -> its 6 dofs (x1, z1, r1, x2, z2, r2), and its
# 10 unique Hessian entries -> the 36 of the element matrix, with signs
PAIR = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]])
MAP6 = np.array([0, 1, 2, 0, 1, 3])
SG6 = np.array([-1.0, -1.0, 1.0, 1.0, 1.0, 1.0])
I36, J36 = np.divmod(np.arange(36), 6)
K36 = PAIR[MAP6[I36], MAP6[J36]]            # (36,) entry of the 10 unique ones
S36 = SG6[I36] * SG6[J36]                   # (36,) its sign


def arc_factor(D):
    """g(D) = (D/2)/sin(D/2), dg/dD and d2g/dD2 (series in h = D/2 for |h| < 0.02)."""
    h = 0.5 * D
    h2 = h * h
    if abs(h) < 0.02:
        return (1.0 + h2 * (1.0 / 6.0 + h2 * (7.0 / 360.0 + h2 * 31.0 / 15120.0)),
                0.5 * h * (1.0 / 3.0 + h2 * (7.0 / 90.0 + h2 * 31.0 / 2520.0)),
                0.25 * (1.0 / 3.0 + h2 * (7.0 / 30.0 + h2 * 31.0 / 504.0)))
    sn, cs = math.sin(h), math.cos(h)
    return (h / sn, 0.5 * (sn - h * cs) / (sn * sn),
            0.25 * (h * sn * sn - 2.0 * cs * (sn - h * cs)) / (sn * sn * sn))


def element_geometry(u, nodes, consts, e):
    """Chord (dx, dz), its length l and 1/l, direction (c, s), D and S of element e. The
    chord's rigid rotation is taken on the branch nearest the mean node rotation rm:
    S = 2 (rm - rho) with rho - rm = wrap(beta - beta0 - rm)."""
    i, j = 3 * nodes[0, e], 3 * nodes[1, e]
    dx = consts[0, e] + (u[j] - u[i])
    dz = consts[1, e] + (u[j + 1] - u[i + 1])
    l = math.hypot(dx, dz)
    il = 1.0 / l
    dr = math.atan2(dz, dx) - (consts[2, e] + 0.5 * (u[i + 2] + u[j + 2]))
    if abs(dr) > math.pi:
        dr = (dr + math.pi) % (2.0 * math.pi) - math.pi
    return dx, dz, l, il, dx * il, dz * il, u[j + 2] - u[i + 2], -2.0 * dr


def element_energy(u, nodes, consts, e):
    """Strain energy of element e, J: EA L eps^2/2 + kD D^2/2 + kS S^2/2."""
    _, _, l, _, _, _, D, S = element_geometry(u, nodes, consts, e)
    eps = l * arc_factor(D)[0] * consts[3, e] - 1.0
    return (0.5 * consts[4, e] * eps * eps + 0.5 * consts[5, e] * D * D
            + 0.5 * consts[6, e] * S * S)


def element_terms(u, nodes, consts, e, mu_s, mu_e, want_k, f4, K10, ex):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """Gradient f4[:, e] and Hessian entries K10[:, e] of element e's energy in
    q = (dx, dz, r1, r2), with (mu_s, mu_e) the scaled multipliers of S = 0, eps = 0 (the
    rigid arcs; 0 otherwise) included, and their rows' values and gradients into ex[:, e]
    (S, eps, dS (4), deps (4)).

    U = EA L eps^2/2 + kD D^2/2 + kS S^2/2, eps = l g(D)/L - 1, S = r1 + r2 - 2 rho:
        d eps = (g c/L, g s/L, -l g1/L, l g1/L)     d S = (2s/l, -2c/l, 1, 1)
        d D = (0, 0, -1, 1)
        d2 eps: pp g/(L l) m m^T (m = (-s, c)), pD g1/L n, DD l g2/L
        d2 S: pp -2 d2 beta = [[-4cs, 2(c^2-s^2)], [., 4cs]] / l^2
    """
    _, _, l, il, c, s, D, S = element_geometry(u, nodes, consts, e)
    g, g1, g2 = arc_factor(D)
    iL, A, kD, kS = consts[3, e], consts[4, e], consts[5, e], consts[6, e]
    lgL = l * iL
    eps = g * lgL - 1.0
    Ne = A * eps + mu_e                  # coefficient of d eps (L N)
    Sc = kS * S + mu_s                   # coefficient of d S
    giL = g * iL
    e2 = g1 * lgL                        # d eps / d r2
    al = Ne * giL
    bt = 2.0 * Sc * il
    Ne2 = Ne * e2 + kD * D
    f4[0, e] = al * c + bt * s
    f4[1, e] = al * s - bt * c
    f4[2, e] = Sc - Ne2
    f4[3, e] = Sc + Ne2
    ex[0, e], ex[1, e] = S, eps
    ex[2, e], ex[3, e], ex[4, e], ex[5, e] = 2.0 * s * il, -2.0 * c * il, 1.0, 1.0
    ex[6, e], ex[7, e], ex[8, e], ex[9, e] = giL * c, giL * s, -e2, e2
    if want_k:
        element_hessian(c, s, il, g1, g2, giL, lgL, e2, A, kD, kS, Ne, Sc, al, iL, K10, e)


def element_hessian(c, s, il, g1, g2, giL, lgL, e2, A, kD, kS, Ne, Sc, al, iL, K10, e):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """The 10 Hessian entries of element e (element_terms). pp block:
    P n n^T + Q m m^T + T (n m^T + m n^T) with n = (c, s), m = (-s, c); p-r blocks:
    kS dS_p (1, 1) + (EA L e2 g/L + Ne g1/L) n (-1, 1)."""
    Pn = A * giL * giL                                # EA L (g/L)^2
    kSl = kS * il
    Qm = 4.0 * kSl * il + al * il                     # 4 kS / l^2 + Ne g / (L l)
    Tt = 2.0 * Sc * il * il                           # -Sc d2 beta cross term
    cc, ss, cs = c * c, s * s, c * s
    ks2 = 2.0 * kSl
    R = A * giL * e2 + Ne * g1 * iL
    Rc, Rs = R * c, R * s
    ksx, ksz = ks2 * s, -ks2 * c
    B = A * e2 * e2 + kD + Ne * lgL * g2
    K10[0, e] = Pn * cc + Qm * ss - 2.0 * Tt * cs     # xx
    K10[1, e] = (Pn - Qm) * cs + Tt * (cc - ss)       # xz
    K10[2, e] = ksx - Rc                              # x r1
    K10[3, e] = ksx + Rc                              # x r2
    K10[4, e] = Pn * ss + Qm * cc + 2.0 * Tt * cs     # zz
    K10[5, e] = ksz - Rs                              # z r1
    K10[6, e] = ksz + Rs                              # z r2
    K10[7, e] = B + kS                                # r1 r1
    K10[8, e] = kS - B                                # r1 r2
    K10[9, e] = B + kS                                # r2 r2
