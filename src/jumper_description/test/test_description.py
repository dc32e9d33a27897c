"""Loading, SI conversion, overrides and validation of the design description."""
from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import pytest
import yaml

from jumper_description import DescriptionError, load_description
from jumper_description.cli import main as describe_main
from jumper_description.design.description import default_description_path


@pytest.fixture(scope='module')
def d():
    return load_description()


def test_default_file_found_in_source_tree():
    path = default_description_path()
    assert path.name == 'santer2010.yaml' and path.is_file()


def test_paper_numbers_in_si(d):
    assert d.material.youngs_modulus == pytest.approx(210e9)
    assert d.leaf.length == pytest.approx(0.120)
    assert d.tape.length == pytest.approx(0.120)
    assert d.leaf.bending_stiffness == pytest.approx(47000e-6)
    assert math.degrees(d.corner.alpha) == pytest.approx(55.0)
    assert d.corner.l1 == pytest.approx(0.017)
    assert d.corner.l2 == pytest.approx(0.025)
    assert d.masses.total == pytest.approx(0.070)
    assert d.masses.lumped == pytest.approx(0.0175)
    assert d.actuation.niti.unstretched_length == pytest.approx(0.028)
    assert d.actuation.niti.hot_stiffness == pytest.approx(296.0)
    assert d.actuation.niti.cold_decay == pytest.approx(54.0)
    assert d.actuation.f2_springs_per_half == 1
    assert math.degrees(d.snap.start_angle) == pytest.approx(5.075)
    assert d.beam.hht_alpha == pytest.approx(0.1)
    assert d.environment.gravity == pytest.approx(9.81)


def test_bending_stiffness_printed_vs_derived(d):
    # E d t^3 / 12 = 210e9 * 19.05e-3 * 0.52e-3^3 / 12
    assert d.leaf.bending_stiffness_derived == pytest.approx(210e9 * 19.05e-3 * 0.52e-3 ** 3 / 12)
    assert d.leaf.bending_stiffness_difference == pytest.approx(-0.00266, abs=5e-5)
    derived = load_description(overrides=['leaf_spring.bending_stiffness_source=derived'])
    assert derived.leaf.bending_stiffness == derived.leaf.bending_stiffness_derived


def test_mass_balance(d):
    total = 4 * d.masses.corner_piece + 2 * d.masses.leaf_each + 2 * d.masses.tape_each
    assert total == pytest.approx(d.masses.total)
    assert d.masses.leaf_each == pytest.approx(7900 * 0.12 * 0.52e-3 * 19.05e-3)


def test_geometry_helpers(d):
    assert math.degrees(d.straight_leaf_angle) == pytest.approx(35.0)
    assert d.leaf_turning_angle(d.straight_leaf_angle) == pytest.approx(0.0, abs=1e-15)
    assert d.chord(d.straight_leaf_angle) == pytest.approx(d.leaf.length)
    phi = d.leaf_turning_angle(0.0)
    assert d.chord(0.0) == pytest.approx(2 * 0.12 / phi * math.sin(phi / 2))
    # continuity through the straight leaf
    eps = 1e-7
    assert d.chord(d.straight_leaf_angle + eps) == pytest.approx(d.leaf.length, rel=1e-12)


def test_immutable(d):
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.corner.alpha = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.name = 'x'


def test_tape_law_points(d):
    """The law's points (evaluated by jumper_sim_node.laws.tape, tested there)."""
    law = d.tape_law
    assert law.lock_moment == pytest.approx(0.650)
    assert law.post_buckled_moment == pytest.approx(0.050)
    assert law.moment[list(law.rotation).index(law.lock_rotation)] == pytest.approx(0.650)
    assert all(b > a for a, b in zip(law.rotation, law.rotation[1:], strict=False))


def test_overrides_dict_and_strings():
    a = load_description(overrides={'corner.alpha_deg': 50})
    b = load_description(overrides=['corner.alpha_deg=50'])
    assert a.corner.alpha == b.corner.alpha == pytest.approx(math.radians(50))
    c = load_description(overrides=['tape_law.rotation_deg=[0, 2.5, 2.6, 5.075, 45]'])
    assert c.tape_law.lock_rotation == pytest.approx(math.radians(2.5))
    assert 'corner.alpha_deg=50' in a.source


def test_partial_yaml_on_top_of_default(tmp_path):
    f = tmp_path / 'mine.yaml'
    f.write_text('corner:\n  foot_length_L2_mm: 30.0\nmass:\n  total_g: 80\n')
    d = load_description(f)
    assert d.corner.l2 == pytest.approx(0.030)
    assert d.masses.total == pytest.approx(0.080)
    assert d.corner.alpha == pytest.approx(math.radians(55))   # untouched
    assert str(f) in d.source


def test_with_overrides_roundtrip(d):
    e = d.with_overrides({'mass.total_g': 75})
    assert e.masses.total == pytest.approx(0.075)
    assert e.corner == d.corner
    assert d.masses.total == pytest.approx(0.070)


def test_full_default_file_loads_as_path():
    d = load_description(default_description_path())
    assert d.name == 'santer2010'


# --------------------------------------------------------------------------------------
# At least 30 malformed descriptions, each with its own clear error naming the key.
# --------------------------------------------------------------------------------------
BAD = [
    ({'corner': {'alpha_deg': 0}}, 'corner.alpha_deg', '> 0'),
    ({'corner': {'alpha_deg': 90}}, 'corner.alpha_deg', '< 90'),
    ({'corner': {'alpha_deg': 'fifty'}}, 'corner.alpha_deg', 'number'),
    ({'corner': {'alpha_deg': True}}, 'corner.alpha_deg', 'got bool'),
    ({'corner': {'alpha_deg': 86}}, 'snap.start_angle_deg', 'straight-leaf angle'),
    ({'corner': {'actuator_offset_L1_mm': -1}}, 'corner.actuator_offset_L1_mm', '>= 0.01'),
    ({'corner': {'actuator_offset_L1_mm': 70}}, 'corner.actuator_offset_L1_mm', 'half'),
    ({'corner': {'foot_length_L2_mm': 0}}, 'corner.foot_length_L2_mm', '>= 0.01'),
    ({'corner': {'colour': 'red'}}, 'corner.colour', 'unknown key'),
    ({'chassis': {'x': 1}}, 'chassis', 'unknown key'),
    ({'corner': 5}, 'corner', 'mapping'),
    ({'leaf_spring': {'length_mm': -120}}, 'leaf_spring.length_mm', '>= 1'),
    ({'leaf_spring': {'thickness_mm': 0}}, 'leaf_spring.thickness_mm', '>= 0.001'),
    ({'leaf_spring': {'thickness_mm': 30}}, 'leaf_spring.thickness_mm', 'depth'),
    ({'leaf_spring': {'bending_stiffness_Nmm2': float('nan')}},
     'leaf_spring.bending_stiffness_Nmm2', 'finite'),
    ({'leaf_spring': {'bending_stiffness_source': 'measured'}},
     'leaf_spring.bending_stiffness_source', 'one of'),
    ({'material': {'youngs_modulus_GPa': 0}}, 'material.youngs_modulus_GPa', '>= 0.001'),
    ({'material': {'poisson_ratio': 0.7}}, 'material.poisson_ratio', '< 0.5'),
    ({'material': {'density_kg_m3': -1}}, 'material.density_kg_m3', '>= 10'),
    ({'tape_spring': {'length_mm': 0}}, 'tape_spring.length_mm', '>= 1'),
    ({'mass': {'total_g': 0}}, 'mass.total_g', '>= 0.1'),
    ({'mass': {'corner_piece_g': 20}}, 'mass.corner_piece_g', 'no mass for the tapes'),
    ({'tape_law': {'post_buckled_moment_Nmm': 700, 'moment_Nmm': [0, 650, 700, 700, 700]}},
     'tape_law.post_buckled_moment_Nmm', 'below the locking moment'),
    ({'tape_law': {'rotation_deg': [0, 2.75, 2.75, 5.075, 45]}}, 'tape_law.rotation_deg[2]',
     'single-valued'),
    ({'tape_law': {'rotation_deg': [0, 3, 2, 5.075, 45]}}, 'tape_law.rotation_deg[2]',
     'strictly increase'),
    ({'tape_law': {'rotation_deg': [0, 2.75, 2.85, 45]}}, 'tape_law.moment_Nmm',
     'rotation_deg has 4'),
    ({'tape_law': {'moment_Nmm': [0, 600, 50, 50, 50]}}, 'tape_law.lock_moment_Nmm',
     'peak'),
    ({'tape_law': {'moment_Nmm': [0, 650, 50, 50, 60]}}, 'tape_law.moment_Nmm', 'last value'),
    ({'tape_law': {'moment_Nmm': [0, 650, -10, 50, 50]}}, 'tape_law.moment_Nmm', '>= 0'),
    ({'tape_law': {'regain_stiffness_deg': 1.0}}, 'tape_law.regain_stiffness_deg',
     'after the peak'),
    ({'tape_law': {'regain_stiffness_deg': 2.8}}, 'tape_law.regain_stiffness_deg', 'not M*'),
    ({'tape_law': {'rotation_deg': [0, 2.75, 2.85, 5.075, 10, 45],
                   'moment_Nmm': [0, 650, 50, 50, 60, 50]}}, 'tape_law.moment_Nmm',
     'not decrease'),
    ({'tape_law': {'rotation_deg': 'steep'}}, 'tape_law.rotation_deg', 'list'),
    ({'tape_law': {'rotation_deg': [0, 2.75, 2.85, 5.075, 'x']}}, 'tape_law.rotation_deg[4]',
     'number'),
    ({'tape_law': {'rotation_deg': [0, 36, 36.5, 38, 45], 'regain_stiffness_deg': 38}},
     'tape_law.rotation_deg',
     'straight-leaf'),
    ({'actuators': {'hot_stiffness_N_per_mm': -0.296}}, 'actuators.hot_stiffness_N_per_mm',
     '>= 1e-06'),
    ({'actuators': {'cold_plateau_N': -3.4}}, 'actuators.cold_plateau_N', '>= 0'),
    ({'actuators': {'cold_decay_per_mm': 0}}, 'actuators.cold_decay_per_mm', '>= 1e-06'),
    ({'actuators': {'cold_stiffness_N_per_mm': -0.01}}, 'actuators.cold_stiffness_N_per_mm',
     '>= 0'),
    ({'actuators': {'cold_plateau_N': 0, 'cold_stiffness_N_per_mm': 0}},
     'actuators.cold_plateau_N', 'identically zero'),
    ({'actuators': {'cold_stiffness_N_per_mm': 0.5}}, 'actuators.cold_stiffness_N_per_mm',
     'hot NiTi'),
    ({'actuators': {'f2_springs_per_half': 1.5}}, 'actuators.f2_springs_per_half', 'integer'),
    ({'actuators': {'f2_springs_per_half': 3}}, 'actuators.f2_springs_per_half', '<= 2'),
    ({'actuators': {'unstretched_length_mm': 0}}, 'actuators.unstretched_length_mm', '>= 0.1'),
    ({'actuators': {'heating_time_constant_s': 0}}, 'actuators.heating_time_constant_s',
     '>= 0.001'),
    ({'snap': {'start_angle_deg': 40}}, 'snap.start_angle_deg', 'straight-leaf'),
    ({'snap': {'start_angle_deg': -5}}, 'snap.start_angle_deg', '> 0'),
    ({'beam_model': {'hht_alpha': 0.5}}, 'beam_model.hht_alpha', '<= 0.333333'),
    ({'beam_model': {'leaf_elements': 1}}, 'beam_model.leaf_elements', '>= 2'),
    ({'environment': {'gravity_m_s2': -9.81}}, 'environment.gravity_m_s2', '>= 0.01'),
    ({'full_cycle': {'touchdown_restitution': 1.5}}, 'full_cycle.touchdown_restitution',
     '<= 1'),
    ({'losses': {'foot_friction_coefficient': -0.1}}, 'losses.foot_friction_coefficient',
     '>= 0'),
    ({'losses': {'fold_damping_Nmm_s_per_rad': -1}}, 'losses.fold_damping_Nmm_s_per_rad',
     '>= 0'),
    ({'losses': {'parasitic_mass_top_tape_midspan_g': 'heavy'}},
     'losses.parasitic_mass_top_tape_midspan_g', 'number'),
    ({'losses': {'actuator_spring_end_fraction': 0.7}}, 'losses.actuator_spring_end_fraction',
     '<= 0.5'),
    ({'losses': {'actuator_spring_mass_g': 30.0}}, 'losses.actuator_spring_mass_g',
     'no corner mass'),
    ({'schema_version': 2}, 'schema_version', '<= 1'),
    ({'name': ''}, 'name', 'non-empty'),
]


@pytest.mark.parametrize('tree,key,reason', BAD, ids=[f'{i:02d}-{b[1]}' for i, b in
                                                      enumerate(BAD)])
def test_malformed_description_is_refused(tmp_path, tree, key, reason):
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(tree))
    with pytest.raises(DescriptionError) as info:
        load_description(f)
    msg = str(info.value)
    assert msg.startswith(key + ':'), msg
    assert reason in msg, msg
    assert '\n' not in msg


def test_errors_are_distinct():
    assert len(BAD) >= 30
    assert len({(k, r) for _, k, r in BAD}) == len(BAD)


def test_missing_key(tmp_path):
    data = yaml.safe_load(default_description_path().read_text())
    del data['corner']['alpha_deg']
    f = tmp_path / 'full.yaml'
    f.write_text(yaml.safe_dump(data))
    from jumper_description.design.description import build_description
    with pytest.raises(DescriptionError, match=r'^corner\.alpha_deg: missing key'):
        build_description(data)


@pytest.mark.parametrize('text,msg', [
    ('corner: [1, 2\n', 'not valid YAML'),
    ('- 1\n- 2\n', 'top level must be a mapping'),
])
def test_unparsable_files(tmp_path, text, msg):
    f = tmp_path / 'x.yaml'
    f.write_text(text)
    with pytest.raises(DescriptionError, match=msg):
        load_description(f)


def test_missing_file(tmp_path):
    with pytest.raises(DescriptionError, match='cannot read description file'):
        load_description(tmp_path / 'nope.yaml')


@pytest.mark.parametrize('ov,msg', [
    (['corner.alpha_deg'], 'key.path=value'),
    (['corner..alpha_deg=3'], 'empty key path'),
    (['corner.alpha_deg=[1,'], 'not valid YAML'),
    (['corner.alpha_deg=1', 'corner.alpha_deg.x=2'], 'conflicting'),
    (['nothing.here=1'], 'unknown key'),
])
def test_bad_overrides(ov, msg):
    with pytest.raises(DescriptionError, match=msg):
        load_description(overrides=ov)


def test_describe_cli_table(capsys):
    assert describe_main([]) == 0
    out = capsys.readouterr().out
    for word in ('EI derived', 'straight-leaf angle', 'chord at theta = 0', 'lumped corner mass',
                 '46875', '35.000'):
        assert word in out


def test_describe_cli_bad_input_exit_2(capsys):
    assert describe_main(['--set', 'corner.alpha_deg=95']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'corner.alpha_deg' in err and 'Traceback' not in err


def test_describe_cli_subprocess_no_traceback(tmp_path):
    f = tmp_path / 'bad.yaml'
    f.write_text('mass:\n  total_g: -1\n')
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, '-m', 'jumper_description.cli', str(f)],
                          check=False, capture_output=True, text=True, env=env)
    assert proc.returncode == 2
    assert 'mass.total_g' in proc.stderr and 'Traceback' not in proc.stderr


def test_losses_are_off_by_default_and_convert_to_si(d):
    lo = d.losses
    assert not lo.any and lo.parasitic_total == 0.0
    on = load_description(overrides={'losses.foot_friction_coefficient': 0.3,
                                     'losses.fold_damping_Nmm_s_per_rad': 2.0,
                                     'losses.parasitic_mass_top_corners_g': 5.0,
                                     'losses.parasitic_mass_top_tape_midspan_g': 20.0,
                                     'losses.actuator_spring_mass_g': 1.5})
    lo = on.losses
    assert lo.any
    assert lo.foot_friction == 0.3
    assert lo.fold_damping == pytest.approx(2.0e-3)          # N mm s/rad -> N m s/rad
    assert lo.parasitic_total == pytest.approx(2 * 5e-3 + 20e-3)
    assert lo.spring_mass == pytest.approx(1.5e-3)
    assert on.masses.total == d.masses.total                  # parasitic mass is extra
    # a spring mass kept in the corners (end fraction 0) changes nothing
    assert not load_description(overrides={'losses.actuator_spring_mass_g': 1.5,
                                            'losses.actuator_spring_end_fraction': 0}).losses.any
