"""Load, validate and freeze the design description of the bistable jumper.

The YAML names its units in its keys (``length_mm``, ``moment_Nmm``); the objects built here
hold SI values only (m, kg, s, N, N m, rad). One :class:`Description` flows through every
model, node and analysis; it is immutable (frozen dataclasses, tuples; the classes are in
:mod:`jumper_description.design.parts` and re-exported here). Every key's type, SI factor and range
is in :mod:`jumper_description.design.schema`.

``load_description(path=None, overrides=None)`` reads the default design
(``config/santer2010.yaml``, from the installed share directory or the source checkout),
deep-merges a partial YAML file given as ``path`` on top of it, then applies ``overrides``
(``{'corner.alpha_deg': 50}`` or ``['corner.alpha_deg=50']``), and validates the result. Every
problem raises :class:`DescriptionError` naming the key path and the reason. YAML (files and
``--set`` values) is read by :mod:`jumper_description.design.yaml_safe`: bounded in size, depth and
node count, no aliases, no duplicate keys, UTF-8 only; its refusals are DescriptionErrors too.
"""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from jumper_description.design import yaml_safe
from jumper_description.design.parts import (  # noqa: F401
    Actuation,
    BeamModel,
    Corner,
    Description,
    Environment,
    FullCycle,
    LeafSpring,
    Losses,
    Masses,
    Material,
    NitiSpring,
    Snap,
    TapeLaw,
    TapeSpring,
    eq15_factor,
    leaf_turning_angle,
)
from jumper_description.design.schema import DEG, NMM, SCHEMA, _Field
from jumper_description.design.yaml_safe import shown, shown_key, shown_path

PACKAGE = 'jumper_description'
DEFAULT_FILE = 'santer2010.yaml'


class DescriptionError(ValueError):
    """A design description that cannot be used; the message names the key path."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f'{shown_key(key)}: {reason}' if key else reason)


# ----------------------------------------------------------------------------------------
# Loading.
# ----------------------------------------------------------------------------------------
def default_description_path() -> Path:
    """The default YAML: installed share directory first, then the source checkout."""
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory(PACKAGE)) / 'config' / DEFAULT_FILE
        if share.is_file():
            return share
    except Exception:  # noqa: BLE001 - not installed / no ament index: use the source tree
        pass
    here = Path(__file__).resolve().parents[1]           # the package: <pkg>/design/..
    # source checkout: src/<pkg>/<pkg>/ -> src/<pkg>/config;
    # install prefix: <prefix>/lib/pythonX.Y/site-packages/<pkg>/ -> <prefix>/share/<pkg>/config
    candidates = [here.parent / 'config' / DEFAULT_FILE]
    if len(here.parents) > 3:
        candidates.append(here.parents[3] / 'share' / PACKAGE / 'config' / DEFAULT_FILE)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise DescriptionError('', f'default description {DEFAULT_FILE} not found '
                               f'(neither installed share/{PACKAGE}/config nor source tree)')


def _read_yaml(path: Path) -> dict:
    name = shown_path(path)
    try:
        data = yaml_safe.read_file(path)
    except OSError as exc:
        raise DescriptionError('', f'cannot read description file {name}: '
                                   f'{exc.strerror or exc}') from None
    except yaml_safe.YamlError as exc:
        raise DescriptionError('', f'{name}: {exc}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise DescriptionError('', f'{name}: top level must be a mapping of sections')
    return data


def _merge(base: dict, top: Mapping, schema: Mapping, prefix: str = '') -> dict:
    out = copy.deepcopy(base)
    for key, value in top.items():
        path = f'{prefix}{key}'
        if not isinstance(key, str) or key not in schema:
            raise DescriptionError(path, f'unknown key (known: {", ".join(sorted(schema))})')
        sub = schema[key]
        if isinstance(sub, dict):
            if not isinstance(value, Mapping):
                raise DescriptionError(path, 'must be a mapping of keys')
            out[key] = _merge(out.get(key, {}) if isinstance(out.get(key), dict) else {},
                              value, sub, path + '.')
        else:
            out[key] = value
    return out


def _depth(schema: Mapping) -> int:
    return 1 + max((_depth(v) for v in schema.values() if isinstance(v, dict)), default=0)


_SCHEMA_DEPTH = _depth(SCHEMA)


def parse_overrides(overrides) -> dict:
    """``['a.b=1', ...]`` or ``{'a.b': 1}`` -> nested dict. Values are parsed as YAML."""
    if overrides is None:
        return {}
    if isinstance(overrides, Mapping):
        items = list(overrides.items())
    else:
        items = []
        for text in overrides:
            if not isinstance(text, str) or '=' not in text:
                raise DescriptionError(str(text), 'override must look like key.path=value')
            key, _, value = text.partition('=')
            try:
                parsed = yaml_safe.load_text(value) if value.strip() else None
            except yaml_safe.YamlError as exc:
                raise DescriptionError(key.strip(), f'value {shown(value)}: {exc}') from None
            items.append((key.strip(), parsed))
    nested: dict = {}
    for key, value in items:
        parts = str(key).split('.')
        if not all(parts):
            raise DescriptionError(str(key), 'empty key path in override')
        node = nested
        for part in parts[:-1]:
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise DescriptionError(str(key), 'conflicting overrides')
            node = nxt
        node[parts[-1]] = value
        if len(parts) > _SCHEMA_DEPTH:
            raise DescriptionError(str(key), f'{len(parts)} parts: description keys have at '
                                             f'most {_SCHEMA_DEPTH} (section.key)')
    return nested


def load_description(path=None, overrides=None) -> Description:
    """The default design, with a partial YAML ``path`` and ``overrides`` applied on top."""
    default = default_description_path()
    base = _read_yaml(default)
    sources = [str(default)]
    if path is not None and Path(path).resolve() != default.resolve():
        base = _merge(base, _read_yaml(Path(path)), SCHEMA)
        sources.append(str(path))
    if overrides:
        sources.append('overrides: ' + ', '.join(
            f'{k}={v}' for k, v in _flatten(parse_overrides(overrides))))
    return build_description(base, overrides, source=' + '.join(sources))


def _flatten(tree: Mapping, prefix: str = '') -> Iterable[tuple[str, Any]]:
    for key, value in tree.items():
        if isinstance(value, Mapping):
            yield from _flatten(value, f'{prefix}{key}.')
        else:
            yield f'{prefix}{key}', value


# ----------------------------------------------------------------------------------------
# Validation and conversion.
# ----------------------------------------------------------------------------------------
def _check_number(path: str, value, spec: _Field):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DescriptionError(path, f'must be a number, got {type(value).__name__} {shown(value)}')
    if not math.isfinite(value):
        raise DescriptionError(path, f'must be finite, got {shown(value)}')
    if spec.low is not None:
        bad = value <= spec.low if spec.low_open else value < spec.low
        if bad:
            op = '>' if spec.low_open else '>='
            raise DescriptionError(path, f'must be {op} {spec.low:g}, got {value!r}')
    if spec.high is not None:
        bad = value >= spec.high if spec.high_open else value > spec.high
        if bad:
            op = '<' if spec.high_open else '<='
            raise DescriptionError(path, f'must be {op} {spec.high:g}, got {value!r}')
    return float(value)


def _check_field(path: str, value, spec: _Field):
    if spec.kind == 'str':
        if not isinstance(value, str) or not value:
            raise DescriptionError(path, f'must be a non-empty string, got {shown(value)}')
        if spec.choices and value not in spec.choices:
            raise DescriptionError(path, f'must be one of {", ".join(spec.choices)}, '
                                         f'got {shown(value)}')
        return value
    if spec.kind == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise DescriptionError(path, f'must be an integer, got {shown(value)}')
        _check_number(path, value, spec)
        return int(value)
    if spec.kind == 'float':
        return _check_number(path, value, spec)
    if spec.kind == 'floats':
        if not isinstance(value, (list, tuple)) or len(value) < 2:
            raise DescriptionError(path, 'must be a list of at least two numbers')
        return tuple(_check_number(f'{path}[{i}]', v, spec) for i, v in enumerate(value))
    raise AssertionError(spec.kind)


def _validated_tree(tree: Mapping, schema: Mapping, prefix: str = '') -> dict:
    out = {}
    for key, sub in schema.items():
        path = f'{prefix}{key}'
        if key not in tree:
            raise DescriptionError(path, 'missing key')
        if isinstance(sub, dict):
            if not isinstance(tree[key], Mapping):
                raise DescriptionError(path, 'must be a mapping of keys')
            out[key] = _validated_tree(tree[key], sub, path + '.')
        else:
            out[key] = _check_field(path, tree[key], sub)
    for key in tree:
        if key not in schema:
            raise DescriptionError(f'{prefix}{key}',
                                   f'unknown key (known: {", ".join(sorted(schema))})')
    return out


def _si(tree: Mapping, section: str, key: str):
    spec = SCHEMA[section][key]
    value = tree[section][key]
    if isinstance(value, tuple):
        return tuple(v * spec.factor for v in value)
    return value * spec.factor


def build_description(tree: Mapping, overrides=None, source: str = '') -> Description:
    """Validate a full YAML tree (YAML units) plus overrides into a :class:`Description`."""
    if overrides:
        tree = _merge(dict(tree), parse_overrides(overrides), SCHEMA)
    v = _validated_tree(tree, SCHEMA)
    material, leaf, tape, corner = _geometry(v)
    masses = _masses(v, material, leaf)
    tape_law = _tape_law(v)
    actuation = _actuation(v)
    snap = _snap(v, corner, tape_law)
    losses = _losses(v, masses.total, actuation)
    raw = tuple(sorted(_flatten(v)))
    return Description(
        name=v['name'], source=source, material=material, leaf=leaf, tape=tape,
        corner=corner, masses=masses, tape_law=tape_law, actuation=actuation, snap=snap,
        beam=BeamModel(v['beam_model']['hht_alpha'], v['beam_model']['leaf_elements']),
        environment=Environment(v['environment']['gravity_m_s2']),
        full_cycle=FullCycle(v['full_cycle']['structural_damping_ratio'],
                             v['full_cycle']['touchdown_restitution']),
        losses=losses, raw=raw)


def _geometry(v: Mapping) -> tuple:
    """(Material, LeafSpring, TapeSpring, Corner), checked against each other."""
    def s(section, key):
        return _si(v, section, key)

    material = Material(s('material', 'youngs_modulus_GPa'), v['material']['poisson_ratio'],
                        v['material']['density_kg_m3'])
    thick, depth = s('leaf_spring', 'thickness_mm'), s('leaf_spring', 'depth_mm')
    leaf = LeafSpring(
        length=s('leaf_spring', 'length_mm'), thickness=thick, depth=depth,
        bending_stiffness_printed=s('leaf_spring', 'bending_stiffness_Nmm2'),
        bending_stiffness_derived=material.youngs_modulus * depth * thick ** 3 / 12.0,
        bending_stiffness_source=v['leaf_spring']['bending_stiffness_source'])
    if thick >= depth:
        raise DescriptionError('leaf_spring.thickness_mm', 'must be smaller than depth_mm')
    tape = TapeSpring(s('tape_spring', 'length_mm'), s('tape_spring', 'arc_length_mm'),
                      s('tape_spring', 'radius_mm'), s('tape_spring', 'subtended_angle_deg'))
    corner = Corner(s('corner', 'alpha_deg'), s('corner', 'actuator_offset_L1_mm'),
                    s('corner', 'foot_length_L2_mm'))
    if corner.l1 >= tape.length / 2.0:
        raise DescriptionError('corner.actuator_offset_L1_mm',
                               'must be shorter than half the tape length')
    return material, leaf, tape, corner


def _masses(v: Mapping, material: Material, leaf: LeafSpring) -> Masses:
    """The total, the corner pieces, the leaves from their density, the tapes the rest."""
    total, piece = _si(v, 'mass', 'total_g'), _si(v, 'mass', 'corner_piece_g')
    leaf_each = material.density * leaf.length * leaf.thickness * leaf.depth
    tape_each = (total - 4.0 * piece - 2.0 * leaf_each) / 2.0
    if tape_each <= 0.0:
        raise DescriptionError('mass.corner_piece_g',
                               '4 corner pieces + 2 leaves '
                               f'({(4 * piece + 2 * leaf_each) * 1e3:.2f} g) leave no mass '
                               f'for the tapes out of total_g ({total * 1e3:.2f} g)')
    return Masses(total, piece, leaf_each, tape_each)


def _actuation(v: Mapping) -> Actuation:
    """The NiTi spring's laws (Eqs. 1-2, checked) and the springs' counts."""
    def s(key):
        return _si(v, 'actuators', key)

    act = v['actuators']
    niti = NitiSpring(
        unstretched_length=s('unstretched_length_mm'), free_stroke=s('free_stroke_mm'),
        blocked_force=act['blocked_force_N'], hot_stiffness=s('hot_stiffness_N_per_mm'),
        cold_plateau=act['cold_plateau_N'], cold_decay=s('cold_decay_per_mm'),
        cold_stiffness=s('cold_stiffness_N_per_mm'),
        heating_time_constant=act['heating_time_constant_s'],
        cooling_time_constant=act['cooling_time_constant_s'])
    if niti.cold_plateau == 0.0 and niti.cold_stiffness == 0.0:
        raise DescriptionError('actuators.cold_plateau_N',
                               'cold law is identically zero: set cold_plateau_N or '
                               'cold_stiffness_N_per_mm > 0 (use the model switch for '
                               'the "without reset actuation" case)')
    if niti.cold_stiffness >= niti.hot_stiffness:
        raise DescriptionError('actuators.cold_stiffness_N_per_mm',
                               'must be below hot_stiffness_N_per_mm (hot NiTi is stiffer)')
    return Actuation(niti, act['f2_springs_per_half'], act['f1_share_per_half'])


def _snap(v: Mapping, corner: Corner, tape_law: TapeLaw) -> Snap:
    """The paper-mode start angle, below the straight leaf as the tape's peak must be."""
    snap = Snap(_si(v, 'snap', 'start_angle_deg'))
    straight = math.pi / 2.0 - corner.alpha
    if straight <= snap.start_angle:
        raise DescriptionError(
            'snap.start_angle_deg',
            f'must be below the straight-leaf angle 90 - alpha = {math.degrees(straight):.3f}'
            f' deg, got {math.degrees(snap.start_angle):.3f} deg')
    if tape_law.lock_rotation >= straight:
        raise DescriptionError('tape_law.rotation_deg',
                               'the peak moment must lie below the straight-leaf angle '
                               f'{math.degrees(straight):.3f} deg')
    return snap


def _losses(v: Mapping, total: float, actuation: Actuation) -> Losses:
    def s(key):
        return _si(v, 'losses', key)
    losses = Losses(
        foot_friction=v['losses']['foot_friction_coefficient'],
        fold_damping=s('fold_damping_Nmm_s_per_rad'),
        parasitic_top_corners=s('parasitic_mass_top_corners_g'),
        parasitic_bottom_corners=s('parasitic_mass_bottom_corners_g'),
        parasitic_top_midspan=s('parasitic_mass_top_tape_midspan_g'),
        parasitic_bottom_midspan=s('parasitic_mass_bottom_tape_midspan_g'),
        spring_mass=s('actuator_spring_mass_g'),
        spring_end_fraction=v['losses']['actuator_spring_end_fraction'])
    springs = 2.0 * (actuation.f1_share_per_half + actuation.f2_springs_per_half)
    moved = 2.0 * losses.spring_end_mass * springs
    if moved >= total:
        raise DescriptionError('losses.actuator_spring_mass_g',
                               f'{springs:g} springs moving {moved * 1e3:.2f} g to their ends '
                               f'leave no corner mass out of total_g ({total * 1e3:.2f} g)')
    return losses


def _tape_law(v: Mapping) -> TapeLaw:
    law = v['tape_law']
    rot_deg, mom_nmm = law['rotation_deg'], law['moment_Nmm']
    key = 'tape_law.'
    if len(rot_deg) != len(mom_nmm):
        raise DescriptionError(key + 'moment_Nmm',
                               f'has {len(mom_nmm)} values but rotation_deg has {len(rot_deg)}')
    diffs = np.diff(rot_deg)
    if np.any(diffs <= 0.0):
        i = int(np.argmax(diffs <= 0.0)) + 1
        raise DescriptionError(f'{key}rotation_deg[{i}]',
                               'rotations must strictly increase (the law must be a '
                               'single-valued function of rotation)')
    lock, star = law['lock_moment_Nmm'], law['post_buckled_moment_Nmm']
    if star >= lock:
        raise DescriptionError(key + 'post_buckled_moment_Nmm',
                               f'M* ({star:g}) must be below the locking moment ({lock:g})')
    peak = max(mom_nmm)
    if abs(peak - lock) > 1e-6 * lock:
        raise DescriptionError(key + 'lock_moment_Nmm',
                               f'must equal the peak of moment_Nmm ({peak:g}), got {lock:g}')
    if abs(mom_nmm[-1] - star) > 1e-6 * lock:
        raise DescriptionError(key + 'moment_Nmm',
                               f'last value ({mom_nmm[-1]:g}) must be the post-buckled '
                               f'moment M* ({star:g})')
    ipk = int(np.argmax(mom_nmm))
    if any(m < 0 for m in mom_nmm[ipk:]) or any(m < 0 for m in mom_nmm[:ipk]):
        raise DescriptionError(key + 'moment_Nmm', 'moments must be >= 0')
    if any(np.diff(mom_nmm[:ipk + 1]) <= 0):
        raise DescriptionError(key + 'moment_Nmm',
                               'must rise strictly up to the locking moment')
    regain = law['regain_stiffness_deg']
    if not rot_deg[ipk] < regain <= rot_deg[-1]:
        raise DescriptionError(key + 'regain_stiffness_deg',
                               f'must lie after the peak ({rot_deg[ipk]:g} deg) and within the '
                               f'table (<= {rot_deg[-1]:g} deg), got {regain:g}')
    m_regain = float(np.interp(regain, rot_deg, mom_nmm))
    if abs(m_regain - star) > 0.05 * star + 1e-9:
        raise DescriptionError(key + 'regain_stiffness_deg',
                               f'the law gives {m_regain:.4g} N mm there, not M* ({star:g})')
    after = [m for r, m in zip(rot_deg, mom_nmm) if r >= regain]
    if any(np.diff(after) < 0):
        raise DescriptionError(key + 'moment_Nmm',
                               'must not decrease after regain_stiffness_deg '
                               '(positive stiffness is regained there)')
    return TapeLaw(rotation=_si(v, 'tape_law', 'rotation_deg'),
                   moment=_si(v, 'tape_law', 'moment_Nmm'),
                   lock_moment=lock * NMM, post_buckled_moment=star * NMM,
                   regain_stiffness_rotation=regain * DEG)


__all__ = [
    'Actuation', 'BeamModel', 'Corner', 'Description', 'DescriptionError', 'Environment',
    'FullCycle', 'LeafSpring', 'Losses', 'Masses', 'Material', 'NitiSpring', 'SCHEMA', 'Snap',
    'TapeLaw', 'TapeSpring', 'build_description', 'default_description_path',
    'load_description', 'parse_overrides',
]
