"""The measured failures of issue 24 at the description level, each pinned: numbers written
as ``1e7``, gravity 0, the designs the nodes cannot run, silent nonsense from 1e-300 and
1e300, and describe's closed pipe. Every refusal is a DescriptionError that names the key."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from jumper_description.cli import main as describe_main
from jumper_description.design.description import DescriptionError, load_description


@pytest.mark.parametrize('text,value', [
    ('1e7', 1e7), ('1E7', 1e7), ('1e+7', 1e7), ('-2e3', -2e3), ('+1e2', 100.0),
    ('5e-2', 0.05), ('.5e3', 500.0), ('2.e2', 200.0), ('1.5E+3', 1500.0), ('7', 7),
])
def test_scientific_notation_is_a_number(text, value):
    """YAML 1.1 reads ``1e7`` (no dot) as a string; every user reads a number."""
    from jumper_description.design import yaml_safe
    parsed = yaml_safe.load_text(text)
    assert parsed == value and isinstance(parsed, (int, float)) \
        and not isinstance(parsed, bool)


def test_set_with_scientific_notation_is_taken():
    d = load_description(overrides=['leaf_spring.bending_stiffness_Nmm2=4.7e4',
                                    'mass.total_g=7e1', 'leaf_spring.length_mm=1.2e2'])
    assert d.leaf.bending_stiffness == pytest.approx(0.047)
    assert d.masses.total == pytest.approx(0.070)
    d = load_description(overrides=['leaf_spring.bending_stiffness_Nmm2=1e5'])
    assert d.leaf.bending_stiffness == pytest.approx(0.1)


def test_strings_that_only_look_like_numbers_stay_strings():
    from jumper_description.design import yaml_safe
    for text in ('e7', '1e', '1e7x', '1_000e3x', 'inf7'):
        assert isinstance(yaml_safe.load_text(text), str), text


def _refused(overrides) -> DescriptionError:
    with pytest.raises(DescriptionError) as info:
        load_description(overrides=overrides)
    assert '\n' not in str(info.value)
    return info.value


@pytest.mark.parametrize('key,value,needle', [
    # gravity 0: Eq. 3's and Eq. 17's heights divide by it (a ZeroDivisionError traceback
    # in report); no height exists without gravity
    ('environment.gravity_m_s2', '0', '>= 0.01'),
    ('environment.gravity_m_s2', '1.0e-300', '>= 0.01'),
    # no F2 spring: the structure snaps once and can never be reset (report's TypeError,
    # the graph's reset that FAULTs 60 s later)
    ('actuators.f2_springs_per_half', '0', '>= 1'),
    # silent nonsense: 300-digit numbers and 5e300 m jumps
    ('leaf_spring.length_mm', '1.0e-300', '>= 1'),
    ('leaf_spring.bending_stiffness_Nmm2', '1.0e-300', '>= 1'),
    ('leaf_spring.bending_stiffness_Nmm2', '1e+300', '<= 1e+09'),
    ('tape_spring.length_mm', '1e300', '<= 10000'),
    ('mass.total_g', '1.0e-300', '>= 0.1'),
    ('corner.foot_length_L2_mm', '1.0e-300', '>= 0.01'),
    ('actuators.hot_stiffness_N_per_mm', '1e300', '<= 1000'),
])
def test_values_no_model_can_run_are_refused_naming_the_key(key, value, needle):
    exc = _refused([f'{key}={value}'])
    assert exc.key == key and needle in exc.reason, str(exc)


def test_describe_refuses_gravity_zero(capsys):
    assert describe_main(['--set', 'environment.gravity_m_s2=0']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('describe: error: environment.gravity_m_s2')


def _env():
    return {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)}


def test_describe_into_a_closed_pipe_ends_quietly():
    """``describe | head -3``: the reader is gone before describe writes; no
    BrokenPipeError traceback, exit 0 (as cat, ls, ...: a closed pipe is no error)."""
    proc = subprocess.Popen([sys.executable, '-m', 'jumper_description.cli'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    proc.stdout.close()                     # before the interpreter has even started
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0, err
    assert err == ''
