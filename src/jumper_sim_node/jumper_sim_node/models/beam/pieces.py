"""The plans of the few scalar pieces of the beam's Newton system (see
:mod:`jumper_sim_node.models.beam.system`) that :class:`Assembly.pattern
<jumper_sim_node.models.beam.assembly.Assembly.pattern>` builds once per set of active
constraints for the compiled assembly (:mod:`jumper_sim_node.models.beam.assembly_kernel`):
the special dofs' dense block (two-point springs, attached masses, friction points, the
point constraints' Hessians), the springs' arrays, the rotary springs (tape ends) with
their law's table and the point constraints' terms; and the friction power of the ledger.
``P`` is the pattern with its plans of each piece."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.laws.actuator import LAW_FIELDS
from jumper_sim_node.models.beam.parts import BeamError, friction_law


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



def friction_power(sys, u, v) -> float:
    """Power the friction points dissipate at (u, v) with their current normals (W)."""
    ul, vl = u.tolist(), v.tolist()
    out = 0
    for fr in sys.friction:
        i = fr.point.node
        f, _w, vx, _s = friction_law(ul[3 * i + 2], vl[3 * i], vl[3 * i + 2], *fr.point.d,
                                     fr.mu, fr.normal, fr.v_slip)
        out += f * vx
    return out


def point_constraint_plan(pcs, ndof: int, sidx: dict) -> tuple:
    """The point constraints' plan (pc, its dofs: the 3 of each node it touches, its terms
    (node, d0, d1, comp, sign, offset of the node's dofs), their places in the special
    block), and their gradients' rows and columns in the Newton matrix (row ndof + j)."""
    pc_plan, rows, cols = [], [], []
    for j, pc in enumerate(pcs):
        nodes = sorted({t[0].node for t in pc.terms})
        dofs = [3 * i + k for i in nodes for k in range(3)]
        terms = [(pt.node, float(pt.d[0]), float(pt.d[1]), int(comp), float(sign),
                  3 * nodes.index(pt.node)) for (pt, comp, sign) in pc.terms]
        pc_plan.append((pc, dofs, terms, [sidx[d] for d in dofs]))
        rows += [ndof + j] * len(dofs)
        cols += dofs
    return pc_plan, rows, cols


def linear_constraint_arrays(lcs) -> tuple:
    """The linear constraints' terms: (constraint j, dof, coefficient) arrays."""
    rows, dofs, coefs = [], [], []
    for j, lc in enumerate(lcs):
        rows += [j] * len(lc.dofs)
        dofs += [int(x) for x in lc.dofs]
        coefs += [float(x) for x in lc.coefs]
    return (np.array(rows, dtype=int), np.array(dofs, dtype=int),
            np.array(coefs, dtype=float))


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
