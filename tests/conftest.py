"""Shared fixtures of the cross-package integration tests (tests/)."""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
INSTALL = REPO / 'install'


def readme_executables() -> list[tuple[str, str]]:
    """(package, executable) rows of the README's executables table."""
    text = (REPO / 'README.md').read_text()
    block = text.split('<!-- executables:begin -->')[1].split('<!-- executables:end -->')[0]
    rows = []
    for line in block.splitlines():
        m = re.match(r'\|\s*`?(jumper_\w+)`?\s*\|\s*`?([\w-]+)`?\s*\|', line)
        if m:
            rows.append((m.group(1), m.group(2)))
    return rows


def executable(package: str, name: str) -> Path:
    """Path of a colcon-installed executable: what `ros2 run package name` runs."""
    return INSTALL / package / 'lib' / package / name


@pytest.fixture(scope='session')
def installed():
    if not (INSTALL / 'setup.bash').is_file():
        pytest.fail('install/ is missing: run `make build` (make test does it)')
    if 'AMENT_PREFIX_PATH' not in os.environ:
        pytest.fail('install/setup.bash is not sourced: run through `make test`')
    return INSTALL


# ---------------------------------------------------------------------------------------
# Node-graph fixtures (tests/graph.py): isolated DDS per session, processes per test.
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope='session')
def ros_env(installed, tmp_path_factory):
    """DDS isolation of this test session: a domain id in 10-59 that no other process on
    this host holds (graph.session_domain_id, a lock-file allocator)."""
    import graph as graph_mod
    return graph_mod.setup_environment(log_dir=str(tmp_path_factory.mktemp('ros_log')))


@pytest.fixture
def graph(ros_env, tmp_path):
    """A :class:`graph.Graph` whose processes are all stopped after the test."""
    import graph as graph_mod
    g = graph_mod.Graph(tmp_path / 'nodes')
    try:
        yield g
    finally:
        g.stop_all()


@pytest.fixture
def probe(ros_env):
    """A test-side rclpy node spun in a background thread."""
    import graph as graph_mod
    p = graph_mod.Probe()
    try:
        yield p
    finally:
        p.close()


@pytest.fixture
def cpu_hogs():
    """4 busy CPU processes for the duration of a test (graph.cpu_hogs)."""
    import graph as graph_mod
    with graph_mod.cpu_hogs(4) as procs:
        yield procs
