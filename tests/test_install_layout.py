"""The colcon install layout is what `ros2 run <pkg> <exe>` executes on a real Jazzy machine."""
from __future__ import annotations

import os
import subprocess
import xml.etree.ElementTree as ET

import pytest

from conftest import INSTALL, REPO, executable, readme_executables

PACKAGES = sorted(p.name for p in (REPO / 'src').iterdir() if (p / 'package.xml').is_file())


def test_four_packages():
    assert PACKAGES == ['jumper_actuation', 'jumper_analysis', 'jumper_description',
                        'jumper_sim_node']


@pytest.mark.parametrize('pkg', PACKAGES)
def test_ament_index_marker_and_share(installed, pkg):
    marker = INSTALL / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg
    assert marker.is_file(), f'{marker} missing'
    assert (INSTALL / pkg / 'share' / pkg / 'package.xml').is_file()


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_xml_format3_and_license(pkg):
    root = ET.parse(REPO / 'src' / pkg / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == pkg
    assert root.findtext('license') == 'Apache-2.0'
    assert root.find('export').findtext('build_type') == 'ament_python'
    assert (REPO / 'src' / pkg / 'resource' / pkg).is_file()
    cfg = (REPO / 'src' / pkg / 'setup.cfg').read_text()
    assert f'script_dir=$base/lib/{pkg}' in cfg
    assert f'install_scripts=$base/lib/{pkg}' in cfg
    assert 'Apache License' in (REPO / 'LICENSE').read_text()


def test_readme_lists_executables():
    assert ('jumper_description', 'describe') in readme_executables()


@pytest.mark.parametrize('pkg,exe', readme_executables())
def test_executable_installed_and_starts(installed, pkg, exe):
    path = executable(pkg, exe)
    assert path.is_file(), f'{path} missing (README lists it)'
    assert os.access(path, os.X_OK)
    proc = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert 'usage' in (proc.stdout + proc.stderr).lower()


def test_installed_describe_finds_share_config(installed):
    proc = subprocess.run([str(executable('jumper_description', 'describe'))],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert str(INSTALL / 'jumper_description' / 'share') in proc.stdout
