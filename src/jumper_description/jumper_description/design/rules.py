"""The checks between keys of a design description (the "derived checks"), written once for
one design and for arrays of designs.

Each :class:`Rule` names the key a refusal names, states the rule in words, lists the keys
it reads and tests them with numpy on a mapping ``key path -> value`` in the YAML's units.
A value is a scalar (one design: :func:`first_broken`, which
:mod:`jumper_description.design.description` raises as a DescriptionError) or an array
(many designs at once: :func:`broken`, which the design sweep and the optimiser use to give
a design it cannot build the same reason ``key: rule`` that ``describe`` would print).
The tape law's list keys are read as lists (they are shared by every design of a sweep).
docs/description.md lists every rule with an override that breaks it; a test applies each.

Rules are checked in :data:`RULES`' order; a rule may assume that those before it hold (the
tape law's interpolation assumes strictly increasing rotations).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

Values = Mapping[str, object]


@dataclass(frozen=True)
class Rule:
    key: str                        # the key a refusal names
    text: str                       # the rule, as refusals and docs/description.md state it
    reads: tuple                    # the keys it reads
    holds: Callable                 # values -> bool (or a bool array, one per design)
    detail: Callable | None = None  # values of ONE design -> what it found (for the message)
    where: Callable | None = None   # values of ONE design -> the key's index suffix ('[2]')

    def message(self, v: Values) -> str:
        """The refusal's reason for one design that breaks the rule."""
        return self.text + ('' if self.detail is None else f' ({self.detail(v)})')


def _a(v: Values, key: str):
    """A value as a float array (scalars stay 0-d)."""
    return np.asarray(v[key], dtype=float)


def _leaves_and_pieces_g(v: Values):
    """4 corner pieces + 2 leaves (density x a x t x d), g."""
    leaf = (_a(v, 'material.density_kg_m3') * _a(v, 'leaf_spring.length_mm')
            * _a(v, 'leaf_spring.thickness_mm') * _a(v, 'leaf_spring.depth_mm') * 1e-6)
    return 4.0 * _a(v, 'mass.corner_piece_g') + 2.0 * leaf


def _springs(v: Values):
    """NiTi springs moving mass to their ends in the whole structure: 2 (F1 share + F2)."""
    return 2.0 * (_a(v, 'actuators.f1_share_per_half') + _a(v, 'actuators.f2_springs_per_half'))


def _spring_ends_g(v: Values):
    return (2.0 * _a(v, 'losses.actuator_spring_end_fraction')
            * _a(v, 'losses.actuator_spring_mass_g') * _springs(v))


def _straight_deg(v: Values):
    """The straight-leaf angle 90 - alpha, deg."""
    return 90.0 - _a(v, 'corner.alpha_deg')


def _law(v: Values):
    return (np.asarray(v['tape_law.rotation_deg'], dtype=float),
            np.asarray(v['tape_law.moment_Nmm'], dtype=float))


def _lock_rotation_deg(v: Values) -> float:
    rot, mom = _law(v)
    return float(rot[int(np.argmax(mom))])


def _first_not_increasing(v: Values) -> int:
    rot, _ = _law(v)
    return int(np.argmax(np.diff(rot) <= 0.0)) + 1


def _regain_moment(v: Values) -> float:
    rot, mom = _law(v)
    return float(np.interp(float(v['tape_law.regain_stiffness_deg']), rot, mom))


def _peak_index(v: Values) -> int:
    return int(np.argmax(_law(v)[1]))


def _after_regain(v: Values):
    rot, mom = _law(v)
    return mom[rot >= float(v['tape_law.regain_stiffness_deg'])]


_TAPE = ('tape_law.rotation_deg', 'tape_law.moment_Nmm')
_LOCK, _STAR = 'tape_law.lock_moment_Nmm', 'tape_law.post_buckled_moment_Nmm'
_REGAIN = 'tape_law.regain_stiffness_deg'


def _star_tolerance(v: Values) -> float:
    """|M - M*| allowed where the law must equal M*: 1e-6 of M_lock (float round-off)."""
    return 1e-6 * float(v[_LOCK])


RULES: tuple = (
    Rule('leaf_spring.thickness_mm', 'must be smaller than depth_mm',
         ('leaf_spring.thickness_mm', 'leaf_spring.depth_mm'),
         lambda v: _a(v, 'leaf_spring.thickness_mm') < _a(v, 'leaf_spring.depth_mm')),
    Rule('corner.actuator_offset_L1_mm', 'must be shorter than half the tape length',
         ('corner.actuator_offset_L1_mm', 'tape_spring.length_mm'),
         lambda v: _a(v, 'corner.actuator_offset_L1_mm') < 0.5 * _a(v, 'tape_spring.length_mm'),
         lambda v: f'{float(v["corner.actuator_offset_L1_mm"]):g} mm vs tape length '
                   f'{float(v["tape_spring.length_mm"]):g} mm'),
    Rule('mass.corner_piece_g', '4 corner pieces + 2 leaves leave no mass for the tapes out '
         'of total_g',
         ('mass.corner_piece_g', 'mass.total_g', 'material.density_kg_m3',
          'leaf_spring.length_mm', 'leaf_spring.thickness_mm', 'leaf_spring.depth_mm'),
         lambda v: _leaves_and_pieces_g(v) < _a(v, 'mass.total_g'),
         lambda v: f'{float(_leaves_and_pieces_g(v)):.2f} g of '
                   f'{float(v["mass.total_g"]):.2f} g'),
    Rule(_TAPE[1], 'must have as many values as rotation_deg', _TAPE,
         lambda v: len(v[_TAPE[0]]) == len(v[_TAPE[1]]),
         lambda v: f'{len(v[_TAPE[1]])} values, rotation_deg has {len(v[_TAPE[0]])}'),
    Rule(_TAPE[0], 'rotations must strictly increase (the law must be a single-valued '
         'function of rotation)', (_TAPE[0],),
         lambda v: bool(np.all(np.diff(_law(v)[0]) > 0.0)),
         where=lambda v: f'[{_first_not_increasing(v)}]'),
    Rule(_STAR, 'M* must be below the locking moment', (_STAR, _LOCK),
         lambda v: float(v[_STAR]) < float(v[_LOCK]),
         lambda v: f'M* {float(v[_STAR]):g}, M_lock {float(v[_LOCK]):g} N mm'),
    Rule(_LOCK, 'must equal the peak of moment_Nmm', (_LOCK, _TAPE[1]),
         lambda v: abs(float(np.max(_law(v)[1])) - float(v[_LOCK])) <= _star_tolerance(v),
         lambda v: f'peak {float(np.max(_law(v)[1])):g}, got {float(v[_LOCK]):g}'),
    Rule(_TAPE[1], 'last value must be the post-buckled moment M*', (_TAPE[1], _STAR, _LOCK),
         lambda v: abs(float(_law(v)[1][-1]) - float(v[_STAR])) <= _star_tolerance(v),
         lambda v: f'{float(_law(v)[1][-1]):g} vs M* {float(v[_STAR]):g}'),
    Rule(_TAPE[1], 'moments must be >= 0', (_TAPE[1],),
         lambda v: bool(np.all(_law(v)[1] >= 0.0))),
    Rule(_TAPE[1], 'must rise strictly up to the locking moment', (_TAPE[1],),
         lambda v: bool(np.all(np.diff(_law(v)[1][:_peak_index(v) + 1]) > 0.0))),
    Rule(_REGAIN, 'must lie after the peak and within the table', (_REGAIN,) + _TAPE,
         lambda v: bool(_law(v)[0][_peak_index(v)] < float(v[_REGAIN]) <= _law(v)[0][-1]),
         lambda v: f'peak at {_law(v)[0][_peak_index(v)]:g} deg, table to '
                   f'{_law(v)[0][-1]:g} deg, got {float(v[_REGAIN]):g}'),
    Rule(_REGAIN, 'the law there is not M* (within 5 %)', (_REGAIN, _STAR) + _TAPE,
         lambda v: abs(_regain_moment(v) - float(v[_STAR])) <= 0.05 * float(v[_STAR]) + 1e-9,
         lambda v: f'{_regain_moment(v):.4g} N mm, M* {float(v[_STAR]):g}'),
    Rule(_TAPE[1], 'must not decrease after regain_stiffness_deg (positive stiffness is '
         'regained there)', (_TAPE[1], _REGAIN),
         lambda v: bool(np.all(np.diff(_after_regain(v)) >= 0.0))),
    Rule('actuators.cold_plateau_N', 'cold law is identically zero: set cold_plateau_N or '
         'cold_stiffness_N_per_mm > 0 (use the model switch for the "without reset '
         'actuation" case)', ('actuators.cold_plateau_N', 'actuators.cold_stiffness_N_per_mm'),
         lambda v: (_a(v, 'actuators.cold_plateau_N') > 0.0)
         | (_a(v, 'actuators.cold_stiffness_N_per_mm') > 0.0)),
    Rule('actuators.cold_stiffness_N_per_mm', 'must be below hot_stiffness_N_per_mm (hot '
         'NiTi is stiffer)',
         ('actuators.cold_stiffness_N_per_mm', 'actuators.hot_stiffness_N_per_mm'),
         lambda v: _a(v, 'actuators.cold_stiffness_N_per_mm')
         < _a(v, 'actuators.hot_stiffness_N_per_mm')),
    Rule('snap.start_angle_deg', 'must be below the straight-leaf angle 90 - alpha',
         ('snap.start_angle_deg', 'corner.alpha_deg'),
         lambda v: _a(v, 'snap.start_angle_deg') < _straight_deg(v),
         lambda v: f'{float(_straight_deg(v)):.3f} deg, got '
                   f'{float(v["snap.start_angle_deg"]):.3f} deg'),
    Rule(_TAPE[0], 'the peak moment must lie below the straight-leaf angle 90 - alpha',
         _TAPE + ('corner.alpha_deg',),
         lambda v: _lock_rotation_deg(v) < _straight_deg(v),
         lambda v: f'peak at {_lock_rotation_deg(v):g} deg, straight leaf at '
                   f'{float(_straight_deg(v)):.3f} deg'),
    Rule('losses.actuator_spring_mass_g', 'the springs moving mass to their ends leave no '
         'corner mass out of total_g',
         ('losses.actuator_spring_mass_g', 'losses.actuator_spring_end_fraction',
          'actuators.f1_share_per_half', 'actuators.f2_springs_per_half', 'mass.total_g'),
         lambda v: _spring_ends_g(v) < _a(v, 'mass.total_g'),
         lambda v: f'{float(_springs(v)):g} springs moving {float(_spring_ends_g(v)):.2f} g '
                   f'of {float(v["mass.total_g"]):.2f} g'),
)


def first_broken(v: Values) -> tuple | None:
    """(key with its index, reason) of the first rule one design breaks, or None."""
    for rule in RULES:
        if not bool(np.all(rule.holds(v))):
            return rule.key + ('' if rule.where is None else rule.where(v)), rule.message(v)
    return None


def broken(v: Values, n: int, varied=None) -> np.ndarray:
    """The reason ``key: rule`` of the first rule each of ``n`` designs breaks ('' where
    none), an object array (n,). ``v`` holds arrays (n,) for the varied keys and the shared
    scalars and lists for the others; only the rules reading a key of ``varied`` (default:
    every array-valued key) are evaluated (the others hold for the valid base design)."""
    if varied is None:
        varied = {k for k, x in v.items() if np.ndim(x) and not isinstance(x, (list, tuple))}
    reason = np.full(n, '', dtype=object)
    with np.errstate(all='ignore'):
        for rule in RULES:
            if not set(rule.reads) & set(varied):
                continue
            ok = np.broadcast_to(np.asarray(rule.holds(v), dtype=bool), (n,))
            reason[(reason == '') & ~ok] = f'{rule.key}: {rule.text}'
    return reason


__all__ = ['RULES', 'Rule', 'broken', 'first_broken']
