"""Load, validate and freeze the design description of the bistable jumper.

The YAML names its units in its keys (``length_mm``, ``moment_Nmm``); the objects built here
hold SI values only (m, kg, s, N, N m, rad). One :class:`Description` flows through every
model, node and analysis; it is immutable (frozen dataclasses, tuples; its parts are in
:mod:`jumper_description.design.parts` and re-exported here). Every key's type, SI factor
and range is in :mod:`jumper_description.design.schema`; reading, merging, overriding and
checking the YAML tree key by key is :mod:`jumper_description.design.tree`'s; this module
converts the checked tree to SI after checking the keys against each other
(:mod:`jumper_description.design.rules`).

``load_description(path=None, overrides=None)`` reads the default design
(``config/santer2010.yaml``, from the installed share directory or the source checkout),
deep-merges a partial YAML file given as ``path`` on top of it, then applies ``overrides``
(``{'corner.alpha_deg': 50}`` or ``['corner.alpha_deg=50']``), and validates the result.
Every problem raises :class:`DescriptionError` naming the key path and the reason. YAML
(files and ``--set`` values) is read by :mod:`jumper_description.design.yaml_safe`: bounded
in size, depth and node count, no aliases, no duplicate keys, UTF-8 only; its refusals are
DescriptionErrors too.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jumper_description.design.parts import (
    Actuation,
    BeamModel,
    Corner,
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
from jumper_description.design.rules import first_broken
from jumper_description.design.schema import DEG, NMM, SCHEMA
from jumper_description.design.tree import (
    DescriptionError,
    flatten,
    merge,
    parse_overrides,
    read_yaml,
    si,
    validated_tree,
)

PACKAGE = 'jumper_description'
DEFAULT_FILE = 'santer2010.yaml'


@dataclass(frozen=True)
class Description:
    name: str
    source: str                # where it came from (files, overrides)
    material: Material
    leaf: LeafSpring
    tape: TapeSpring
    corner: Corner
    masses: Masses
    tape_law: TapeLaw
    actuation: Actuation
    snap: Snap
    beam: BeamModel
    environment: Environment
    full_cycle: FullCycle
    losses: Losses
    raw: tuple                 # the merged YAML as sorted (key path, value) pairs

    @property
    def straight_leaf_angle(self) -> float:
        """Corner rotation at which the leaf is straight: pi/2 - alpha, rad."""
        return math.pi / 2.0 - self.corner.alpha

    @property
    def eq15_factor(self) -> float:
        """b / (b + 2 L2) of Eq. 15 (moments about the symmetry point)."""
        return eq15_factor(self.tape.length, self.corner.l2)

    def leaf_turning_angle(self, theta):
        """phi = pi - 2 alpha - 2 theta, rad (0 = straight leaf)."""
        return leaf_turning_angle(self.corner.alpha, np.asarray(theta, dtype=float))

    def chord(self, theta):
        """Chord of the circular leaf, c = 2a/phi sin(phi/2) (a at phi = 0), m."""
        phi = np.asarray(self.leaf_turning_angle(theta), dtype=float)
        a = self.leaf.length
        safe = np.where(np.abs(phi) < 1e-8, 1.0, phi)
        out = np.where(np.abs(phi) < 1e-8, a * (1.0 - phi * phi / 24.0),
                       2.0 * a / safe * np.sin(safe / 2.0))
        return out if out.ndim else float(out)

    def as_dict(self) -> dict:
        """The merged YAML as a nested dict (YAML units)."""
        out: dict = {}
        for key, value in self.raw:
            node = out
            parts = key.split('.')
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            node[parts[-1]] = list(value) if isinstance(value, tuple) else value
        return out

    def with_overrides(self, overrides) -> Description:
        """A new description: this one's YAML with ``overrides`` applied and validated."""
        return build_description(self.as_dict(), overrides, source=self.source)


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


def load_description(path=None, overrides=None) -> Description:
    """The default design, with a partial YAML ``path`` and ``overrides`` applied on top."""
    default = default_description_path()
    base = read_yaml(default)
    sources = [str(default)]
    if path is not None and Path(path).resolve() != default.resolve():
        base = merge(base, read_yaml(Path(path)), SCHEMA)
        sources.append(str(path))
    if overrides:
        sources.append('overrides: ' + ', '.join(
            f'{k}={v}' for k, v in flatten(parse_overrides(overrides))))
    return build_description(base, overrides, source=' + '.join(sources))


def differences(desc: Description) -> list:
    """``key=value`` where ``desc`` differs from the default description (YAML units)."""
    base = dict(load_description().raw)
    return [f'{k}={v}' for k, v in desc.raw if base.get(k, object()) != v]


def design_label(desc: Description, most: int = 4) -> str:
    """The design a refusal is about, by the keys where it differs from the default (the
    paper's, which runs: a key changed is a key at fault, so a refusal of a design that
    passed every key's check names them): 'the design with corner.alpha_deg=80.0'."""
    changed = differences(desc)
    if not changed:
        return "the paper's design"
    more = f' and {len(changed) - most} more keys' if len(changed) > most else ''
    return 'the design with ' + ', '.join(changed[:most]) + more


# ----------------------------------------------------------------------------------------
# Conversion to SI and the checks between keys.
# ----------------------------------------------------------------------------------------
def build_description(tree: Mapping, overrides=None, source: str = '') -> Description:
    """Validate a full YAML tree (YAML units) plus overrides into a :class:`Description`:
    every key against its domain (the schema), then the checks between keys
    (:data:`jumper_description.design.rules.RULES`, in their order)."""
    if overrides:
        tree = merge(dict(tree), parse_overrides(overrides), SCHEMA)
    v = validated_tree(tree, SCHEMA)
    raw = tuple(sorted(flatten(v)))
    bad = first_broken(dict(raw))
    if bad is not None:
        raise DescriptionError(*bad)
    material, leaf, tape, corner = _geometry(v)
    masses = _masses(v, material, leaf)
    return Description(
        name=v['name'], source=source, material=material, leaf=leaf, tape=tape,
        corner=corner, masses=masses, tape_law=_tape_law(v), actuation=_actuation(v),
        snap=Snap(si(v, 'snap', 'start_angle_deg')),
        beam=BeamModel(v['beam_model']['hht_alpha'], v['beam_model']['leaf_elements']),
        environment=Environment(v['environment']['gravity_m_s2']),
        full_cycle=FullCycle(v['full_cycle']['structural_damping_ratio'],
                             v['full_cycle']['touchdown_restitution']),
        losses=_losses(v), raw=raw)


def _geometry(v: Mapping) -> tuple:
    """(Material, LeafSpring, TapeSpring, Corner)."""
    def s(section, key):
        return si(v, section, key)

    material = Material(s('material', 'youngs_modulus_GPa'), v['material']['poisson_ratio'],
                        v['material']['density_kg_m3'])
    thick, depth = s('leaf_spring', 'thickness_mm'), s('leaf_spring', 'depth_mm')
    leaf = LeafSpring(
        length=s('leaf_spring', 'length_mm'), thickness=thick, depth=depth,
        bending_stiffness_printed=s('leaf_spring', 'bending_stiffness_Nmm2'),
        bending_stiffness_derived=material.youngs_modulus * depth * thick ** 3 / 12.0,
        bending_stiffness_source=v['leaf_spring']['bending_stiffness_source'])
    tape = TapeSpring(s('tape_spring', 'length_mm'), s('tape_spring', 'arc_length_mm'),
                      s('tape_spring', 'radius_mm'), s('tape_spring', 'subtended_angle_deg'))
    corner = Corner(s('corner', 'alpha_deg'), s('corner', 'actuator_offset_L1_mm'),
                    s('corner', 'foot_length_L2_mm'))
    return material, leaf, tape, corner


def _masses(v: Mapping, material: Material, leaf: LeafSpring) -> Masses:
    """The total, the corner pieces, the leaves from their density, the tapes the rest
    (positive: a rule of RULES)."""
    total, piece = si(v, 'mass', 'total_g'), si(v, 'mass', 'corner_piece_g')
    leaf_each = material.density * leaf.length * leaf.thickness * leaf.depth
    return Masses(total, piece, leaf_each, (total - 4.0 * piece - 2.0 * leaf_each) / 2.0)


def _actuation(v: Mapping) -> Actuation:
    """The NiTi spring's laws (Eqs. 1-2) and the springs' counts."""
    def s(key):
        return si(v, 'actuators', key)

    act = v['actuators']
    niti = NitiSpring(
        unstretched_length=s('unstretched_length_mm'), free_stroke=s('free_stroke_mm'),
        blocked_force=act['blocked_force_N'], hot_stiffness=s('hot_stiffness_N_per_mm'),
        cold_plateau=act['cold_plateau_N'], cold_decay=s('cold_decay_per_mm'),
        cold_stiffness=s('cold_stiffness_N_per_mm'),
        heating_time_constant=act['heating_time_constant_s'],
        cooling_time_constant=act['cooling_time_constant_s'])
    return Actuation(niti, act['f2_springs_per_half'], act['f1_share_per_half'])


def _losses(v: Mapping) -> Losses:
    def s(key):
        return si(v, 'losses', key)
    return Losses(
        foot_friction=v['losses']['foot_friction_coefficient'],
        fold_damping=s('fold_damping_Nmm_s_per_rad'),
        parasitic_top_corners=s('parasitic_mass_top_corners_g'),
        parasitic_bottom_corners=s('parasitic_mass_bottom_corners_g'),
        parasitic_top_midspan=s('parasitic_mass_top_tape_midspan_g'),
        parasitic_bottom_midspan=s('parasitic_mass_bottom_tape_midspan_g'),
        spring_mass=s('actuator_spring_mass_g'),
        spring_end_fraction=v['losses']['actuator_spring_end_fraction'])


def _tape_law(v: Mapping) -> TapeLaw:
    law = v['tape_law']
    return TapeLaw(rotation=si(v, 'tape_law', 'rotation_deg'),
                   moment=si(v, 'tape_law', 'moment_Nmm'),
                   lock_moment=law['lock_moment_Nmm'] * NMM,
                   post_buckled_moment=law['post_buckled_moment_Nmm'] * NMM,
                   regain_stiffness_rotation=law['regain_stiffness_deg'] * DEG)


__all__ = [
    'SCHEMA',
    'Actuation',
    'BeamModel',
    'Corner',
    'Description',
    'DescriptionError',
    'Environment',
    'FullCycle',
    'LeafSpring',
    'Losses',
    'Masses',
    'Material',
    'NitiSpring',
    'Snap',
    'TapeLaw',
    'TapeSpring',
    'build_description',
    'default_description_path',
    'design_label',
    'differences',
    'eq15_factor',
    'leaf_turning_angle',
    'load_description',
    'parse_overrides',
]
