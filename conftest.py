"""Fixtures shared by the packages' unit tests (src/*/test) and tests/."""
from __future__ import annotations

import pytest


@pytest.fixture(scope='module')
def rclpy_context(tmp_path_factory):
    """An rclpy Context of its own, without discovery (no DDS traffic), logs in a temp
    directory; shut down after the module."""
    mp = pytest.MonkeyPatch()
    mp.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'OFF')
    mp.setenv('ROS_LOG_DIR', str(tmp_path_factory.mktemp('ros_log')))
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
        mp.undo()


@pytest.fixture(scope='session', autouse=True)
def user_cache(tmp_path_factory):
    """The tests' own user cache directory (XDG_CACHE_HOME, also for the CLIs they start):
    a report cached by a user's run is never what a test reads."""
    mp = pytest.MonkeyPatch()
    mp.setenv('XDG_CACHE_HOME', str(tmp_path_factory.mktemp('xdg_cache')))
    yield
    mp.undo()
