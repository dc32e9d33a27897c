"""The nonlinear beam model (jumper_sim_node.models.beam.structure on the beam core,
models.beam.system) as a StructureModel (models.structure) for the cycle engine: the whole
cycle, not only the paper's snap. Composed of its structure with laws and modes
(:class:`~jumper_sim_node.models.beam.rig.BeamRig`), its HHT steps
(:class:`~jumper_sim_node.models.beam.stepper.BeamStepper`), its statics
(:class:`~jumper_sim_node.models.beam.statics.BeamStatics`) and what a state shows
(:class:`~jumper_sim_node.models.beam.outputs.BeamOutputs`); :class:`BeamModel` holds the
events, the liftoff and the impact.

Structure: the half model of beam.structure.build_structure (one leaf of corotational
elements, rigid tape halves, corner pieces and feet on its end nodes; the tape midpoints
held on the symmetry axis), with gravity ``desc.environment.gravity``, the tape law on
each tape end instead of the paper's constant M*, and F1 and F2 at the mode's fractions
(beam.rig).

theta (the engine's coordinate) is the trailing corner rotation min(theta_b, theta_t): the
snap (SNAPPING) starts when both tapes have unlocked and F1 goes slack when both have
buckled, so F1 keeps pulling while one tape is still locked (the top tape, less loaded,
unlocks first; its corner drops and the feet may hop before the snap: a hop in S1). The
tape events ('kink', i) are stated on theta; 'turnaround' on the mean corner rate (the
trailing corner may oscillate during the snap). A quasistatic projection is refused when
either corner comes within KINK_MARGIN of a breakpoint or moves by more than
max_shift (the other tape's breakpoints are not events, so the dynamics take them).

State (:class:`BeamState`): nodal (u, v, a), the constraint multipliers (scaled, see
beam.system), the HHT static force, the mode for which they are consistent, and the works
dissipated so far (whole structure).

Contact (feet down): the foot constraint z = 0 is active (free to slide); its multiplier is
the ground force per foot ('liftoff' event). Flight: the constraint is released; the foot
height is the 'touchdown' event. A change of mode (fractions, F1 slack, contact) is taken
at the step start by :func:`beam.hht.consistent_state` (accelerations and multipliers
consistent with the new law at the same u, v).

Impact (touchdown): an impulse on the constraints (beam.hht.impulse) that sets the feet's
vertical velocity to -e times the one before (e = restitution; plastic below V_STICK:
jumper_sim_node.laws.contact, the PRB model's rule) and keeps the bilateral constraints'
velocities zero; the kinetic energy lost is returned. The feet are first put on the
ground by a rigid vertical shift of the located state (a few nm).

Damping (only while F1 is taut, as the PRB model): viscous moments -c_r r_dot on both end
rotations, c_r = zeta omega (phi^T M phi) / ((phi_rb^2 + phi_rt^2) / 2) / 2 ... chosen so
that the lowest mode (omega, phi) of the linearised cold equilibrium of the corner's side
has damping ratio zeta = desc.full_cycle.structural_damping_ratio: S1's while theta (the
trailing corner) is below the tape's peak rotation, S2's from it on, the same for both
corners (S2's coefficient alone gave S1's lowest mode, mostly leaf bending at 84.5 Hz,
zeta / 10, and the reset rang down for 6 s; a side per corner damped the still locked
corner 10 x while the other swung, and the snap started with a hop). With a circular leaf
(phi_rb = -phi_rt = dtheta) this is the PRB's c = 2 zeta sqrt(K A) on theta, side by side.
``damping`` and ``damping_s1`` are those c (2 c_r).
Its work is integrated by the trapezoidal rule over every step.

Integration: HHT-alpha (desc.beam.hht_alpha) with its automated step size (hht.StepControl:
Newmark's local error estimate h^2 |beta - 1/6| |a_{n+1} - a_n| / leaf length <= tol,
``tol`` default beam.structure.DEFAULT_TOL; the engine's ``rtol`` is not used), dense output and
refinement: models.beam.stepper.

Energy: HHT with alpha > 0 dissipates numerically. Per step, the energy defect
E_n - E_{n+1} - damping work (no other non-conservative force acts within a step) is
carried as ``numerical`` work, its own entry of :meth:`BeamModel.dissipation` (the engine's
ledger line ``numerical_dissipated``).
"""
from __future__ import annotations

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.laws.contact import restitution as impact_restitution
from jumper_sim_node.models.beam.hht import HhtState, impulse
from jumper_sim_node.models.beam.outputs import BeamOutputs
from jumper_sim_node.models.beam.parts import BeamError
from jumper_sim_node.models.beam.rig import BeamRig, BeamState
from jumper_sim_node.models.beam.statics import BeamStatics
from jumper_sim_node.models.beam.stepper import H_MAX, BeamStepper
from jumper_sim_node.models.beam.structure import DEFAULT_TOL
from jumper_sim_node.models.structure import Mode

__all__ = ['BeamError', 'BeamModel', 'BeamState']

LIFT_GAP = 1e-12                    # m, feet above the ground at a liftoff (lift_off)
#: Share of the leaf's mass (desc.masses.leaf_each) lumped on its inner nodes in the
#: simplified mass model (taken from the corners, total unchanged). The massless leaf of
#: the paper's simplified model is a static elastica between its corners; after the landing
#: its corners can drive it over a fold of that elastica (a snap of the leaf alone), where
#: a massless leaf has no motion to follow and HHT's Newton fails. A small mass lets the
#: leaf snap dynamically; its vibrations are far above the structure's modes and
#: HHT's numerical damping takes them (booked as 'numerical' dissipation).
LEAF_MASS_RATIO = 1e-4
#: Rotary inertia of each corner node in the simplified model, as a share of
#: (total / 4) (b / 2)^2. The paper's point masses give a corner rotation no inertia of its
#: own (only through the tape midpoint's constraint, whose lever b/2 sin(theta) vanishes as
#: the tapes flatten): in the reverse snap the top corner then whips towards theta = 0 where
#: its equation of motion is singular. DEVIATION from the paper's simplified model.
CORNER_INERTIA_RATIO = 1e-3


class BeamModel:
    """The beam model of ``desc`` for ``case`` 'with' (cold F2 force, Eq. 2) or 'without'."""

    name = 'beam'

    def __init__(self, desc: Description, case: str = 'with', *, mass_model='simplified',  # noqa: PLR0913  (options by keyword, each with its default)
                 n_elements=None, circular=False, hht_alpha=None, tol=DEFAULT_TOL,
                 h_max=H_MAX, leaf_mass_ratio=None, corner_inertia_ratio=None):
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        self.case, self.desc = case, desc
        regularised = mass_model == 'simplified' and not circular
        if leaf_mass_ratio is None:
            leaf_mass_ratio = LEAF_MASS_RATIO if regularised else 0.0
        self.leaf_mass = float(leaf_mass_ratio) * desc.masses.leaf_each
        if corner_inertia_ratio is None:
            corner_inertia_ratio = CORNER_INERTIA_RATIO if regularised else 0.0
        self.corner_inertia = (float(corner_inertia_ratio) * 0.25 * desc.masses.total
                               * (0.5 * desc.tape.length) ** 2)
        self.rig = rig = BeamRig(desc, case, mass_model=mass_model, n_elements=n_elements,
                                 circular=circular, leaf_mass=self.leaf_mass,
                                 corner_inertia=self.corner_inertia)
        self.st, self.sys = rig.st, rig.sys
        alpha = float(desc.beam.hht_alpha if hht_alpha is None else hht_alpha)
        self.stepper = BeamStepper(rig, alpha=alpha, tol=float(tol), h_max=float(h_max),
                                   lref=desc.leaf.length, corner_arm=desc.corner.l2)
        self.statics = BeamStatics(rig, self.stepper, desc.tape_law)
        self.outputs = BeamOutputs(rig, self.stepper)
        tape = rig.tape
        self.kinks = tape.kinks
        self.lock_rotation = tape.lock_rotation
        self.buckled_rotation = tape.buckled_rotation
        self.reference_moment = tape.lock_moment
        self.restitution = desc.full_cycle.touchdown_restitution
        self.damping = self.damping_s1 = 0.0
        calibrated = self.statics.calibrate_damping(desc.full_cycle.structural_damping_ratio)
        if calibrated is not None:
            (c1, c2), self.outputs.calm_shapes = calibrated
            rig.set_corner_damping(c1, c2)
            self.damping, self.damping_s1 = 2.0 * c2, 2.0 * c1

    # -- states, statics, integration (StructureModel) -----------------------------------
    def rest_state(self, theta: float) -> BeamState:
        """Placed by rotation control at corner rotation theta (cold F2, F1 slack: the
        paper's snap start) and let go: at rest, not in equilibrium."""
        return self.statics.rest_state(theta)

    def equilibrium(self, branch: str, xi1: float = 0.0, xi2: float = 0.0):
        return self.statics.equilibrium(branch, xi1, xi2)

    def equilibrium_near(self, y, mode: Mode, max_shift: float):
        return self.statics.equilibrium_near(y, mode, max_shift)

    def step(self, t: float, y, h: float, t_bound: float, mode: Mode, rtol: float):
        """One accepted HHT step (``rtol`` unused: the step error is ``tol``)."""
        return self.stepper.step(t, y, h, t_bound, mode)

    def theta(self, y) -> float:
        return self.rig.theta(y.hs.u)

    def ground_force(self, y, mode: Mode) -> float:
        """Ground force per foot: minus the foot constraint's multiplier (N)."""
        return self.stepper.ground_force(y, mode)

    # -- what a state shows (StructureModel) ---------------------------------------------
    def energies(self, y, mode: Mode) -> dict:
        return self.outputs.energies(y, mode)

    def dissipation(self, y) -> dict:
        """Structural and fold damping, the feet's friction and HHT's numerical
        dissipation (J)."""
        return self.outputs.dissipation(y)

    def f1_energy(self, y, xi1: float) -> float:
        return self.outputs.f1_energy(y, xi1)

    def shape(self, y) -> tuple:
        return self.outputs.shape(y)

    def sample_values(self, y, mode: Mode, at_rest: bool) -> tuple:
        return self.outputs.sample_values(y, mode, at_rest)

    def samples_in(self, step, times, mode: Mode, at_rest: bool) -> list:
        return self.outputs.samples_in(step, times, mode, at_rest)

    # -- events, liftoff, impact (StructureModel) ----------------------------------------
    def event_values(self, y, mode: Mode, turnaround: bool) -> dict:
        th_b, th_t, x1, x2, z = self.outputs.event_geometry(y.hs.u)
        th = min(th_b, th_t)                           # self.theta(y): the trailing corner
        vals = {('kink', i): th - r for i, r in enumerate(self.kinks)}
        vals['first_unlock'] = self.lock_rotation - max(th_b, th_t)
        if not mode.f1_slack:
            vals['x1_zero'] = x1
        if self.rig.f2.count > 0:
            vals['x2_zero'] = x2
        if mode.contact:
            vals['liftoff'] = self.stepper.contact_force(y, mode)
            if turnaround:       # the mean corner rate: the snap's own turning point
                v = y.hs.v
                vals['turnaround'] = 0.5 * (float(v[self.rig.rt]) - float(v[self.rig.rb]))
        else:
            vals['touchdown'] = z
        return vals

    def lift_off(self, y) -> BeamState:
        """The flight state of y with the feet LIFT_GAP above the ground (a rigid shift of
        picometres: the foot constraint holds them at z = 0 to rounding, and a flight that
        started a hair below the ground would never see its touchdown cross zero)."""
        y = self.stepper.exact(y)
        lam = self.rig.to_layout(y.hs.lam, y.contact, False)
        u = y.hs.u.copy()
        # index-3 HHT holds the feet at z = 0 but leaves their vertical velocity at up to
        # ~5e-5 m/s either way: projected onto the contact constraints (G v = 0; a
        # foot leaving at -5e-5 m/s crossed LIFT_GAP again within 2e-8 s)
        self.rig.foot.active = True
        v, _ = impulse(self.sys, u, y.hs.v, np.zeros(self.sys.pattern()['nc']))
        u[1::3] += LIFT_GAP - float(self.sys.point_state(u, self.st.points['foot'])[0][1])
        hs = HhtState(y.t, u, v, y.hs.a, lam, None)
        return BeamState(y.t, hs, False, None, y.w_damp, y.w_num, w_fric=y.w_fric)

    def impact(self, y, restitution: float) -> tuple:
        y = self.stepper.exact(y)
        sys, foot = self.sys, self.st.points['foot']
        u = y.hs.u.copy()
        u[1::3] -= float(sys.point_state(u, foot)[0][1])      # feet onto the ground
        v = y.hs.v
        v_foot = float(sys.point_kinematics(u, v, y.hs.a, foot)[1][1])
        e = impact_restitution(restitution, v_foot)
        j = self.rig.foot_index()
        target = np.zeros(sys.pattern()['nc'])
        target[j] = -e * v_foot
        v_new, _ = impulse(sys, u, v, target)
        c = self.st.copies
        loss = c * (sys.kinetic_energy(u, v) - sys.kinetic_energy(u, v_new))
        rebounds = e > 0.0 and -e * v_foot > 0.0
        nc = len(target) - (1 if rebounds else 0)
        hs = HhtState(y.t, u, v_new, y.hs.a.copy(), np.zeros(nc), None)
        out = BeamState(y.t, hs, not rebounds, None, y.w_damp, y.w_num, w_fric=y.w_fric)
        return out, float(loss), rebounds
