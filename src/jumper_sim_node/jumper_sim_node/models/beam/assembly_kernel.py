"""The beam system's assembly as one compiled call (integrators.jit): the forces, the
constraint values and the Newton matrix's band of :meth:`Assembly.assemble
<jumper_sim_node.models.beam.assembly.Assembly.assemble>` at (u, lam), every piece in one
pass: the elements, the constant loads, inertia and damping, the springs' and tape ends'
laws, the attached masses, the friction points, the point and linear constraints, the rigid
arcs, and the band's values and packing.

Why one call: each Newton iteration of the cycle assembled through some twenty small
Python functions and compiled calls, and the Python between them cost twice the
arithmetic. The pieces are the kernels of :mod:`jumper_sim_node.models.beam.kernels` (the
element equations of ``corotational``, the laws' plain-float forms) and the loops below
for the attached masses (their exact inertia, see ``system``), friction
(``parts.friction_law``) and the linear constraints; every sum is taken in the order of
the numpy and Python code it replaced, so the results are the same bits.

The pattern's arrays reach the kernel as tuples by piece (``Assembly.pattern``'s
``kernel_plan``: :func:`plan`)."""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.integrators.jit import compile_source, kernel
from jumper_sim_node.models.beam import kernels
from jumper_sim_node.models.beam.corotational import MAP6, SG6
from jumper_sim_node.models.beam.kernels import (
    band_pack,
    band_values,
    element_pass,
    piece_laws,
    point_constraints,
    spring_terms,
)
from jumper_sim_node.models.beam.parts import friction_law

FILES = tuple(sorted(set(kernels.FILES) | set(compile_source(friction_law)) | {__file__}))
_compiled = kernel(FILES)

#: the band offsets' rows of ``plan``'s offsets array (start, end) in the pattern's values
OFFSETS = ('el', 'diag', 'spec', 'pc_row', 'pc_col', 'lc_row', 'lc_col', 'S_row', 'S_col',
           'eps_row', 'eps_col')


def plan(P: dict, elements, X0, rigid_arcs: bool) -> tuple:
    """The pattern P's arrays as :func:`assemble` takes them: (elements, springs, rotary,
    attached, friction, point constraints, linear constraints, band), each a tuple."""
    off = np.zeros((len(OFFSETS), 2), dtype=np.int64)
    for k, name in enumerate(OFFSETS):
        if name in P['off']:
            off[k] = P['off'][name]
    att = P['att_plan']
    fr = P['fric_plan']
    return (
        (elements.nodes, elements.consts, elements.edofs6, X0, bool(rigid_arcs)),
        P['spring_pass'] + (P['spring_coefs'], P['spring_kind'], P['spring_xi'],
                            P['spring_dofs'], P['spring_flat'], P['spring_diag']),
        P['rotary'] + P['rotary_table'],
        (np.array([a[1] for a in att], dtype=np.int64),
         np.array([(a[2], a[3]) for a in att], dtype=float).reshape(len(att), 2),
         np.array([a[0].m for a in att], dtype=float),
         np.array([a[0].J for a in att], dtype=float),
         np.array([a[5] for a in att], dtype=np.int64).reshape(len(att), 3)),
        (np.array([f[1] for f in fr], dtype=np.int64),
         np.array([tuple(f[0].point.d) for f in fr], dtype=float).reshape(len(fr), 2),
         np.array([f[0].mu for f in fr], dtype=float),
         np.array([f[0].v_slip for f in fr], dtype=float),
         P['fric_normal'],
         np.array([f[2] for f in fr], dtype=np.int64).reshape(len(fr), 3)),
        (P['pc_terms_i'], P['pc_terms_d'], P['pc_start'], P['pc_len'], P['pc_dofs'],
         P['pc_values'], P['pc_grad']),
        (P['lc_row'], P['lc_dof'], P['lc_coef'], P['lc_values']),
        (off, P['spec_ij'][0], P['spec_ij'][1], P['flat'], int(P['nvals']),
         int(P['nrow'] * P['ntot']), int(P['ns']), int(P['npl']), int(P['nc'])),
    )


@_compiled
def runtime(flag):
    """``flag`` as a run-time bool. Numba compiles a kernel called from compiled code once
    per combination of literal arguments: the compiled callers pass their constant flags
    through this, so that :func:`assemble` is compiled once (a cold compile of ~10 s each)."""
    return bool(flag)


@_compiled
def add_attached(u, vel, acc, dynamic, grav, att, F, Fi, Kx, want_k, kstat, cm, cv):  # noqa: PLR0913, PLR0917  (plain floats and arrays: compiled by numba)
    """Attached masses: gravity into F and, ``dynamic``, their exact inertia into Fi;
    tangents (kstat x static + inertia) into the special block Kx (ns, ns) with
    ``want_k``. att: (node, offset d (na, 2), m, J, their 3 places in the block)."""
    node, dd, mass, inertia, sis = att
    for k in range(node.size):
        i = node[k]
        d0, d1 = dd[k, 0], dd[k, 1]
        sx_, sz_, sr_ = sis[k, 0], sis[k, 1], sis[k, 2]
        r = u[3 * i + 2]
        c, s = math.cos(r), math.sin(r)
        wx, wz = c * d0 - s * d1, s * d0 + c * d1
        wpx, wpz = -wz, wx
        m = mass[k]
        if grav:
            mg = m * grav
            F[3 * i + 1] += mg
            F[3 * i + 2] += mg * wpz
            if want_k:
                Kx[sr_, sr_] += kstat * mg * (-wz)
        if dynamic:
            om, al = vel[3 * i + 2], acc[3 * i + 2]
            atx, atz = acc[3 * i], acc[3 * i + 1]
            om2 = om * om
            Fi[3 * i] += m * (atx + al * wpx - om2 * wx)
            Fi[3 * i + 1] += m * (atz + al * wpz - om2 * wz)
            ww = wx * wx + wz * wz
            Fi[3 * i + 2] += m * (wpx * atx + wpz * atz) + (m * ww + inertia[k]) * al
            if want_k:
                # d f/d u (via w) + cv d f/d v + cm d f/d a
                kq0 = m * (-al * wx - om2 * wpx) + cv * (-2.0 * m * om * wx) + cm * m * wpx
                kq1 = m * (-al * wz - om2 * wpz) + cv * (-2.0 * m * om * wz) + cm * m * wpz
                cmm = cm * m
                Kx[sx_, sx_] += cmm
                Kx[sz_, sz_] += cmm
                Kx[sx_, sr_] += kq0
                Kx[sz_, sr_] += kq1
                Kx[sr_, sx_] += cmm * wpx
                Kx[sr_, sz_] += cmm * wpz
                Kx[sr_, sr_] += m * (-wx * atx - wz * atz) + cm * (m * ww + inertia[k])


@_compiled
def inertia(u, vel, acc, mass, att):
    """The generalised inertia forces (d/dt dT/dv - dT/du) (ndof,): the lumped masses'
    and the attached masses' exact ones (add_attached's, without gravity)."""
    Fi = mass * acc
    add_attached(u, vel, acc, runtime(True), 0.0, att, np.zeros(u.size), Fi, np.zeros((0, 0)),
                 runtime(False), 0.0, 0.0, 0.0)
    return Fi


@_compiled
def add_friction(u, vel, fric, F, Kx, want_k, kstat, cv):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """Friction forces (resisting: + f, as the viscous C v) into F; with ``want_k`` their
    velocity tangent kstat cv df/dv into Kx (the rotation's lever taken as fixed in u: the
    Newton matrix approximate there, the residual exact). fric: (node, offset d (nf, 2),
    mu, v_slip, normal, places in the block (nf, 3))."""
    node, dd, mu, v_slip, normal, sis = fric
    for k in range(node.size):
        i = node[k]
        f, wpx, _v, slope = friction_law(u[3 * i + 2], vel[3 * i], vel[3 * i + 2], dd[k, 0],
                                         dd[k, 1], mu[k], normal[k], v_slip[k])
        F[3 * i] += f
        F[3 * i + 2] += f * wpx
        if want_k and slope:
            kf = kstat * cv * slope
            sx_, sr_ = sis[k, 0], sis[k, 2]
            Kx[sx_, sx_] += kf
            Kx[sx_, sr_] += kf * wpx
            Kx[sr_, sx_] += kf * wpx
            Kx[sr_, sr_] += kf * wpx * wpx


@_compiled
def linear_constraints(u, lam, have_lam, scale, npc, lcs, gval, F):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """Linear constraints sum_k coef_k u[dof_k] - value: their values into gval[npc:] and,
    with ``have_lam``, their forces G^T lam scale into F (np.bincount's sums, then
    added). lcs: (row, dof, coef (per term), value (per constraint))."""
    row, dof, coef, value = lcs
    nl = value.size
    if nl == 0:
        return
    acc = np.zeros(nl)
    for k in range(row.size):
        acc[row[k]] += coef[k] * u[dof[k]]
    for j in range(nl):
        gval[npc + j] = acc[j] - value[j]
    if have_lam:
        tmp = np.zeros(F.size)
        for k in range(row.size):
            tmp[dof[k]] += (scale * coef[k]) * lam[npc + row[k]]
        for i in range(F.size):
            F[i] += tmp[i]


@_compiled
def arc_band(vals, ex, off, scale, kc):
    """The rigid arcs' rows and columns (S = 0, eps = 0 of every element) into the band's
    values: their gradients (ex rows 2-5 and 6-9, expanded to the 6 dofs) at the offsets
    off rows 7-10 (OFFSETS)."""
    ne = ex.shape[1]
    ks = kc * scale
    for q in range(2):
        r0, c0 = off[7 + 2 * q, 0], off[8 + 2 * q, 0]
        for k in range(6):
            sg = SG6[k]
            row = 2 + 4 * q + MAP6[k]
            for e in range(ne):
                d = ex[row, e] * sg
                vals[r0 + k * ne + e] = scale * d
                vals[c0 + k * ne + e] = ks * d


@_compiled
def arc_multipliers(lam, have_lam, scale, npl, ne, arcs):
    """The rigid arcs' scaled multipliers (2, ne) of S = 0, eps = 0 (zeros without lam;
    (2, 0) without rigid arcs)."""
    if not arcs:
        return np.zeros((2, 0))
    mu = np.zeros((2, ne))
    if have_lam:
        for k in range(2):
            for e in range(ne):
                mu[k, e] = scale * lam[npl + k * ne + e]
    return mu


@_compiled
def add_laws(u, vel, damped, damp, want_k, sp, rot, F):  # noqa: PLR0917  (plain floats and arrays: compiled by numba)
    """The viscous forces C v (``damped``) into F, then the laws of the springs (their
    forces and stiffnesses into the springs' arrays, for kernels.spring_terms) and of the
    tape ends (their moments into F) by kernels.piece_laws. Returns the tape ends'
    diagonal tangent (ndof,) without the damping (size 0 when there is neither or without
    ``want_k``)."""
    ndof = u.size
    if damped:
        for i in range(ndof):
            F[i] += damp[i] * vel[i]
    rot_k = np.zeros(ndof) if want_k and (rot[0].size > 0 or damped) else np.zeros(0)
    if sp[9].size > 0 or rot[0].size > 0:
        piece_laws(u, sp[:8], sp[8], sp[9], sp[10], want_k, rot[:3], rot[3:], F, rot_k)
    return rot_k


@_compiled
def assemble(u, lam, have_lam, vel, acc, dynamic, want_k, kstat, cm, cv, scale, kc,  # noqa: PLR0913, PLR0917  (the assembly's arrays and options, compiled by numba)
             f_ext, mass, damp, grav, plan_):
    """(F static, F inertia (size 0 unless ``dynamic``), constraint values g, the band
    (flat, column-major; size 0 without ``want_k``)) at (u, lam) (Assembly.assemble's
    doc; lam, vel, acc, damp: size 0 when absent)."""
    el, sp, rot, att, fric, pcs, lcs, band = plan_
    nodes, consts, edofs6, X0, arcs = el
    off, spec_i, spec_j, flat, nvals, size, ns, npl, nc = band
    ndof = u.size
    ne = nodes.shape[1]
    F = np.zeros(ndof)
    vals = np.empty(nvals if want_k else 0)
    mu = arc_multipliers(lam, have_lam, scale, npl, ne, arcs)
    ex = element_pass(u, nodes, consts, edofs6, mu, want_k, kstat, F, vals)
    for i in range(ndof):
        F[i] -= f_ext[i]
    Fi = mass * acc if dynamic else np.empty(0)
    damped = dynamic and damp.size > 0
    rot_k = add_laws(u, vel, damped, damp, want_k, sp, rot, F)
    nsp = sp[9].size
    Kx = np.zeros((ns, ns)) if want_k else np.zeros((0, 0))
    Kf = Kx.reshape(Kx.size)
    if nsp > 0:
        spring_terms(sp[3], sp[6], sp[7], kstat, sp[11], sp[12], sp[13], want_k, F, Kf)
    if att[0].size > 0:
        add_attached(u, vel, acc, dynamic, grav, att, F, Fi, Kx, want_k, kstat, cm, cv)
    if dynamic and fric[0].size > 0:
        add_friction(u, vel, fric, F, Kx, want_k, kstat, cv)
    gval = np.empty(nc)
    terms_i, terms_d, pc_start, pc_len, pc_dofs, pc_values, grad = pcs
    point_constraints(u, X0, terms_i, terms_d, pc_start, pc_len, pc_dofs, pc_values, lam,
                      have_lam, scale, kstat, want_k, ns, gval, grad, Kf, F)
    linear_constraints(u, lam, have_lam, scale, pc_values.size, lcs, gval, F)
    if arcs:
        for e in range(ne):
            gval[npl + e] = ex[0, e]
            gval[npl + ne + e] = ex[1, e]
    if not want_k:
        return F, Fi, gval, np.zeros(0)
    # the Newton matrix's values outside the elements' block, then the band (Assembly._band)
    damp_b = damp if damped and rot_k.size > 0 else np.zeros(0)
    band_values(vals, off[1], mass, dynamic, cm, rot_k, damp_b, kstat, cv, off[2], spec_i,
                spec_j, Kx, off[3], off[4], grad, off[5], off[6], lcs[2], scale, kc)
    if arcs:
        arc_band(vals, ex, off, scale, kc)
    return F, Fi, gval, band_pack(flat, vals, size)
