"""The interface every structure model offers the cycle engine (no rclpy, no numerics).

The cycle engine (:mod:`jumper_sim_node.cycle.engine`) owns time, phases, event location,
the quasistatic projection, the energy ledger and sampling; a model owns its state, its
equations of motion and its integrator. Two models implement it: the pseudo-rigid-body model
(:mod:`jumper_sim_node.models.prb.model`, one degree of freedom theta plus the foot height z) and
the nonlinear beam model (:mod:`jumper_sim_node.models.beam.model`).

Vocabulary (the paper's symbols):

* theta: rotation of the corner pieces from the horizontal (rad), the coordinate the tape
  law, the phases and the events are stated in. For the beam it is the corner rotation of
  its end nodes.
* xi1, xi2: austenite fractions of F1 and F2 (0 cold, 1 hot), held constant by the engine
  over an ``advance`` call.
* contact: both feet on the ground (vertical constraint, free to slide); liftoff when the
  ground force per foot falls through zero, touchdown when the foot height returns to zero.
* f1_slack: F1 exerts no force (the folds outrun it during the snap). Structural damping
  acts only while F1 is taut (the jump itself is undamped, as the paper's model).

A state ``y`` is opaque to the engine: it passes states back to the model that made them.
Energies are of the WHOLE structure (J). The event names a model reports:

* ``('kink', i)``: theta - kinks[i] (tape breakpoints: where the tape law's slope changes);
* ``'x1_zero'``, ``'x2_zero'``: actuator extensions (the NiTi laws' slack points; a segment
  ends there so no step straddles a kink of the force law; no phase change);
* ``'liftoff'``: ground force per foot (contact only);
* ``'touchdown'``: foot height (flight only);
* ``'turnaround'``: theta_dot (the engine asks for it while it waits for the first turning
  point of a snap without a jump);
* ``'first_unlock'`` (models whose two corners can differ): the tape peak's rotation minus
  the LEADING corner's rotation, so that it falls through zero when the first tape unlocks
  (theta is the trailing corner's: its own unlock comes later). The snap starts there.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol

#: rad: no quasistatic projection this close to a tape breakpoint (the engine refuses one
#: whose theta lands there; a model, one whose corners cross or near one: the dynamics take
#: the breakpoint)
KINK_MARGIN = math.radians(0.05)

#: Sample values a model returns from :meth:`StructureModel.sample_values`, in this order.
#: Heights above the ground (m), velocities (m/s), accelerations (m/s^2); lam = ground force
#: per foot (N); per-spring actuator extensions x (m), rates and forces (N); the moment of
#: one tape end and the leaf moment M_ls (N m); ke_vertical of the whole structure (Eq. 16).
SAMPLE_VALUES = ('theta', 'theta_dot', 'theta_ddot', 'z', 'z_dot', 'z_ddot', 'z_bottom',
                 'v_bottom', 'a_bottom', 'z_top', 'v_top', 'a_top', 'z_com', 'v_com', 'a_com',
                 'ke_vertical', 'ground_force_per_foot', 'x1', 'x1_dot', 'f1_force', 'x2',
                 'x2_dot', 'f2_force', 'm_tape', 'm_leaf', 'y_foot', 'y_foot_dot')

#: Keys of :meth:`StructureModel.energies` (whole structure, J).
ENERGY_PARTS = ('strain', 'actuator_elastic', 'kinetic', 'gravity')

#: The physical losses every model reports from :meth:`StructureModel.dissipation` (whole
#: structure, J dissipated so far). A model may add keys of its own (e.g. the beam's
#: 'numerical' HHT dissipation): the engine books every key as its own ledger line
#: ``<key>_dissipated`` and sums them all in the closure.
LOSS_PARTS = ('damping', 'friction')


class Mode(NamedTuple):
    """What the engine holds fixed over an integration segment."""

    contact: bool
    f1_slack: bool
    xi1: float
    xi2: float


class Step(Protocol):
    """One accepted integration step from ``t_old`` to ``t``; ``y`` is the state at ``t``,
    ``h_next`` the step size the integrator proposes next. Calling it at t_old <= t' <= t
    gives the state at t' (dense output, accurate enough to restart from and to locate
    events on)."""

    t_old: float
    t: float
    y: Any
    h_next: float

    def __call__(self, t: float) -> Any: ...


class StructureModel(Protocol):
    """A structure model the cycle engine can run (see the module doc)."""

    name: str                      # 'prb' | 'beam': reported as the model of /jumper/jump
    lock_rotation: float           # tape peak rotation (rad): S1 -> SNAPPING crossing it up
    buckled_rotation: float        # foot of the tape's drop (rad): F1 slack crossing it up
    kinks: tuple                   # tape breakpoints (rad)
    reference_moment: float        # M_lock (N m): scale of the engine's calm test
    damping: float                 # structural damping coefficient while F1 is taut (S2 side)
    damping_s1: float              # ... on the S1 side (theta below lock_rotation)

    def rest_state(self, theta: float) -> Any:
        """At rest in contact with the corners at theta, the rest placed quasistatically."""

    def equilibrium(self, branch: str, xi1: float = 0.0, xi2: float = 0.0) -> Any | None:
        """The stable static equilibrium in contact on ``branch`` 's1' (tape rising branch)
        or 's2' (post-buckled plateau), F1 taut, or None if there is none."""

    def equilibrium_near(self, y: Any, mode: Mode, max_shift: float) -> Any | None:
        """The static equilibrium (contact, at rest, ``mode``'s fractions) reached by
        continuation from y, or None if its theta is more than ``max_shift`` from y's or
        the solve fails. The dissipated work carried in y is kept."""

    def step(self, t: float, y: Any, h: float, t_bound: float, mode: Mode,
             rtol: float) -> Step:
        """One accepted step from (t, y), trying size h, never past t_bound."""

    def event_values(self, y: Any, mode: Mode, turnaround: bool) -> dict:
        """Event name -> value at y (see the module doc for the names)."""

    def theta(self, y: Any) -> float:
        """Corner rotation (rad)."""

    def lift_off(self, y: Any) -> Any:
        """The state y (in contact, ground force zero) as a flight state."""

    def impact(self, y: Any, restitution: float) -> tuple:
        """Touchdown of flight state y: (contact-or-rebound state after, kinetic energy
        lost J, rebounds: bool). Restitution e acts on the feet's vertical velocity."""

    def ground_force(self, y: Any, mode: Mode) -> float:
        """Ground force per foot (N) of a contact state."""

    def energies(self, y: Any, mode: Mode) -> dict:
        """ENERGY_PARTS of y at mode's fractions (F1's elastic energy only if taut)."""

    def dissipation(self, y: Any) -> dict:
        """Work dissipated so far by each loss (J, whole structure), carried in the state:
        at least the LOSS_PARTS keys (0.0 for a loss the model does not have), plus any
        model-specific ones."""

    def f1_energy(self, y: Any, xi1: float) -> float:
        """Elastic energy of the F1 springs at y (J)."""

    def shape(self, y: Any) -> tuple | None:
        """The model's own outline of y for pictures, or None where the pseudo-rigid
        outline of theta is the model's (outline.structure_lines). The beam's: the half
        model's points ((leaf node (x, z)...), corner_b, corner_t, mid_b, mid_t, att_b,
        att_t, foot), each (x, z) in m, x from the symmetry axis, z above the ground
        (outline.beam_lines draws it)."""

    def sample_values(self, y: Any, mode: Mode, at_rest: bool) -> tuple:
        """(values in SAMPLE_VALUES order, inertial generalised force |A thdd + B thd^2|
        (N m: the calm test), kinetic energy of the whole structure J). ``at_rest``: the
        state is held or projected on its equilibrium (velocities and accelerations 0,
        ground force the weight)."""

    def samples_in(self, step: Step, times, mode: Mode, at_rest: bool) -> list:
        """[:meth:`sample_values` of ``step(t)`` for t in ``times``] (the engine's samples
        of a step: a model may compute them from the step without building the states)."""
