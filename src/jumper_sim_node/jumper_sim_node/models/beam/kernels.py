"""The compiled loops of the beam core (integrators.jit): over the elements (the element
equations of :mod:`jumper_sim_node.models.beam.corotational`, compiled from their one
source), the scatter of their forces and matrices, and the packing of the Newton matrix's
values into its LAPACK band. Every loop adds in the order the numpy form it replaced did
(``np.bincount`` over the pattern's values): the same sums, the same bits.

With ``NUMBA_DISABLE_JIT=1`` these are the same loops in Python (one code path, slow)."""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.integrators.jit import compile_source, kernel
from jumper_sim_node.laws.actuator import law_coefficients, spring_law_scalar
from jumper_sim_node.laws.tape import moment_scalar, tangent_scalar
from jumper_sim_node.models.beam.corotational import (
    K36,
    MAP6,
    S36,
    SG6,
    element_energy,
    element_terms,
)
from jumper_sim_node.models.beam.parts import two_point_geometry

#: the sources the kernels are compiled from (their cache folder's digest)
FILES = tuple(sorted(set(compile_source(element_terms, element_energy, two_point_geometry,
                                        law_coefficients, spring_law_scalar, moment_scalar,
                                        tangent_scalar))
                     | {__file__}))
_compiled = kernel(FILES)


@_compiled
def element_arrays(u, nodes, consts, mu, want_k):
    """f4 (4, ne), K10 (10, ne) and the rigid-arc rows ex (10, ne: S, eps, dS, deps) of
    every element (mu: (2, ne) scaled multipliers of S = 0, eps = 0, or (2, 0) without
    rigid arcs)."""
    ne = nodes.shape[1]
    f4, K10, ex = np.empty((4, ne)), np.empty((10, ne)), np.empty((10, ne))
    arcs = mu.shape[1] == ne
    for e in range(ne):
        element_terms(u, nodes, consts, e, mu[0, e] if arcs else 0.0,
                      mu[1, e] if arcs else 0.0, want_k, f4, K10, ex)
    return f4, K10, ex


@_compiled
def element_pass(u, nodes, consts, edofs6, mu, want_k, kstat, F, vals):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """The elements' forces added to F (ndof,) and, with ``want_k``, kstat x their 36
    matrix entries into vals[:36 ne] (the pattern's element block: entry k of element e at
    k ne + e); returns the rigid-arc rows ex (element_arrays)."""
    f4, K10, ex = element_arrays(u, nodes, consts, mu, want_k)
    ne = nodes.shape[1]
    for k in range(6):                     # bincount's order: dof slot k, then elements
        q, sg = MAP6[k], SG6[k]
        for e in range(ne):
            F[edofs6[k, e]] += f4[q, e] * sg
    if want_k:
        for k in range(36):
            q, sg = K36[k], kstat * S36[k]
            for e in range(ne):
                vals[k * ne + e] = K10[q, e] * sg
    return ex


@_compiled
def strain_energy(u, nodes, consts):
    """Strain energy of the elements at the displacements u (ndof,), J."""
    out = 0.0
    for e in range(nodes.shape[1]):
        out += element_energy(u, nodes, consts, e)
    return out


@_compiled
def band_pack(flat, vals, size):
    """The band (flat, column-major: LAPACK's layout) holding the sum of vals[k] at
    flat[k] (np.bincount's order)."""
    ab = np.zeros(size)
    for k in range(flat.size):
        ab[flat[k]] += vals[k]
    return ab


@_compiled
def spring_geometries(u, ends, X0, d, geo):
    """parts.two_point_geometry of every spring into geo (ns, 7): ends (ns, 2) its nodes,
    X0 (ns, 4) their reference positions (Xa, Za, Xb, Zb), d (ns, 4) the arms (da, db)."""
    for s in range(ends.shape[0]):
        i, j = 3 * ends[s, 0], 3 * ends[s, 1]
        g = two_point_geometry(u[i], u[i + 1], u[i + 2], u[j], u[j + 1], u[j + 2],
                               X0[s, 0], X0[s, 1], X0[s, 2], X0[s, 3],
                               d[s, 0], d[s, 1], d[s, 2], d[s, 3])
        for k in range(7):
            geo[s, k] = g[k]


@_compiled
def piece_laws(u, springs, coefs, kind, xi, want_k, rotary, table, F, rot_k):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """The laws of the springs and the tape ends in one pass. Springs: their geometry
    (spring_geometries) and the force and, with ``want_k``, stiffness of all members
    (laws.actuator.spring_law_scalar at x = l - l0; coefs (ns, 4) their law_row, kind
    and xi (ns,) their laws' states) into fo, kk. Tape ends: sign M(theta) into F and, with
    ``want_k``, the tangent into rot_k at their dofs (laws.tape.moment_scalar,
    tangent_scalar on ``table`` (r, mo, k), theta = theta0 + sign u[dof]). ``springs``:
    (ends, X0, d, geo, l0, count, fo, kk) as spring_geometries and spring_terms take them;
    ``rotary``: (dof, sign, theta0) (nr,) each."""
    ends, X0, d, geo, l0, count, fo, kk = springs
    spring_geometries(u, ends, X0, d, geo)
    for s in range(kind.size):
        f, kt = spring_law_scalar(law_coefficients(coefs[s]), kind[s], geo[s, 0] - l0[s],
                                  xi[s], want_k)
        fo[s] = count[s] * f
        kk[s] = count[s] * kt if want_k else 0.0
    dof, sign, theta0 = rotary
    r, mo, k = table
    for j in range(dof.size):
        q = dof[j]
        th = theta0[j] + sign[j] * u[q]
        F[q] += sign[j] * moment_scalar(r, mo, k, th)
        if want_k:
            rot_k[q] += tangent_scalar(r, mo, k, th)


@_compiled
def spring_terms(geo, fo, kk, kstat, dofs, flat, diag, want_k, F, Kf):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """Two-point springs (one row each): forces into F and, with ``want_k``, kstat x their
    tangents into the special block Kf (flat). geo (ns, 7): length l, direction (nx, nz)
    and the arms w = R(r) d of the ends (wax, waz, wbx, wbz) (System.spring_geometry); fo,
    kk (ns,): force and stiffness (all members); dofs (ns, 6) the ends' dofs, flat (ns, 36)
    their block in Kf, diag (ns, 2) the end rotations' diagonal there.

    With w_perp = (-wz, wx), the columns of d dvec / d dofs are -e_x, -e_z, -wpa, e_x, e_z,
    wpb: dl = n . those; the tangent kk dl dl^T + (fo / l) jm jm^T (jm the same with the
    normal m = (-nz, nx)) and fo n . d2 dvec / dr2 on the rotations (+wa, -wb)."""
    dl, jm = np.empty(6), np.empty(6)
    for s in range(geo.shape[0]):
        ln, nx, nz, wax, waz, wbx, wbz = (geo[s, 0], geo[s, 1], geo[s, 2], geo[s, 3],
                                          geo[s, 4], geo[s, 5], geo[s, 6])
        f = fo[s]
        dl[0], dl[1], dl[3], dl[4] = -nx, -nz, nx, nz
        dl[2] = -(-nx * waz + nz * wax)
        dl[5] = -nx * wbz + nz * wbx
        for k in range(6):
            F[dofs[s, k]] += f * dl[k]
        if want_k:
            jm[0], jm[1], jm[3], jm[4] = nz, -nx, -nz, nx
            jm[2] = -(nz * waz + nx * wax)
            jm[5] = nz * wbz + nx * wbx
            c1, c2 = kstat * kk[s], kstat * f / ln
            for a in range(6):
                for b in range(6):
                    Kf[flat[s, 6 * a + b]] += c1 * (dl[a] * dl[b]) + c2 * (jm[a] * jm[b])
            Kf[diag[s, 0]] += kstat * f * (nx * wax + nz * waz)
            Kf[diag[s, 1]] -= kstat * f * (nx * wbx + nz * wbz)


@_compiled
def band_matvec(ab, lower, upper, perm, x):
    """A x (original ordering) for the band ab (flat, column-major: ab[j nrow + row]) of
    the permuted matrix A[perm][:, perm] before its factorisation (LAPACK gbsv layout: its
    entry (i, j) at row lower + upper + i - j of column j)."""
    n = x.size
    nrow = ab.size // n
    d = lower + upper
    y = np.zeros(n)
    for j in range(n):
        xj = x[perm[j]]
        for i in range(max(0, j - upper), min(n, j + lower + 1)):
            y[perm[i]] += ab[j * nrow + d + i - j] * xj
    return y


@_compiled
def dense_state(s, h, y0, y1, inert):
    """(u, v, a, lam) at the fraction s of an HHT step of size h between y0 and y1, each
    (u, v, a, lam) (stepper.BeamStep): cubic Hermite in (u, v) on every dof; quintic
    Hermite in (u, v, a) where ``inert`` (the dofs with inertia; none: an empty mask),
    whose cubic ignores a0 (a foot accelerating up after a liftoff dipped below the ground
    within a step); a and lam linear. The expressions of each dof are those of the numpy
    form, in its order."""
    u0, v0, a0, lam0 = y0
    u1, v1, a1, lam1 = y1
    n = u0.size
    u, v = np.empty(n), np.empty(n)
    s2, s3 = s * s, s * s * s
    c0, c1, c2, c3 = 2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * h, 3 * s2 - 2 * s3, (s3 - s2) * h
    d0, d1, d2 = (6 * s2 - 6 * s) / h, 3 * s2 - 4 * s + 1, 3 * s2 - 2 * s
    s4, s5 = s2 * s2, s2 * s3
    q1 = h * (s - 6 * s3 + 8 * s4 - 3 * s5)
    q2 = h * h * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5)
    q3 = 10 * s3 - 15 * s4 + 6 * s5
    q4 = h * (-4 * s3 + 7 * s4 - 3 * s5)
    q5 = h * h * (0.5 * s3 - s4 + 0.5 * s5)
    p0 = (30 * s2 - 60 * s3 + 30 * s4) / h
    p1 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    p2 = h * (s - 4.5 * s2 + 6 * s3 - 2.5 * s4)
    p3 = -12 * s2 + 28 * s3 - 15 * s4
    p4 = h * (1.5 * s2 - 4 * s3 + 2.5 * s4)
    quintic = inert.size == n
    for i in range(n):
        if quintic and inert[i]:
            du = u1[i] - u0[i]
            u[i] = (u0[i] + q1 * v0[i] + q2 * a0[i] + q3 * du + q4 * v1[i] + q5 * a1[i])
            v[i] = p0 * du + p1 * v0[i] + p2 * a0[i] + p3 * v1[i] + p4 * a1[i]
        else:
            u[i] = c0 * u0[i] + c1 * v0[i] + c2 * u1[i] + c3 * v1[i]
            v[i] = d0 * (u0[i] - u1[i]) + d1 * v0[i] + d2 * v1[i]
    r = 1 - s
    return u, v, r * a0 + s * a1, r * lam0 + s * lam1


@_compiled
def point_constraints(u, X0, terms_i, terms_d, pc_start, pc_len, pc_dofs, values, lam,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                      have_lam, scale, kstat, want_k, ns, gval, grad, Kf, F):
    """Point constraints sum_k sign_k (coordinate comp_k of point_k) - value = 0: their
    values into gval[:npc], their gradients into grad (each constraint's dofs from
    pc_start[j], pc_len[j] of them: the pattern's ``pc_dofs``) and, with ``have_lam``, their
    forces G^T lam scale into F and (``want_k``) kstat x their Hessians on the rotations into
    the special block Kf (ns x ns, flat). A term t (rows of terms_i: node, comp, constraint,
    local offset k0 of its node's dofs, the rotation's place in the block; terms_d: the
    point's offset d) adds sign (X0 + u + w)_comp with w = R(r) d."""
    for k in range(grad.size):
        grad[k] = 0.0
    t = 0
    for j in range(values.size):
        gv = -values[j]
        lj = lam[j] * scale if have_lam else 0.0
        o = pc_start[j]
        while t < terms_i.shape[0] and terms_i[t, 2] == j:
            node, comp, k0, si = terms_i[t, 0], terms_i[t, 1], terms_i[t, 3], terms_i[t, 4]
            d0, d1, sign = terms_d[t, 0], terms_d[t, 1], terms_d[t, 2]
            r = u[3 * node + 2]
            c, s = math.cos(r), math.sin(r)
            if comp == 0:
                wc, wpc = c * d0 - s * d1, -(s * d0 + c * d1)
            else:
                wc, wpc = s * d0 + c * d1, c * d0 - s * d1
            gv += sign * (X0[node, comp] + u[3 * node + comp] + wc)
            grad[o + k0 + comp] += sign
            grad[o + k0 + 2] += sign * wpc
            if want_k and lj != 0.0:
                Kf[si * ns + si] += kstat * lj * sign * (-wc)
            t += 1
        gval[j] = gv
    if have_lam and values.size > 0:
        tmp = np.zeros(F.size)             # np.bincount's sum, then added (its order)
        q = 0
        for j in range(values.size):
            lj = lam[j] * scale
            for _ in range(pc_len[j]):
                tmp[pc_dofs[q]] += lj * grad[q]
                q += 1
        for i in range(F.size):
            F[i] += tmp[i]


@_compiled
def hht_predict(u, base, cm, vbase, gh):
    """HHT's accelerations a = (u - base) cm and velocities v = vbase + gh a at the
    iterate u (hht.hht_step), new arrays."""
    a = np.empty(u.size)
    v = np.empty(u.size)
    for i in range(u.size):
        a[i] = (u[i] - base[i]) * cm
        v[i] = vbase[i] + gh * a[i]
    return a, v


@_compiled
def hht_residual(Fi, Fs, aFs, k1, g, scale, perm):
    """The HHT Newton right-hand side -[Fi + k1 Fs + aFs; scale g] (hht.hht_step), in the
    band's order (rhs[perm]: what the banded solve takes)."""
    ndof = Fi.size
    out = np.empty(perm.size)
    for k in range(perm.size):
        i = perm[k]
        out[k] = -(Fi[i] + k1 * Fs[i] + aFs[i]) if i < ndof else -(scale * g[i - ndof])
    return out


@_compiled
def newton_update(u, lam, x, inv, w):
    """The Newton correction dx = x[inv] (x the band-ordered solution) added to u (ndof,)
    and lam in place; returns the correction's size max |dx_u| w, or nan (u and lam left
    as they are) when any entry of dx is not finite."""
    for k in range(x.size):
        if not math.isfinite(x[k]):
            return math.nan
    ndof = u.size
    e = 0.0
    for i in range(ndof):
        d = x[inv[i]]
        u[i] += d
        e = max(e, abs(d) * w[i])
    for j in range(lam.size):
        lam[j] += x[inv[ndof + j]]
    return e


@_compiled
def band_values(vals, diag, mass, dynamic, cm, rot_k, damp, kstat, cv, spec, spec_i,  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
                spec_j, Kx, pc_row, pc_col, grad, lc_row, lc_col, lc_coef, scale, kc):
    """The Newton matrix's values outside the elements' block into vals (Assembly._band):
    the diagonal (offsets ``diag``: mass cm with ``dynamic``, plus kstat x the rotary
    springs' rot_k and, dynamic, cv x damp; rot_k, damp of size 0 when absent), the special
    block Kx[spec_i, spec_j] at ``spec``, the point constraints' gradients (pc_row, pc_col:
    scale and kc scale x grad) and the linear constraints' coefficients (lc_row, lc_col),
    each offset a (start, end) pair."""
    o = diag[0]
    for i in range(mass.size):
        x = mass[i] * cm if dynamic else 0.0
        if rot_k.size:
            x += kstat * (rot_k[i] + cv * damp[i] if damp.size else rot_k[i])
        vals[o + i] = x
    for k in range(spec_i.size):
        vals[spec[0] + k] = Kx[spec_i[k], spec_j[k]]
    ks = kc * scale
    for k in range(pc_row[1] - pc_row[0]):
        vals[pc_row[0] + k] = scale * grad[k]
        vals[pc_col[0] + k] = ks * grad[k]
    for k in range(lc_row[1] - lc_row[0]):
        vals[lc_row[0] + k] = scale * lc_coef[k]
        vals[lc_col[0] + k] = ks * lc_coef[k]


@_compiled
def light_rates(u1, v1, a1, u0, light, u_p, h_p, h):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """The rates of the dofs without inertia (``light``) at the end of an HHT step of size
    h from u0 to u1 (stepper.BeamStepper.try_step): the backward difference
    (u1 - u0) / h, second order with the values u_p one step h_p earlier (size 0: none),
    into v1; their accelerations a1 set to 0."""
    second = u_p.size == light.size
    c = h / (h + h_p) if second else 0.0
    for k in range(light.size):
        i = light[k]
        d1 = (u1[i] - u0[i]) / h
        if second:
            d1 = d1 + c * (d1 - (u0[i] - u_p[k]) / h_p)
        v1[i] = d1
        a1[i] = 0.0


@_compiled
def acceleration_change(a1, a0, massive, massive_rot, arm):
    """The largest change of acceleration over a step on the dofs with inertia: max
    |a1 - a0| on ``massive``, and ``arm`` x that of the rotations ``massive_rot`` (the step
    error's da, stepper.BeamStepper.try_step)."""
    da = 0.0
    for i in massive:
        da = max(da, abs(a1[i] - a0[i]))
    if massive_rot.size:
        dr = 0.0
        for i in massive_rot:
            dr = max(dr, abs(a1[i] - a0[i]))
        da = max(da, arm * dr)
    return da
