"""Planar geometrically nonlinear beam core: corotational elements, rigid attachments,
rotary springs, viscous damping, constraints with Lagrange multipliers, a banded Newton
solver and statics (HHT-alpha in :mod:`jumper_sim_node.models.beam.hht`). :class:`System` is
the structure's data, its points and energies; it is composed of the elements
(:mod:`jumper_sim_node.models.beam.elements`: geometry, strains, the element kernel) and its
Newton matrix (:mod:`jumper_sim_node.models.beam.assembly`: pattern, assembly and solves;
the scalar pieces in :mod:`jumper_sim_node.models.beam.pieces`). The parts attached to the
elements are in :mod:`jumper_sim_node.models.beam.parts`.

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

from dataclasses import dataclass, field

import numpy as np

from jumper_sim_node.models.beam import observe, pieces
from jumper_sim_node.models.beam.assembly import Assembly
from jumper_sim_node.models.beam.elements import Elements
from jumper_sim_node.models.beam.parts import Point, two_point_geometry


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
        self.elements = Elements(self.X0, self.n1, self.n2, self.EA, self.EI)
        self.L = self.elements.L
        self.edofs = self.elements.edofs
        self.mass_diag = np.zeros(self.ndof)
        self.mass_diag[0::3] = self.node_mass
        self.mass_diag[1::3] = self.node_mass
        self.mass_diag[2::3] = self.node_inertia
        self.x0_list = self.X0.tolist()
        #: Newton's convergence weights of the displacements: |du| / (lref, lref, 1)
        self.du_weights = np.tile([1.0 / self.length_scale(), 1.0 / self.length_scale(),
                                   1.0], self.n)
        self.assembly = Assembly(self)
        self._observed = None

    # ---------------------------------------------------------------- the Newton matrix
    def pattern(self) -> dict:
        """The Newton matrix's pattern for the active constraints (Assembly.pattern): its
        ``nc`` multipliers in the order ``pcs`` (point constraints) then ``lcs``."""
        return self.assembly.pattern()

    def assemble(self, u, lam, **kw):
        """Forces and Newton matrix at (u, lam) (Assembly.assemble)."""
        return self.assembly.assemble(u, lam, **kw)

    def solve(self, ab, P, rhs):
        """The band system of :meth:`assemble` (Assembly.solve)."""
        return self.assembly.solve(ab, P, rhs)

    def solve_band(self, ab, P, rhs_band):
        """The same in the band's order (Assembly.solve_band)."""
        return self.assembly.solve_band(ab, P, rhs_band)

    def solve_static(self, u0, lam0=None, **kw):
        """Static equilibrium by Newton from (u0, lam0) (Assembly.solve_static)."""
        return self.assembly.solve_static(u0, lam0, **kw)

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
        """(position, w, w_perp) of a point: p = X + u + w, w = R(r) d, w_perp = dw/dr
        (observe.point_position on Python floats)."""
        i = p.node
        x, z, r = u[3 * i:3 * i + 3].tolist()
        px, pz, wx, wz = observe.point_position(x, z, r, *self.x0_list[i], *p.d)
        return np.array([px, pz]), np.array([wx, wz]), np.array([-wz, wx])

    def point_position(self, u, p: Point) -> tuple:
        """(px, pz) of a point (point_state's position, as floats)."""
        i = p.node
        x, z, r = u[3 * i:3 * i + 3].tolist()
        return observe.point_position(x, z, r, *self.x0_list[i], *p.d)[:2]

    def point_kinematics(self, u, v, a, p: Point):
        """(position, velocity, acceleration) of an attached point (observe.point_motion)."""
        px, pz, vx, vz, ax, az = observe.point_motion(u, v, a, p.node, *self.x0_list[p.node],
                                                      *p.d)
        return np.array([px, pz]), np.array([vx, vz]), np.array([ax, az])

    def spring_geometry(self, u, sp) -> tuple:
        """A two-point spring at the displacements u (ndof,): its length l, direction
        (nx, nz) and the attachment arms w = R(r) d of its ends, (l, nx, nz, wax, waz, wbx,
        wbz). On Python floats: the springs' scalar code (assembly, energy, rates) costs
        half the instructions it does with small arrays."""
        ia, ib = sp.a.node, sp.b.node
        xa, za, ra = u[3 * ia:3 * ia + 3].tolist()
        xb, zb, rb = u[3 * ib:3 * ib + 3].tolist()
        (Xa, Za), (Xb, Zb) = self.x0_list[ia], self.x0_list[ib]
        return two_point_geometry(xa, za, ra, xb, zb, rb, Xa, Za, Xb, Zb, *sp.a.d, *sp.b.d)

    def friction_power(self, u, v) -> float:
        """Power the friction points dissipate at (u, v) with their current normals (W)."""
        return pieces.friction_power(self, u, v)

    # ---------------------------------------------------------------- elements
    def strain_energy(self, u):
        """Strain energy of the elements, J (u: (ndof,) -> float, (m, ndof) -> (m,))."""
        return self.elements.strain_energy(u)

    def element_force_tangent(self, u, want_k=True, mu=None):
        """The elements' forces (ne, 6) and tangents (ne, 6, 6) (Elements.force_tangent)."""
        return self.elements.force_tangent(u, want_k, mu)

    def points(self, u, p: Point):
        """Position (2, m) and w = R(r) d (2, m) of a point in the states u (m, ndof)."""
        i = p.node
        r = u[:, 3 * i + 2]
        c, s = np.cos(r), np.sin(r)
        w = np.array([c * p.d[0] - s * p.d[1], s * p.d[0] + c * p.d[1]])
        return self.X0[i][:, None] + u[:, 3 * i:3 * i + 2].T + w, w

    def observed(self) -> observe.ObservedParts:
        """The springs, tape ends and attached masses as the compiled energies read them
        (observe.ObservedParts), rebuilt when their lists change (cached on them, as the
        assembly's pattern on the constraints')."""
        key = (id(self.springs), len(self.springs), id(self.rotary), len(self.rotary),
               id(self.attached), len(self.attached))
        parts = self._observed
        if parts is None or parts.key != key:
            parts = self._observed = observe.ObservedParts(self, key)
        return parts

    def potential_energy(self, u):
        """Strain + springs + constant loads + gravity of attached masses + rotary springs,
        J (u: (ndof,) -> float, or (m, ndof) -> (m,); observe.potential_energy, one
        compiled call a state)."""
        u = np.ascontiguousarray(u, dtype=float)
        if u.ndim > 1:
            return np.array([self.potential_energy(x) for x in u])
        p = self.observed()
        kind, xi = p.laws(self.springs)
        return observe.potential_energy(u, p.elements, self.f_ext, p.springs, kind, xi,
                                        p.rotary, p.table, p.attached, self.gravity)

    def kinetic_energy(self, u, vel):
        """Kinetic energy, J (u, vel: (ndof,) -> float, or (m, ndof) -> (m,);
        observe.kinetic_energy)."""
        u = np.ascontiguousarray(u, dtype=float)
        vel = np.ascontiguousarray(vel, dtype=float)
        if u.ndim > 1:
            return np.array([self.kinetic_energy(x, w) for x, w in zip(u, vel)])
        return observe.kinetic_energy(u, vel, self.mass_diag, self.observed().attached)

    def mechanical_energy(self, u, vel) -> float:
        """potential_energy + kinetic_energy of one state (ndof,), J: one compiled call
        (observe.half_energy)."""
        u = np.ascontiguousarray(u, dtype=float)
        return observe.half_energy(u, np.ascontiguousarray(vel, dtype=float),
                                   *self.energy_arguments())

    def energy_arguments(self) -> tuple:
        """observe.half_energy's arguments after (u, v): the parts as the compiled energies
        read them, the springs' law states now (the stepper's ledger asks it every step,
        with its step's other books: observe.step_books)."""
        p = self.observed()
        kind, xi = p.laws(self.springs)
        return (p.elements, self.f_ext, p.springs, kind, xi, p.rotary, p.table, p.attached,
                self.gravity, self.mass_diag)

    def constraint_scale(self):
        return float(np.max(self.EA / self.L))

    def length_scale(self):
        return float(np.sum(self.L))
