"""The beam structure of the cycle model (jumper_sim_node.models.beam.model) with its laws
and what a mode sets on it (no rclpy).

:func:`jumper_sim_node.models.beam.structure.build_structure`'s half model without the
paper's constant M*, and instead: the tape law (jumper_sim_node.laws.tape) as a rotary
spring on each end rotation, theta_b = theta0 - r_b at the bottom, theta_t = theta0 + r_t
at the top (theta0 = pi/2 - alpha, straight leaves); F1 (share ``f1_share_per_half``)
between the tape midpoints and F2 (``f2_springs_per_half``) between the attachment points
with the mode's fractions (jumper_sim_node.laws.actuator; F1 exerts nothing while slack).

A mode (:meth:`BeamRig.set_mode`) sets the fractions, the foot constraint (active in
contact: its multiplier is the ground force), the corner damping (the folds' always, the
structural one of theta's side while F1 is taut: :meth:`BeamRig.set_corner_damping`) and
the feet's friction normals (the ground force of the step's start, lagged). The state of
the model is a :class:`BeamState`."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.laws.actuator import (
    ActuatorLaw,
    Fractions,
    law_row,
    spring_laws,
    spring_state,
)
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.beam.hht import HhtState
from jumper_sim_node.models.beam.parts import RotarySpring, Spring
from jumper_sim_node.models.beam.structure import build_structure, set_friction_normals
from jumper_sim_node.models.structure import Mode


@dataclass(eq=False)
class BeamState:
    """A state of the beam cycle model. ``origin`` = (start state, mode, time) marks a
    dense-output state, refined on demand into ``cache``."""

    t: float
    hs: HhtState               # u, v, a, lam (layout of ``contact``), Fs
    contact: bool
    key: Mode | None           # mode for which a, lam, Fs are consistent
    w_damp: float = 0.0        # J, structural damping (whole structure)
    w_num: float = 0.0         # J, HHT's numerical dissipation (whole structure)
    w_fric: float = 0.0        # J, the feet's friction (whole structure)
    origin: tuple | None = None
    cache: dict = field(default_factory=dict)
    prev: tuple | None = None  # (u of the massless dofs one step back, that step's size)
    prev2: tuple | None = None  # ... two steps back (BeamStepper's Newton start)


class BeamRig:
    """The structure of ``desc`` for ``case`` 'with' | 'without', its laws and modes (see
    the module doc). ``leaf_mass`` (kg on the leaf's inner nodes) and ``corner_inertia``
    (kg m^2 on each corner node) regularise the simplified mass model (beam.model)."""

    def __init__(self, desc: Description, case: str, *, mass_model: str, n_elements,
                 circular: bool, leaf_mass: float, corner_inertia: float):
        self.st = st = build_structure(desc, 'without', mass_model=mass_model,
                                       n_elements=n_elements, gravity=desc.environment.gravity,
                                       circular=circular, tape_plateau=False,
                                       leaf_mass=leaf_mass, corner_inertia=corner_inertia)
        self.sys = sys = st.system
        self.copies = st.copies
        self.tape = tape = tape_spring(desc.tape_law)
        self.actuator = act = ActuatorLaw(desc.actuation.niti, unilateral=(case == 'without'))
        self.rb, self.rt = 3 * st.bottom + 2, 3 * st.top + 2       # the end rotations' dofs
        laws = (tape.moment, tape.tangent, tape.energy, tape.table[:3])
        sys.rotary = [RotarySpring(self.rb, -1.0, st.theta0, *laws, 'tape bottom'),
                      RotarySpring(self.rt, 1.0, st.theta0, *laws, 'tape top')]
        self._fr = Fractions()
        l0, p, a = desc.actuation.niti.unstretched_length, st.points, desc.actuation
        coefs = law_row(act.spring)
        self.f1 = Spring(p['mid_bottom'], p['mid_top'], l0, *spring_laws(act, self._fr, 1),
                         coefs, spring_state(act, self._fr, 1),
                         count=float(a.f1_share_per_half), label='F1')
        self.f2 = Spring(p['attach_bottom'], p['attach_top'], l0,
                         *spring_laws(act, self._fr, 2), coefs,
                         spring_state(act, self._fr, 2),
                         count=float(a.f2_springs_per_half), label='F2')
        sys.springs = [self.f1] + ([self.f2] if self.f2.count > 0 else [])
        self.foot = st.foot_constraints[0]
        self.scale = sys.constraint_scale()
        self.gravity = desc.environment.gravity
        self.m_half = float(np.sum(sys.node_mass)) + sum(am.m for am in sys.attached)
        self.mz_nodes = st.masses_z[1::3]
        self._dofs_by_inertia(leaf_mass, corner_inertia)
        self._damp_c = None                 # (S1 side, S2 side) corner coefficients
        self._damp = {}                     # side -> its damping diagonal

    def _dofs_by_inertia(self, leaf_mass: float, corner_inertia: float):
        """``massive``: the translations with mass (the step error's), ``massive_rot``: the
        end rotations with inertia (in the step error as the foot's displacement),
        ``light``: the dofs without inertia."""
        st, sys = self.st, self.sys
        heavy = sys.node_mass > 0
        if leaf_mass > 0.0:        # the regularising leaf mass: light all the same
            heavy[st.bottom + 1:st.top] = False
        self.massive = np.flatnonzero(np.repeat(heavy, 3) & np.tile([True, True, False],
                                                                    sys.n))
        inert = np.zeros(sys.ndof, dtype=bool)
        inert[self.massive] = True
        if corner_inertia > 0.0:
            inert[[self.rb, self.rt]] = True
            self.massive_rot = np.array([self.rb, self.rt])
        else:
            self.massive_rot = np.zeros(0, dtype=int)
        for am in sys.attached:
            inert[3 * am.point.node:3 * am.point.node + 3] = True
        self.light = np.flatnonzero(~inert)           # dofs without inertia

    # -- mode and layout -----------------------------------------------------------------
    def set_corner_damping(self, c_s1: float, c_s2: float) -> None:
        """The structural damping's corner coefficient on either side (BeamStatics'
        calibration): S1's below the tape's peak rotation, S2's from it on."""
        self._damp_c = (c_s1, c_s2)
        self._damp = {}

    def set_mode(self, mode: Mode, y: BeamState | None = None):
        """The laws of ``mode`` at the state y (None: a static use, where no damping or
        friction force acts): the corner damping, the folds' (desc.losses, always) and the
        structural one (F1 taut) of y's side, and the feet's friction normal forces from y's
        ground force (lagged: the force of the step's start)."""
        self.set_laws(mode)
        fold = self.st.fold_damping                 # always on (desc.losses)
        if mode.f1_slack or self._damp_c is None or y is None:
            self.sys.damp_diag = fold
        else:
            d = self._damping_at(y.hs.u)
            self.sys.damp_diag = d if fold is None else d + fold
        if y is not None:
            set_friction_normals(self.st, y.hs.lam, self.scale, y.contact and mode.contact)

    def set_laws(self, mode: Mode):
        """The part of :meth:`set_mode` a sample reads: the actuators' fractions, F1's
        state, the feet's constraint. The damping and the friction normals stay as they
        are: every computation that applies them sets them first (set_mode)."""
        self._fr.xi1, self._fr.xi2 = float(mode.xi1), float(mode.xi2)
        self._fr.f1_taut = not mode.f1_slack
        self.foot.active = bool(mode.contact)

    def _damping_at(self, u):
        """The corners' viscous coefficient of theta's side (the trailing corner, as the
        engine's tape events): S1's below the tape's peak rotation, S2's from it on."""
        side = int(min(self.corners(u)) >= self.tape.lock_rotation)
        d = self._damp.get(side)
        if d is None:
            d = np.zeros(self.sys.ndof)
            d[self.rb] = d[self.rt] = self._damp_c[side]
            self._damp[side] = d
        return d

    def foot_index(self) -> int:
        """The foot constraint's place among the multipliers in contact."""
        self.foot.active = True
        return self.sys.pattern()['pcs'].index(self.foot)

    def to_layout(self, lam, contact_from: bool, contact_to: bool):
        """The multipliers lam of the contact (or flight) layout in the other one."""
        if contact_from == contact_to:
            return lam
        j = self.foot_index()
        return np.delete(lam, j) if contact_from else np.insert(lam, j, 0.0)

    # -- geometry ------------------------------------------------------------------------
    def corners(self, u) -> tuple:
        """(theta_b, theta_t): the bottom and top corner rotations (rad)."""
        return (self.st.theta0 - float(u[self.rb]), self.st.theta0 + float(u[self.rt]))

    def theta(self, u) -> float:
        """The engine's theta: the trailing corner's rotation (rad)."""
        return min(self.corners(u))

    def lead(self, u) -> tuple:
        """(dof, sign) of the trailing corner (theta's): theta = theta0 + sign u[dof]."""
        th_b, th_t = self.corners(u)
        return (self.rt, 1.0) if th_t <= th_b else (self.rb, -1.0)

    def extension(self, u, sp: Spring) -> float:
        """An actuator spring's extension x = l - l0 (m)."""
        return self.sys.spring_geometry(u, sp)[0] - sp.l0

    # -- states and energies -------------------------------------------------------------
    def rest(self, t, u, lam, contact, key, w_damp=0.0, w_num=0.0, w_fric=0.0) -> BeamState:  # noqa: PLR0917  (a state and its work terms)
        """The state at rest at displacements u with multipliers lam."""
        z = np.zeros(self.sys.ndof)
        return BeamState(t, HhtState(t, u, z, z.copy(), lam, None), contact, key, w_damp,
                         w_num, w_fric=w_fric)

    def energy_half(self, u, v) -> float:
        """Potential and kinetic energy of the half model (J; System.mechanical_energy: one
        compiled call)."""
        return self.sys.mechanical_energy(u, v)
