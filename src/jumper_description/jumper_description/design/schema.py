"""The schema of the design description: every key of the YAML, its type, its SI factor and
its admissible range (in the YAML's units), as :data:`SCHEMA`; read by
:mod:`jumper_description.design.description`, which merges, validates and converts with it."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

SCHEMA_VERSION = 1


# ----------------------------------------------------------------------------------------
# Schema: every key, its type, its SI factor and its admissible range.
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Field:
    kind: str                   # 'float' | 'int' | 'str' | 'floats'
    factor: float = 1.0         # multiply by this to get SI
    low: float | None = None    # admissible range (in YAML units)
    high: float | None = None
    low_open: bool = True       # True: value must be > low; False: >= low
    high_open: bool = True
    choices: tuple = ()


MM = 1e-3
G = 1e-3
DEG = math.pi / 180.0
NMM = 1e-3          # N mm -> N m
NMM2 = 1e-6         # N mm^2 -> N m^2
PER_MM = 1e3        # N/mm -> N/m, 1/mm -> 1/m


def within(low: float, high: float, factor: float = 1.0, **kw) -> Field:
    """A float in the closed range [low, high] (YAML units): every magnitude is bounded on
    both sides, so that no model is fed 1e-300 or 1e300 (docs/description.md gives each
    range's reason)."""
    return Field('float', factor, low=low, high=high, low_open=False, high_open=False, **kw)


def up_to(high: float, factor: float = 1.0) -> Field:
    """A float in [0, high]: a quantity that may be off (0)."""
    return within(0.0, high, factor)


#: an open angle range (0, high) in degrees: the ends are degenerate geometry
def _angle(high: float) -> Field:
    return Field('float', DEG, low=0.0, high=high)


SCHEMA: dict[str, Any] = {
    'schema_version': Field('int', low=SCHEMA_VERSION, high=SCHEMA_VERSION,
                             low_open=False, high_open=False),
    'name': Field('str'),
    'material': {
        'youngs_modulus_GPa': within(1e-3, 1e3, 1e9),
        'poisson_ratio': Field('float', low=-1.0, high=0.5),
        'density_kg_m3': within(10.0, 3e4),
    },
    'leaf_spring': {
        'length_mm': within(1.0, 1e4, MM),
        'thickness_mm': within(1e-3, 1e3, MM),
        'depth_mm': within(1e-2, 1e4, MM),
        'bending_stiffness_Nmm2': within(1.0, 1e9, NMM2),
        'bending_stiffness_source': Field('str', choices=('printed', 'derived')),
    },
    'tape_spring': {
        'length_mm': within(1.0, 1e4, MM),
        'arc_length_mm': within(1e-2, 1e4, MM),
        'radius_mm': within(1e-2, 1e4, MM),
        'subtended_angle_deg': Field('float', DEG, low=0.0, high=360.0),
    },
    'corner': {
        'alpha_deg': _angle(90.0),
        'actuator_offset_L1_mm': within(1e-2, 1e4, MM),
        'foot_length_L2_mm': within(1e-2, 1e4, MM),
    },
    'mass': {
        'total_g': within(0.1, 1e6, G),
        'corner_piece_g': within(1e-3, 1e6, G),
    },
    'tape_law': {
        'lock_moment_Nmm': within(1e-2, 1e7, NMM),
        'post_buckled_moment_Nmm': within(1e-3, 1e7, NMM),
        'regain_stiffness_deg': _angle(90.0),
        'rotation_deg': Field('floats', DEG, low=-90.0, high=90.0, low_open=False,
                               high_open=False),
        'moment_Nmm': Field('floats', NMM, low=-1e7, high=1e7, low_open=False,
                             high_open=False),
    },
    'actuators': {
        'unstretched_length_mm': within(0.1, 1e4, MM),
        'free_stroke_mm': within(0.1, 1e5, MM),
        'blocked_force_N': within(1e-3, 1e6),
        'hot_stiffness_N_per_mm': within(1e-6, 1e3, PER_MM),
        'cold_plateau_N': up_to(1e6),
        'cold_decay_per_mm': within(1e-6, 1e3, PER_MM),
        'cold_stiffness_N_per_mm': up_to(1e3, PER_MM),
        'f2_springs_per_half': Field('int', low=1, high=2, low_open=False, high_open=False),
        'f1_share_per_half': within(1e-2, 1.0),
        'heating_time_constant_s': within(1e-3, 1e4),
        'cooling_time_constant_s': within(1e-3, 1e4),
    },
    'snap': {
        'start_angle_deg': _angle(90.0),
    },
    'beam_model': {
        'hht_alpha': Field('float', low=0.0, high=1.0 / 3.0, low_open=False,
                            high_open=False),
        'leaf_elements': Field('int', low=2, high=400, low_open=False, high_open=False),
    },
    'environment': {
        'gravity_m_s2': within(1e-2, 1e2),
    },
    'full_cycle': {
        'structural_damping_ratio': Field('float', low=0.0, high=1.0, low_open=False),
        'touchdown_restitution': Field('float', low=0.0, high=1.0, low_open=False,
                                        high_open=False),
    },
    'losses': {
        'foot_friction_coefficient': up_to(5.0),
        'fold_damping_Nmm_s_per_rad': up_to(1e4, NMM),
        'parasitic_mass_top_corners_g': up_to(1e6, G),
        'parasitic_mass_bottom_corners_g': up_to(1e6, G),
        'parasitic_mass_top_tape_midspan_g': up_to(1e6, G),
        'parasitic_mass_bottom_tape_midspan_g': up_to(1e6, G),
        'actuator_spring_mass_g': up_to(1e6, G),
        'actuator_spring_end_fraction': up_to(0.5),
    },
}
