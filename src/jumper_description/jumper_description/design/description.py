"""Load, validate and freeze the design description of the bistable jumper.

The YAML names its units in its keys (``length_mm``, ``moment_Nmm``); the objects built here
hold SI values only (m, kg, s, N, N m, rad). One :class:`Description` flows through every
model, node and analysis; it is immutable (frozen dataclasses, tuples; its parts are in
:mod:`jumper_description.design.parts` and re-exported here). Every key's type, SI factor
and range is in :mod:`jumper_description.design.schema`; reading, merging, overriding and
checking the YAML tree key by key is :mod:`jumper_description.design.tree`'s; this module
converts the checked tree to SI and checks the keys against each other.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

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

    def with_overrides(self, overrides) -> 'Description':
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


# ----------------------------------------------------------------------------------------
# Conversion to SI and the checks between keys.
# ----------------------------------------------------------------------------------------
def build_description(tree: Mapping, overrides=None, source: str = '') -> Description:
    """Validate a full YAML tree (YAML units) plus overrides into a :class:`Description`."""
    if overrides:
        tree = merge(dict(tree), parse_overrides(overrides), SCHEMA)
    v = validated_tree(tree, SCHEMA)
    material, leaf, tape, corner = _geometry(v)
    masses = _masses(v, material, leaf)
    tape_law = _tape_law(v)
    actuation = _actuation(v)
    snap = _snap(v, corner, tape_law)
    losses = _losses(v, masses.total, actuation)
    raw = tuple(sorted(flatten(v)))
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
        return si(v, section, key)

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
    total, piece = si(v, 'mass', 'total_g'), si(v, 'mass', 'corner_piece_g')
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
        return si(v, 'actuators', key)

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
    snap = Snap(si(v, 'snap', 'start_angle_deg'))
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
        return si(v, 'losses', key)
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
    return TapeLaw(rotation=si(v, 'tape_law', 'rotation_deg'),
                   moment=si(v, 'tape_law', 'moment_Nmm'),
                   lock_moment=lock * NMM, post_buckled_moment=star * NMM,
                   regain_stiffness_rotation=regain * DEG)


__all__ = [
    'Actuation', 'BeamModel', 'Corner', 'Description', 'DescriptionError', 'Environment',
    'FullCycle', 'LeafSpring', 'Losses', 'Masses', 'Material', 'NitiSpring', 'SCHEMA', 'Snap',
    'TapeLaw', 'TapeSpring', 'build_description', 'default_description_path',
    'eq15_factor', 'leaf_turning_angle', 'load_description', 'parse_overrides',
]
