"""The design keys that the design tools vary, in one table (no rclpy): ``sweep --vary``,
``sweep --model beam`` and ``optimize --vary`` take the same names, map them onto the PRB
batch's design arrays the same way and rebuild a design's description the same way.

Each key has a short name (``alpha_deg``) and the description key it stands for
(``corner.alpha_deg``); its value is in the description's YAML unit.
"""
from __future__ import annotations

import math

DEG = math.pi / 180.0

#: short name -> (description key, target, SI factor); target is a Geometry field,
#: 'start' (snap start angle) or 'f2' (F2 springs per half)
KEYS = {
    'alpha_deg': ('corner.alpha_deg', 'alpha', DEG),
    'l1_mm': ('corner.actuator_offset_L1_mm', 'l1', 1e-3),
    'l2_mm': ('corner.foot_length_L2_mm', 'l2', 1e-3),
    'a_mm': ('leaf_spring.length_mm', 'a', 1e-3),
    'b_mm': ('tape_spring.length_mm', 'b', 1e-3),
    'ei_nmm2': ('leaf_spring.bending_stiffness_Nmm2', 'ei', 1e-6),
    'mass_g': ('mass.total_g', 'm', 1e-3 / 4.0),
    'l0_mm': ('actuators.unstretched_length_mm', 'l0', 1e-3),
    'start_deg': ('snap.start_angle_deg', 'start', DEG),
    'f2_per_half': ('actuators.f2_springs_per_half', 'f2', 1.0),
}
#: keys whose description value is an integer
INTEGER_KEYS = frozenset({'f2_per_half'})
BY_PATH = {v[0]: k for k, v in KEYS.items()}


class UnknownKey(ValueError):
    """A name that is neither a short name nor the description key of one."""


def short_name(key: str) -> str:
    """The short name of a key given by its short name or its description key."""
    key = key.strip()
    short = key if key in KEYS else BY_PATH.get(key)
    if short is None:
        raise UnknownKey(f'{key!r}: not a sweepable key (known: {", ".join(KEYS)}; or their '
                         'description keys)')
    return short


def design_overrides(values: dict, i: int, keys: dict = KEYS) -> tuple:
    """The description overrides (``key.path=value``, YAML units, full precision) that make
    design ``i`` of ``values`` ({short name: array}) out of the base description: what a
    worker, a YAML file or a node needs to rebuild exactly the design the batch evaluated.
    ``ei_nmm2`` is the EI in use, so it also makes the printed EI the one the models use
    (with ``bending_stiffness_source: derived`` the printed value would be ignored)."""
    out = tuple(f'{keys[name][0]}={_yaml_number(name, vals[i])}'
                for name, vals in values.items())
    if 'ei_nmm2' in values:
        out += ('leaf_spring.bending_stiffness_source=printed',)
    return out


def _yaml_number(name: str, value) -> str:
    if name in INTEGER_KEYS:
        return str(int(round(float(value))))
    return repr(float(value))


__all__ = ['BY_PATH', 'DEG', 'INTEGER_KEYS', 'KEYS', 'UnknownKey', 'design_overrides',
           'short_name']
