"""The few scalar pieces of the beam's Newton system (see
:mod:`jumper_sim_node.models.beam.system`), assembled by
:class:`jumper_sim_node.models.beam.assembly.Assembly` into a small dense block over the
special dofs: two-point springs, attached masses (gravity and inertia), friction points,
rotary springs with the viscous damping, and the constraints (values, gradients, forces
and the point constraints' Hessians). A few pieces, no Python loop over elements or dofs;
the springs' and tape ends' laws are evaluated by one compiled pass on their plain-float
forms (kernels.piece_laws: laws.actuator.spring_law_scalar, laws.tape.moment_scalar).
``P`` is the pattern (Assembly.pattern) with its plans of each piece."""
from __future__ import annotations

import math

import numpy as np

from jumper_sim_node.laws.actuator import LAW_FIELDS
from jumper_sim_node.models.beam import kernels
from jumper_sim_node.models.beam.parts import BeamError, Friction


def special_block(sys, pcs, sidx, ns):
    """The entries of the special nodes' block that some piece touches (a spring: its
    two nodes' dofs; an attached mass or a friction point: its node's; a point
    constraint's Hessian: the rotation dof), so that pieces on different nodes do not
    couple them in the band."""
    blk = np.zeros((ns, ns), dtype=bool)
    for sp in sys.springs:
        si = [sidx[3 * i + k] for i in (sp.a.node, sp.b.node) for k in range(3)]
        blk[np.ix_(si, si)] = True
    for node in ([am.point.node for am in sys.attached]
                 + [fr.point.node for fr in sys.friction]):
        si = [sidx[3 * node + k] for k in range(3)]
        blk[np.ix_(si, si)] = True
    for pc in pcs:
        for t in pc.terms:
            k = sidx[3 * t[0].node + 2]
            blk[k, k] = True
    return blk

def piece_plans(sys, sidx):
    """What assemble needs of each spring, attached mass and friction point: its dofs
    and their places in the special block (a spring's: flat indices into it)."""
    ns = len(sidx)
    spring_plan = []
    for sp in sys.springs:
        ia, ib = sp.a.node, sp.b.node
        dofs = np.array([3 * ia, 3 * ia + 1, 3 * ia + 2, 3 * ib, 3 * ib + 1, 3 * ib + 2])
        si = np.array([sidx[int(x)] for x in dofs])
        flat = (si[:, None] * ns + si[None, :]).ravel()     # the 6 x 6 block in Kx
        spring_plan.append((sp, dofs.tolist(), flat, int(si[2] * (ns + 1)),
                            int(si[5] * (ns + 1))))
    att_plan = []
    for am in sys.attached:
        i = am.point.node
        si = [sidx[3 * i + k] for k in range(3)]
        att_plan.append((am, i, float(am.point.d[0]), float(am.point.d[1]),
                         np.ix_(si, si), si))
    fric_plan = [(fr, fr.point.node, [sidx[3 * fr.point.node + k] for k in range(3)])
                 for fr in sys.friction]
    return spring_plan, att_plan, fric_plan


def spring_arrays(sys, spring_plan) -> dict:
    """The springs' plan as the arrays of kernels.spring_geometries and spring_terms, with
    their work rows."""
    n = len(spring_plan)
    sps = [p[0] for p in spring_plan]
    return {'spring_ends': np.array([(sp.a.node, sp.b.node) for sp in sps],
                                     dtype=np.int64).reshape(n, 2),
                'spring_x0': np.array([tuple(sys.x0_list[sp.a.node]) + tuple(sys.x0_list[sp.b.node])
                                    for sp in sps], dtype=float).reshape(n, 4),
                'spring_d': np.array([tuple(sp.a.d) + tuple(sp.b.d) for sp in sps],
                                  dtype=float).reshape(n, 4),
                'spring_dofs': np.array([p[1] for p in spring_plan], dtype=np.int64).reshape(n, 6),
                'spring_flat': np.array([p[2] for p in spring_plan],
                                     dtype=np.int64).reshape(n, 36),
                'spring_diag': np.array([p[3:5] for p in spring_plan],
                                     dtype=np.int64).reshape(n, 2),
                'spring_geo': np.zeros((n, 7)), 'spring_fo': np.zeros(n), 'spring_kk': np.zeros(n),
                'spring_kdummy': np.zeros(0), 'spring_list': sps,
                'spring_l0': np.array([sp.l0 for sp in sps], dtype=float),
                'spring_count': np.array([sp.count for sp in sps], dtype=float),
                'spring_coefs': np.array([sp.coefficients for sp in sps],
                                         dtype=float).reshape(n, len(LAW_FIELDS)),
                'spring_kind': np.zeros(n, dtype=np.int64), 'spring_xi': np.zeros(n)}


def spring_pass(arrays: dict) -> tuple:
    """The springs' arrays of kernels.piece_laws, in its order."""
    return tuple(arrays['spring_' + k] for k in ('ends', 'x0', 'd', 'geo', 'l0', 'count',
                                                 'fo', 'kk'))



def add_springs(sys, P, u, F, Kx, kstat):
    """Two-point springs: forces into F and kstat x tangent into Kx (or None) by one
    compiled pass (kernels.spring_terms), from the geometry and laws of
    :func:`add_laws`."""
    if not P['spring_plan']:
        return
    geo = P['spring_geo']
    fo, kk = P['spring_fo'], P['spring_kk']
    kernels.spring_terms(geo, fo, kk, float(kstat), P['spring_dofs'], P['spring_flat'],
                         P['spring_diag'], Kx is not None, F,
                         P['spring_kdummy'] if Kx is None else Kx.reshape(-1))


def add_attached(sys, P, ul, vel, acc, F, Fi, Kx, kstat, cm, cv):  # noqa: PLR0913, PLR0917  (the assembly's arrays, passed as the hot loop needs them)
    """Attached masses (scalar): gravity into F and, with ``vel``, inertia into Fi;
    tangents (kstat x static + inertia) into Kx (or None)."""
    dynamic = vel is not None
    vl = vel.tolist() if dynamic else None
    al_ = acc.tolist() if dynamic else None
    grav = sys.gravity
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


def friction_force(fr: Friction, ul, vl):
    """(force along x, lever wpx, v_x, slope of the regularisation or 0) of one point."""
    i = fr.point.node
    d0, d1 = fr.point.d
    c, s = math.cos(ul[3 * i + 2]), math.sin(ul[3 * i + 2])
    wpx = -(s * d0 + c * d1)                       # d x_point / d rotation
    v = vl[3 * i] + vl[3 * i + 2] * wpx
    r = v / fr.v_slip
    f = fr.mu * fr.normal * max(-1.0, min(1.0, r))
    return f, wpx, v, (fr.mu * fr.normal / fr.v_slip if abs(r) < 1.0 else 0.0)


def add_friction(P, ul, vel, F, Kx, kstat, cv):
    """Friction forces (resisting: + f, as the viscous C v) into F; their velocity
    tangent kstat cv df/dv into Kx (the rotation's lever is taken as fixed in u: the
    Newton matrix is then approximate there, the residual exact)."""
    vl = vel.tolist()
    for fr, i, si in P['fric_plan']:
        f, wpx, _v, slope = friction_force(fr, ul, vl)
        F[3 * i] += f
        F[3 * i + 2] += f * wpx
        if Kx is not None and slope:
            k = kstat * cv * slope
            sx_, sr_ = si[0], si[2]
            Kx[sx_, sx_] += k
            Kx[sx_, sr_] += k * wpx
            Kx[sr_, sx_] += k * wpx
            Kx[sr_, sr_] += k * wpx * wpx


def friction_power(sys, u, v) -> float:
    """Power the friction points dissipate at (u, v) with their current normals (W)."""
    ul, vl = u.tolist(), v.tolist()
    return sum(f * vx for f, _w, vx, _s in
               (friction_force(fr, ul, vl) for fr in sys.friction))


def point_constraint_arrays(pc_plan) -> dict:
    """The point constraints' plan as the arrays of kernels.point_constraints."""
    ti, td, start, length = [], [], [], []
    o = 0
    for j, (_pc, dofs, terms, sis) in enumerate(pc_plan):
        for (node, d0, d1, comp, sign, k0) in terms:
            ti.append((node, comp, j, k0, sis[k0 + 2]))
            td.append((d0, d1, sign))
        start.append(o)
        length.append(len(dofs))
        o += len(dofs)
    return {'pc_terms_i': np.array(ti, dtype=np.int64).reshape(-1, 5),
                'pc_terms_d': np.array(td, dtype=float).reshape(-1, 3),
                'pc_start': np.array(start, dtype=np.int64),
                'pc_len': np.array(length, dtype=np.int64), 'pc_grad': np.zeros(o)}


_NONE = np.zeros(0)


def add_constraints(sys, P, u, ul, lam, scale, F, Kx, kstat, extra):  # noqa: PLR0913, PLR0917  (the assembly's arrays, passed as the hot loop needs them)
    """Constraint values g (nc,) and the point constraints' gradients; with ``lam`` their
    forces G^T lam scale into F and the point constraints' Hessians into Kx (the point
    constraints: one compiled pass, kernels.point_constraints)."""
    ne, npl, ndof = len(sys.n1), P['npl'], sys.ndof
    npc = len(P['pcs'])
    gval = np.empty(P['nc'])
    gradcat = P['pc_grad']
    kernels.point_constraints(u, sys.X0, P['pc_terms_i'], P['pc_terms_d'], P['pc_start'],
                              P['pc_len'], P['pc_dofs'],
                              np.array([pc.value for pc in P['pcs']], dtype=float),
                              _NONE if lam is None else lam, lam is not None, float(scale),
                              float(kstat), Kx is not None, P['ns'], gval, gradcat,
                              _NONE if Kx is None else Kx.reshape(-1), F)
    lcs = P['lcs']
    if lcs:
        lc_row, lc_dof, lc_coef = P['lc_row'], P['lc_dof'], P['lc_coef']
        gval[npc:npl] = np.bincount(lc_row, weights=lc_coef * u[lc_dof],
                                    minlength=len(lcs)) - [c.value for c in lcs]
        if lam is not None:
            F += np.bincount(lc_dof, weights=(scale * lc_coef) * lam[npc:npl][lc_row],
                             minlength=ndof)
    if sys.rigid_arcs:
        S, eps, _dS4, _de4 = extra
        gval[npl:npl + ne] = S
        gval[npl + ne:npl + 2 * ne] = eps
    return gval, gradcat


def rotary_arrays(sys) -> dict:
    """The rotary springs (the tape ends) as the arrays of kernels.piece_laws: (dof, sign,
    theta0) and their one law's table."""
    rs = sys.rotary
    tables = {tuple(tuple(float(v) for v in a) for a in r.table) for r in rs}
    if len(tables) > 1:
        raise BeamError('the rotary springs must share one tape law')
    table = tuple(np.array(a, dtype=float) for a in (tables.pop() if tables
                                                      else ((), (), ())))
    return {'rotary': (np.array([r.dof for r in rs], dtype=np.int64),
                       np.array([r.sign for r in rs], dtype=float),
                       np.array([r.theta0 for r in rs], dtype=float)),
            'rotary_table': table}


def add_laws(sys, P, F, u, vel, want_k):
    """In dynamic assembly the viscous forces C v into F; then the laws of the springs
    (their forces and stiffnesses, for :func:`add_springs`) and of the rotary springs
    (their moments into F) by one compiled pass (kernels.piece_laws). Returns the rotary
    springs' diagonal tangent (ndof,) without the damping (None when there is neither or
    ``want_k`` is False)."""
    damp = sys.damp_diag is not None and vel is not None
    if damp:
        F += sys.damp_diag * vel
    k = np.zeros(sys.ndof) if want_k and (sys.rotary or damp) else None
    if not (P['spring_list'] or sys.rotary):
        return k
    kind, xi = P['spring_kind'], P['spring_xi']
    for s, sp in enumerate(P['spring_list']):
        kind[s], xi[s] = sp.state()
    kernels.piece_laws(u, P['spring_pass'], P['spring_coefs'], kind, xi, want_k,
                       P['rotary'], P['rotary_table'], F, _NONE if k is None else k)
    return k
