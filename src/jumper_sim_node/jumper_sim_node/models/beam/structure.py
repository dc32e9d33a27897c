"""Geometrically nonlinear planar beam model of the snap (Santer Sec. 3.5: the FE rows).

Each leaf spring is a chain of corotational beam elements that represent constant curvature
exactly (:mod:`jumper_sim_node.models.beam.system`); tape halves, corner pieces and feet are
rigid and ride on the leaf's end nodes. Geometry as the PRB model (prb.kinematics, Fig. 4): corner
rotation theta from the horizontal, the tape line through the corner carries the F2
attachment point L1 beyond it and the foot tip L2 beyond it; tape halves of length b/2 end
on the vertical symmetry axis, where they are hinged and loaded by the post-buckled tape
moment M* (energy M* theta per tape half, the paper's "moment applied to the two nodes on
the vertical symmetry axis").

Half model (default): one leaf (node 0 = bottom corner, node N = top corner), bottom and top
tape halves; supports: foot tip on the ground (z = 0, free to slide), both tape midpoints on
the axis (x = 0, free vertically, free to rotate). Full model (``full=True``): both leaves and
both tapes, the two halves of each tape joined by a hinge whose moment acts on the fold
angle; both feet on the ground, both tape midpoints on the axis. It verifies the symmetry
argument (same results).

Masses: 'simplified' (Sec. 3.5, first model): total/4 lumped at each corner, massless leaves;
'distributed' (second model, approximated in a planar beam model): steel density on the leaf
(lumped at the nodes), ``corner_piece`` at each corner node, and the tape mass
``tape_each`` on the rigid tape links (a uniform rod from the corner to the axis, with its
rotary inertia).

Loads: M* at the tape hinges; the cold F2 springs (Eq. 2, jumper_actuation.laws.niti, count per
half ``f2_springs_per_half``) between their attachment points along the deformed line of
action ('with'); F_cold = 0 ('without'); gravity optional (default 0 as in the paper).

The paper-mode snap is :mod:`jumper_sim_node.models.beam.snap`'s. Procedure (as the paper):
assemble with straight leaves (theta = pi/2 - alpha), place quasistatically by rotation
control (Newton, load steps) to ``snap.start_angle``, release at rest, integrate with HHT-
alpha (SAMCEF convention) with Newton on the consistent tangent and automated time steps
(local error estimate of Newmark, h^2 (beta - 1/6) |a_{n+1} - a_n|, relative to the leaf
length <= ``tol``), monitor the foot reaction and stop at the first step after liftoff
(vertical momentum force crossing zero, the criterion of jumper_analysis.metrics.jump). The
samples after the crossing are computed with the feet still held (the reaction turns to
tension); they only bracket the crossing and are flagged ``contact = False``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.laws.actuator import cold_spring_laws, cold_state, law_row
from jumper_sim_node.models.beam.parts import (
    AttachedMass,
    BeamError,
    Friction,
    LinearConstraint,
    Point,
    PointConstraint,
    Spring,
)
from jumper_sim_node.models.beam.system import System
from jumper_sim_node.models.trajectory import vertical_kinetic_energy

__all__ = [
    'DEFAULT_TOL',
    'BeamStructure',
    'build_structure',
    'place_structure',
    'vertical_state',
]

#: Default automated-step tolerance (local displacement error / leaf length); bench_beam.py
#: measures the coarsest tolerance at which the liftoff time moves < 0.1 %.
DEFAULT_TOL = 1e-6
V_SLIP = 1e-4      # m/s, the foot friction's regularised sign (beam.parts.Friction)


@dataclass
class BeamStructure:
    """The assembled jumper and the bookkeeping to read it."""

    system: System
    full: bool
    n_elements: int
    theta0: float                     # corner rotation with straight leaves, rad
    bottom: int                       # node of the (right) bottom corner
    top: int                          # node of the (right) top corner
    points: dict                      # name -> Point (foot, mid_bottom, attach_bottom, ...)
    rotation_constraints: list        # placement constraints (rotation control)
    foot_constraints: list            # z_foot = 0 constraints
    copies: float                     # 2 for the half model (mirror half), 1 for full
    total_mass: float
    corner_mass: float                # total / 4 (Eq. 15)
    masses_z: np.ndarray              # per-dof masses for vertical bookkeeping (3n,)
    leaf_nodes: list                  # node index arrays of each leaf chain
    #: desc.losses.fold_damping on every corner rotation (ndof,), or None (always on: the
    #: system's damp_diag starts as it; beam.model adds the structural damping)
    fold_damping: np.ndarray | None = None

    def theta_bottom(self, u):
        return self.theta0 - u[3 * self.bottom + 2]

    def theta_top(self, u):
        return self.theta0 + u[3 * self.top + 2]


def _mass_model_check(mass_model):
    if mass_model not in ('simplified', 'distributed'):
        raise ValueError(f"mass_model must be 'simplified' or 'distributed', got {mass_model!r}")


def build_structure(desc: Description, case: str = 'without', *, mass_model='simplified',  # noqa: PLR0913  (options by keyword, each with its default)
                    n_elements=None, full=False, gravity=0.0, circular=False,
                    tape_plateau=True, leaf_mass=0.0, corner_inertia=0.0) -> BeamStructure:
    """Assemble the structure with straight leaves. ``tape_plateau=False`` leaves out the
    constant tape moments M* (the cycle model puts the whole tape law on the tape ends
    instead: jumper_sim_node.models.beam.model). ``circular=True`` makes each leaf an
    inextensible circular arc (the 1-DOF model's assumption, for verification): linear
    constraints keep every element's turning angle equal and every element is held on the
    arc (S = 0, eps = 0 as constraints), so the leaf shape is a function of its end
    rotations only. ``leaf_mass`` (kg per leaf, 'simplified' only): lumped evenly on the
    leaf's inner nodes and taken from its two corners, total unchanged (beam.model's
    regularisation of the massless leaf). ``corner_inertia`` (kg m^2): rotary inertia of
    each corner node (beam.model's regularisation of the corner rotations)."""
    if case not in ('with', 'without'):
        raise ValueError(f"case must be 'with' or 'without', got {case!r}")
    _mass_model_check(mass_model)
    ne = int(desc.beam.leaf_elements if n_elements is None else n_elements)
    if ne < 2:
        raise ValueError(f'n_elements must be >= 2, got {ne}')
    a, b = desc.leaf.length, desc.tape.length
    th0 = desc.straight_leaf_angle
    c0, s0 = math.cos(th0), math.sin(th0)
    sides = [1.0, -1.0] if full else [1.0]
    nn = ne + 1
    X0 = np.zeros((nn * len(sides), 2))
    for k, sx in enumerate(sides):
        X0[k * nn:(k + 1) * nn, 0] = sx * 0.5 * b * c0
        X0[k * nn:(k + 1) * nn, 1] = desc.corner.l2 * s0 + np.linspace(0.0, a, nn)
    n1 = np.concatenate([k * nn + np.arange(ne) for k in range(len(sides))])
    n = len(X0)
    node_mass, node_inertia, f_ext = np.zeros(n), np.zeros(n), np.zeros(3 * n)
    attached, points, springs, pcs, rot_cs, foot_cs, lcs = [], {}, [], [], [], [], []
    leaf_nodes = []
    m_star = desc.tape_law.post_buckled_moment
    for k, sx in enumerate(sides):
        nb, nt = k * nn, k * nn + ne
        leaf_nodes.append(np.arange(nb, nt + 1))
        tag = '' if k == 0 else '_left'
        points.update(_side_points(desc, nb, nt, sx, tag))
        if tape_plateau:        # tape moments: theta_b = th0 - sx r_b, theta_t = th0 + sx r_t
            f_ext[3 * nb + 2] += sx * m_star
            f_ext[3 * nt + 2] -= sx * m_star
        _side_constraints(points, k, sx, nb, nt, tag, circular, pcs, foot_cs, rot_cs, lcs)
        # 'without': F_cold = 0, so no spring at all (a zero spring would only couple the
        # two corners in the Newton matrix and double its bandwidth)
        if case == 'with' and desc.actuation.f2_springs_per_half > 0:
            springs.append(Spring(points['attach_bottom' + tag], points['attach_top' + tag],
                                  desc.actuation.niti.unstretched_length,
                                  *cold_spring_laws(desc.actuation.niti),
                                  law_row(desc.actuation.niti), cold_state,
                                  count=float(desc.actuation.f2_springs_per_half),
                                  label='F2' + tag))
        node_inertia[[nb, nt]] += corner_inertia
        _side_masses(desc, mass_model, node_mass, attached, points, nb, nt, sx, tag,
                     leaf_mass)
    f_ext[1::3] -= node_mass * gravity
    EI = desc.leaf.bending_stiffness
    EA = desc.material.youngs_modulus * desc.leaf.thickness * desc.leaf.depth
    system = System(X0, n1, n1 + 1, np.full(len(n1), EA), np.full(len(n1), EI), node_mass,
                    node_inertia, f_ext, attached=attached, springs=springs,
                    pconstraints=pcs, lconstraints=lcs, gravity=gravity, rigid_arcs=circular)
    fold = _losses(desc, system, points, leaf_nodes, full)
    masses_z = system.mass_diag.copy()
    masses_z[0::3] = 0.0
    masses_z[2::3] = 0.0
    copies = 1.0 if full else 2.0
    total = copies * (float(np.sum(node_mass)) + sum(am.m for am in attached))
    return BeamStructure(system=system, full=full, n_elements=ne, theta0=th0, bottom=0,
                         top=ne, points=points, rotation_constraints=rot_cs,
                         foot_constraints=foot_cs, copies=copies,
                         total_mass=total, corner_mass=desc.masses.total / 4.0,
                         masses_z=masses_z, leaf_nodes=leaf_nodes, fold_damping=fold)


def _side_points(desc, nb, nt, sx, tag) -> dict:
    """The named points of one half: tape midpoints, foot, F2 attachments, corners."""
    b, l1, l2 = desc.tape.length, desc.corner.l1, desc.corner.l2
    th0 = desc.straight_leaf_angle
    c0, s0 = math.cos(th0), math.sin(th0)
    return {'mid_bottom' + tag: Point(nb, (-sx * 0.5 * b * c0, 0.5 * b * s0)),
            'foot' + tag: Point(nb, (sx * l2 * c0, -l2 * s0)),
            'attach_bottom' + tag: Point(nb, (sx * l1 * c0, -l1 * s0)),
            'mid_top' + tag: Point(nt, (-sx * 0.5 * b * c0, -0.5 * b * s0)),
            'attach_top' + tag: Point(nt, (sx * l1 * c0, l1 * s0)),
            'corner_bottom' + tag: Point(nb), 'corner_top' + tag: Point(nt)}


def _side_constraints(points, k, sx, nb, nt, tag, circular, pcs, foot_cs, rot_cs, lcs):  # noqa: PLR0913, PLR0917  (one half's parts, from build_structure's loop)
    """One half's supports (the foot on the ground; the right half's tape midpoints on the
    axis, the left half hinged to them), its rotation controls for the placement and, for
    a circular leaf, the constant-curvature constraints; appended to the lists."""
    mid_b, mid_t = points['mid_bottom' + tag], points['mid_top' + tag]
    foot_c = PointConstraint([(points['foot' + tag], 1, 1.0)], 0.0, 'foot z' + tag)
    foot_cs.append(foot_c)
    pcs.append(foot_c)
    if k == 0:
        pcs.append(PointConstraint([(mid_b, 0, 1.0)], 0.0, 'bottom mid x'))
        pcs.append(PointConstraint([(mid_t, 0, 1.0)], 0.0, 'top mid x'))
    else:     # hinges: the left halves share the midpoints of the right halves
        for comp in (0, 1):
            pcs.append(PointConstraint([(mid_b, comp, 1.0), (points['mid_bottom'], comp, -1.0)],
                                       0.0, f'bottom hinge {"xz"[comp]}'))
            pcs.append(PointConstraint([(mid_t, comp, 1.0), (points['mid_top'], comp, -1.0)],
                                       0.0, f'top hinge {"xz"[comp]}'))
    # rotation control for the placement: theta_b = theta_t = theta (value set later)
    rb = LinearConstraint((3 * nb + 2,), (1.0,), 0.0, 'rotation bottom' + tag, active=False)
    rt = LinearConstraint((3 * nt + 2,), (1.0,), 0.0, 'rotation top' + tag, active=False)
    rb.side, rt.side = sx, sx
    rb.which, rt.which = 'bottom', 'top'
    # not where it is redundant (the left bottom body is fixed by the bottom hinge and its
    # foot; a circular leaf fixes its top end)
    for c in ([rb] if k == 0 else []) + ([] if circular else [rt]):
        rot_cs.append(c)
        lcs.append(c)
    if circular:
        for i in range(nb, nt - 1):
            lcs.append(LinearConstraint((3 * i + 2, 3 * i + 5, 3 * i + 8), (1.0, -2.0, 1.0),
                                        0.0, 'constant curvature'))


def _side_masses(desc, mass_model, node_mass, attached, points, nb, nt, sx, tag, leaf_mass):  # noqa: PLR0913, PLR0917  (one half's parts, from build_structure's loop)
    """One half's masses: 'simplified', a quarter of the total at each corner (less the
    regularising ``leaf_mass`` spread on the leaf's inner nodes); 'distributed', the
    leaf's own mass on its nodes, the corner pieces, and each tape half as a rod attached
    to its corner; then the losses' point masses."""
    ne = nt - nb
    if mass_model == 'simplified':
        node_mass[nb] += desc.masses.total / 4.0 - 0.5 * leaf_mass
        node_mass[nt] += desc.masses.total / 4.0 - 0.5 * leaf_mass
        node_mass[nb + 1:nt] += leaf_mass / (ne - 1)
    else:
        m_leaf = desc.masses.leaf_each
        node_mass[nb:nt + 1] += m_leaf / ne
        node_mass[nb] += desc.masses.corner_piece - 0.5 * m_leaf / ne
        node_mass[nt] += desc.masses.corner_piece - 0.5 * m_leaf / ne
        b, th0 = desc.tape.length, desc.straight_leaf_angle
        c0, s0 = math.cos(th0), math.sin(th0)
        m_rod = 0.5 * desc.masses.tape_each
        j_rod = m_rod * (0.5 * b) ** 2 / 12.0
        attached.append(AttachedMass(Point(nb, (-sx * 0.25 * b * c0, 0.25 * b * s0)),
                                     m_rod, j_rod, 'tape bottom' + tag))
        attached.append(AttachedMass(Point(nt, (-sx * 0.25 * b * c0, -0.25 * b * s0)),
                                     m_rod, j_rod, 'tape top' + tag))
    _loss_masses(desc, attached, node_mass, nb, nt, points['mid_bottom' + tag],
                 points['mid_top' + tag], points['attach_bottom' + tag],
                 points['attach_top' + tag], tag)


def _losses(desc, system, points, leaf_nodes, full):
    """The description's fold damping (a viscous moment at each corner; returned, also set
    as the system's damping) and foot friction (Coulomb at each foot, regularised)."""
    fold = None
    if desc.losses.fold_damping > 0.0:
        fold = np.zeros(system.ndof)
        for nodes in leaf_nodes:
            fold[[3 * nodes[0] + 2, 3 * nodes[-1] + 2]] = desc.losses.fold_damping
    system.damp_diag = fold
    if desc.losses.foot_friction > 0.0:
        system.friction = [Friction(points['foot' + tag], desc.losses.foot_friction, V_SLIP)
                           for tag in ([''] + (['_left'] if full else []))]
    return fold


def place_structure(st: BeamStructure, theta: float, *, load_steps: int = 3):
    """Quasistatic rotation control from straight leaves to corner rotation ``theta``;
    returns (u, lam) with the rotation constraints still active. Each load step starts
    Newton from the secant extrapolation of the last two; if one fails, the placement is
    redone with 4 x the load steps (up to 192). The equilibrium reached does not depend on
    the load steps (3 and 10 agree to 1e-16 m at the paper's 5.075 deg)."""
    while True:
        try:
            return _place(st, theta, load_steps)
        except BeamError:
            if load_steps >= 192:
                raise
            load_steps *= 4


def _place(st: BeamStructure, theta: float, load_steps: int):
    sys = st.system
    for c in st.rotation_constraints:
        c.active = True
    u = np.zeros(sys.ndof)
    lam = u_prev = lam_prev = None
    for k in range(1, load_steps + 1):
        th = st.theta0 + (theta - st.theta0) * k / load_steps
        for c in st.rotation_constraints:
            # bottom: theta = th0 - side r ; top: theta = th0 + side r
            sign = 1.0 if c.which == 'bottom' else -1.0
            c.value = sign * (st.theta0 - th) * c.side
        # Newton start: linear extrapolation of the last two load steps (secant predictor)
        u0 = u if u_prev is None else 2.0 * u - u_prev
        lam0 = lam if lam_prev is None else 2.0 * lam - lam_prev
        u_prev, lam_prev = u, lam
        u, lam, _ = sys.solve_static(u0, lam0, where=f' in the placement (load step {k} of '
                                                 f'{load_steps}, theta '
                                                 f'{math.degrees(th):.3f} deg)')
    return u, lam


def set_friction_normals(st: BeamStructure, lam, scale: float, contact: bool = True):
    """Each foot's friction normal force from the foot constraints' multipliers (the ground
    force, >= 0; 0 in flight): the lagged normal of the next step."""
    if not st.system.friction:
        return
    pcs = st.system.active_constraints()[0]          # the multipliers' order
    for fr, c in zip(st.system.friction, st.foot_constraints):
        fr.normal = (max(0.0, -float(lam[pcs.index(c)]) * scale)
                     if contact and c.active else 0.0)


def _loss_masses(desc, attached, node_mass, nb, nt, mid_b, mid_t, att_b, att_t, tag):  # noqa: PLR0913, PLR0917  (one half's parts, from build_structure's loop)
    """desc.losses' point masses on one side, as the PRB geometry has them
    (prb.kinematics.Geometry.from_description): the parasitic masses at the corners and at
    the tapes' mid-spans (half of each on this side: the mid-span is on the axis), and the
    share of each NiTi spring's mass that moves with its ends (F1 ends at the mid-spans, F2
    ends at the attachment points), taken from the corners (total unchanged)."""
    lo, act = desc.losses, desc.actuation
    f1, n2, end = act.f1_share_per_half, act.f2_springs_per_half, lo.spring_end_mass
    node_mass[nb] -= end * (f1 + n2)
    node_mass[nt] -= end * (f1 + n2)
    for point, m, label in ((Point(nt), lo.parasitic_top_corners, 'parasitic top corner'),
                            (Point(nb), lo.parasitic_bottom_corners, 'parasitic bottom corner'),
                            (mid_t, 0.5 * lo.parasitic_top_midspan + f1 * end, 'top mid-span'),
                            (mid_b, 0.5 * lo.parasitic_bottom_midspan + f1 * end,
                             'bottom mid-span'),
                            (att_t, n2 * end, 'F2 top end'), (att_b, n2 * end, 'F2 bottom end')):
        if m > 0.0:
            attached.append(AttachedMass(point, float(m), 0.0, label + tag))


def structure_shape(st: BeamStructure, u):
    """Node coordinates (n, 2) and the rigid points of the deformed structure."""
    sys = st.system
    nodes = sys.X0 + np.column_stack([u[0::3], u[1::3]])
    pts = {name: sys.point_state(u, p)[0] for name, p in st.points.items()}
    return {'nodes': nodes, 'points': pts, 'leaves': [np.asarray(x) for x in st.leaf_nodes],
            'full': st.full}


def vertical_state(st: BeamStructure, U, V, A) -> dict:
    """Heights, vertical velocities and accelerations of the corners and the centre of
    mass, and the vertical kinetic energy (whole structure; its top and bottom corner
    parts) of the states U, V, A (m, ndof), as arrays (m,)."""
    sys = st.system
    b, t = st.bottom, st.top
    mzn = st.masses_z[1::3]
    m_half = float(np.sum(st.masses_z)) + sum(am.m for am in sys.attached)
    Z = sys.X0[:, 1] + U[:, 1::3]
    VZ, AZ = V[:, 1::3], A[:, 1::3]
    num_z, num_v, num_a = Z @ mzn, VZ @ mzn, AZ @ mzn
    ke_nodes = vertical_kinetic_energy(mzn, VZ)
    ke_top = 0.5 * mzn[t] * VZ[:, t] ** 2
    ke_bottom = 0.5 * mzn[b] * VZ[:, b] ** 2
    ke_att = np.zeros(len(U))
    for am in sys.attached:
        i = am.point.node
        pos, w = sys.points(U, am.point)
        om, al = V[:, 3 * i + 2], A[:, 3 * i + 2]
        pvz = V[:, 3 * i + 1] + om * w[0]
        paz = A[:, 3 * i + 1] + al * w[0] - om * om * w[1]
        # vertical KE of a uniform rod: translation of its centre + rotation about it
        wl = np.hypot(w[0], w[1])
        cosang = np.where(wl > 0, w[0] / np.where(wl > 0, wl, 1.0), 1.0)
        k = 0.5 * am.m * pvz ** 2 + 0.5 * am.J * om * om * cosang * cosang
        ke_att = ke_att + k
        if i == t:
            ke_top = ke_top + k
        elif i == b:
            ke_bottom = ke_bottom + k
        num_z = num_z + am.m * pos[1]
        num_v = num_v + am.m * pvz
        num_a = num_a + am.m * paz
    return {
        'z_bottom': Z[:, b], 'v_bottom': VZ[:, b], 'a_bottom': AZ[:, b],
        'z_top': Z[:, t], 'v_top': VZ[:, t], 'a_top': AZ[:, t],
        'z_com': num_z / m_half, 'v_com': num_v / m_half, 'a_com': num_a / m_half,
        'ke_vertical': st.copies * (ke_nodes + ke_att),
        'ke_vertical_top': 2.0 * ke_top,          # both top corners (symmetric structure)
        'ke_vertical_bottom': 2.0 * ke_bottom}


