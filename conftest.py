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
