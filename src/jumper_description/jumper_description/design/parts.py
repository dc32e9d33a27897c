"""The parts of the frozen design description of the bistable jumper, in SI units (m, kg,
s, N, N m, rad): frozen dataclasses and tuples, assembled into one immutable
``Description`` by :mod:`jumper_description.design.description` (``load_description``),
which also re-exports these names."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# ----------------------------------------------------------------------------------------
# The frozen description (SI units).
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    youngs_modulus: float      # Pa
    poisson_ratio: float
    density: float             # kg/m^3


@dataclass(frozen=True)
class LeafSpring:
    length: float              # a, m
    thickness: float           # m
    depth: float               # m
    bending_stiffness_printed: float   # N m^2, as printed in the paper
    bending_stiffness_derived: float   # N m^2, E * depth * thickness^3 / 12
    bending_stiffness_source: str      # 'printed' | 'derived'

    @property
    def bending_stiffness(self) -> float:
        """EI in use, N m^2."""
        if self.bending_stiffness_source == 'derived':
            return self.bending_stiffness_derived
        return self.bending_stiffness_printed

    @property
    def bending_stiffness_difference(self) -> float:
        """(derived - printed) / printed."""
        return self.bending_stiffness_derived / self.bending_stiffness_printed - 1.0


@dataclass(frozen=True)
class TapeSpring:
    length: float              # b, m
    arc_length: float          # m
    radius: float              # m
    subtended_angle: float     # rad (as printed)


@dataclass(frozen=True)
class Corner:
    alpha: float               # rad, angle between tape and leaf
    l1: float                  # m, F2 attachment offset beyond the corner
    l2: float                  # m, foot length


@dataclass(frozen=True)
class Masses:
    total: float               # kg
    corner_piece: float        # kg, detailed model
    leaf_each: float           # kg, rho * a * t * d
    tape_each: float           # kg, what remains of the total for each tape spring

    @property
    def lumped(self) -> float:
        """m of the 1-DOF model: a quarter of the total, kg."""
        return self.total / 4.0


@dataclass(frozen=True)
class TapeLaw:
    """The tape spring law's points: moment (N m) against corner rotation (rad), piecewise
    linear between them. The law itself (moment, stiffness, energy) is evaluated once, by
    jumper_sim_node.laws.tape, for both models and the design tools."""

    rotation: tuple            # rad, strictly increasing
    moment: tuple              # N m
    lock_moment: float         # M_lock, N m
    post_buckled_moment: float  # M*, N m
    regain_stiffness_rotation: float  # rad

    @property
    def lock_rotation(self) -> float:
        """Rotation of the peak moment (onset of buckling), rad."""
        return float(self.rotation[int(np.argmax(self.moment))])


@dataclass(frozen=True)
class NitiSpring:
    """Coefficients of the NiTi spring laws (Eqs. 1-2) in SI; the laws live in
    jumper_actuation."""

    unstretched_length: float  # L0, m
    free_stroke: float         # m
    blocked_force: float       # N
    hot_stiffness: float       # N/m
    cold_plateau: float        # N
    cold_decay: float          # 1/m
    cold_stiffness: float      # N/m
    heating_time_constant: float   # s (assumption)
    cooling_time_constant: float   # s (assumption)


@dataclass(frozen=True)
class Actuation:
    niti: NitiSpring
    f2_springs_per_half: int   # 1 = physically consistent default, 2 = paper's literal Eq. 4
    f1_share_per_half: float   # 0.5: F1 lies on the symmetry axis


@dataclass(frozen=True)
class Snap:
    """Where the paper's snap starts (start 'paper': held there until released)."""

    start_angle: float         # rad, absolute corner rotation at release


@dataclass(frozen=True)
class Environment:
    gravity: float             # m/s^2


@dataclass(frozen=True)
class BeamModel:
    """The nonlinear beam model's discretisation and its numerical damping."""

    hht_alpha: float           # HHT-alpha (0: none, up to 1/3)
    leaf_elements: int         # beam elements per leaf


@dataclass(frozen=True)
class FullCycle:
    """Assumptions of the full cycle beyond the paper (it gives neither)."""

    structural_damping_ratio: float
    touchdown_restitution: float   # vertical coefficient of restitution of the feet


@dataclass(frozen=True)
class Losses:
    """Energy sinks of the physical prototype (Sec. 4.2, Conclusion), all off by default."""

    foot_friction: float           # Coulomb coefficient mu at the feet
    fold_damping: float            # viscous moment per corner fold, N m s/rad (always on)
    parasitic_top_corners: float   # kg at EACH top corner piece
    parasitic_bottom_corners: float    # kg at EACH bottom corner piece
    parasitic_top_midspan: float   # kg, one point mass at the mid-span of the top tape
    parasitic_bottom_midspan: float    # kg, at the mid-span of the bottom tape
    spring_mass: float             # kg of EACH NiTi spring (0: lumped in the corners)
    spring_end_fraction: float     # share of a spring's mass moving with each of its ends

    @property
    def parasitic_total(self) -> float:
        """Parasitic mass added to the structure, kg."""
        return (2.0 * (self.parasitic_top_corners + self.parasitic_bottom_corners)
                + self.parasitic_top_midspan + self.parasitic_bottom_midspan)

    @property
    def spring_end_mass(self) -> float:
        """kg moving with each end of each NiTi spring."""
        return self.spring_end_fraction * self.spring_mass

    @property
    def any(self) -> bool:
        """True when some loss changes the models (spring mass counts only when it moves
        mass to the spring ends)."""
        return (self.foot_friction > 0.0 or self.fold_damping > 0.0 or self.parasitic_total > 0.0
                or self.spring_end_mass > 0.0)


def leaf_turning_angle(alpha, theta):
    """phi = pi - 2 alpha - 2 theta, the leaf's turning angle at corner rotation theta, rad
    (0 = straight leaf); floats or arrays."""
    return math.pi - 2.0 * alpha - 2.0 * theta


def eq15_factor(b, l2):
    """b / (b + 2 L2), Eq. 15's factor from moments about the symmetry point (broadcasts)."""
    return b / (b + 2.0 * l2)
