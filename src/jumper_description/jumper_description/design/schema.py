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

_POS = dict(low=0.0)
_NONNEG = dict(low=0.0, low_open=False)

SCHEMA: dict[str, Any] = {
    'schema_version': Field('int', low=SCHEMA_VERSION, high=SCHEMA_VERSION,
                             low_open=False, high_open=False),
    'name': Field('str'),
    'material': {
        'youngs_modulus_GPa': Field('float', 1e9, **_POS),
        'poisson_ratio': Field('float', low=-1.0, high=0.5),
        'density_kg_m3': Field('float', **_POS),
    },
    'leaf_spring': {
        'length_mm': Field('float', MM, **_POS),
        'thickness_mm': Field('float', MM, **_POS),
        'depth_mm': Field('float', MM, **_POS),
        'bending_stiffness_Nmm2': Field('float', NMM2, **_POS),
        'bending_stiffness_source': Field('str', choices=('printed', 'derived')),
    },
    'tape_spring': {
        'length_mm': Field('float', MM, **_POS),
        'arc_length_mm': Field('float', MM, **_POS),
        'radius_mm': Field('float', MM, **_POS),
        'subtended_angle_deg': Field('float', DEG, low=0.0, high=360.0),
    },
    'corner': {
        'alpha_deg': Field('float', DEG, low=0.0, high=90.0),
        'actuator_offset_L1_mm': Field('float', MM, **_POS),
        'foot_length_L2_mm': Field('float', MM, **_POS),
    },
    'mass': {
        'total_g': Field('float', G, **_POS),
        'corner_piece_g': Field('float', G, **_POS),
    },
    'tape_law': {
        'lock_moment_Nmm': Field('float', NMM, **_POS),
        'post_buckled_moment_Nmm': Field('float', NMM, **_POS),
        'regain_stiffness_deg': Field('float', DEG, low=0.0, high=90.0),
        'rotation_deg': Field('floats', DEG, low=-90.0, high=90.0, low_open=False,
                               high_open=False),
        'moment_Nmm': Field('floats', NMM),
    },
    'actuators': {
        'unstretched_length_mm': Field('float', MM, **_POS),
        'free_stroke_mm': Field('float', MM, **_POS),
        'blocked_force_N': Field('float', **_POS),
        'hot_stiffness_N_per_mm': Field('float', PER_MM, **_POS),
        'cold_plateau_N': Field('float', **_NONNEG),
        'cold_decay_per_mm': Field('float', PER_MM, **_POS),
        'cold_stiffness_N_per_mm': Field('float', PER_MM, **_NONNEG),
        'f2_springs_per_half': Field('int', low=0, high=2, low_open=False, high_open=False),
        'f1_share_per_half': Field('float', low=0.0, high=1.0, high_open=False),
        'heating_time_constant_s': Field('float', **_POS),
        'cooling_time_constant_s': Field('float', **_POS),
    },
    'snap': {
        'start_angle_deg': Field('float', DEG, low=0.0, high=90.0),
    },
    'beam_model': {
        'hht_alpha': Field('float', low=0.0, high=1.0 / 3.0, low_open=False,
                            high_open=False),
        'leaf_elements': Field('int', low=2, high=2000, low_open=False, high_open=False),
    },
    'environment': {
        'gravity_m_s2': Field('float', **_NONNEG),
    },
    'full_cycle': {
        'structural_damping_ratio': Field('float', low=0.0, high=1.0, low_open=False),
        'touchdown_restitution': Field('float', low=0.0, high=1.0, low_open=False,
                                        high_open=False),
    },
    'losses': {
        'foot_friction_coefficient': Field('float', low=0.0, high=5.0, low_open=False,
                                            high_open=False),
        'fold_damping_Nmm_s_per_rad': Field('float', NMM, **_NONNEG),
        'parasitic_mass_top_corners_g': Field('float', G, **_NONNEG),
        'parasitic_mass_bottom_corners_g': Field('float', G, **_NONNEG),
        'parasitic_mass_top_tape_midspan_g': Field('float', G, **_NONNEG),
        'parasitic_mass_bottom_tape_midspan_g': Field('float', G, **_NONNEG),
        'actuator_spring_mass_g': Field('float', G, **_NONNEG),
        'actuator_spring_end_fraction': Field('float', low=0.0, high=0.5, low_open=False,
                                               high_open=False),
    },
}
