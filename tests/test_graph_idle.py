"""Sim time that waits (issue 26): at realtime_factor 0 an idle graph (at rest, every heater
off and cold) holds sim time still, before the first snap and after a cycle, while /clock
goes on at the keepalive rate; a request moves it on from there. (It ran at 10x real time
before: 98 s of sim in 9.8 s of idle wall time.)"""
from __future__ import annotations

import graph as G
import pytest

from jumper_sim_node.node.pacing import IDLE_FRACTION

pytestmark = pytest.mark.integration

STANDING = 6               # /clock keepalives (5 Hz wall) that must show one sim time


def _clock(m):
    return m.clock.sec + 1e-9 * m.clock.nanosec


def test_an_idle_graph_at_r0_holds_sim_time_still(graph, probe, tmp_path):
    import rclpy.qos as q
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from jumper_actuation.laws.heater import thermal_of
    latched = q.QoSProfile(depth=10, reliability=q.ReliabilityPolicy.RELIABLE,
                           durability=q.DurabilityPolicy.TRANSIENT_LOCAL)
    seen = G.watch(probe)
    clock = probe.collect('/clock', Clock, 10, _clock)
    states = {d: probe.collect(f'/jumper/{d}/state', JointState, latched,
                               lambda m, d=d: thermal_of(m, d))
              for d in ('f1', 'f2_left', 'f2_right')}
    G.start_jumper(graph, G.write_description(tmp_path / 'fast.yaml'), realtime_factor=0.0)
    G.wait_state(probe, seen, 'READY_S1', 60.0, graph)

    def standing(what):
        """The sim time t that STANDING fresh /clock messages in a row all show."""
        since = len(clock)

        def still():
            last = clock[max(since, len(clock) - STANDING):]
            return (last[0],) if len(last) == STANDING and len(set(last)) == 1 else None
        return probe.wait_for(still, 60.0, what)[0]

    assert standing('sim time standing before the snap') == 0.0
    jump = G.full_cycle(probe, seen, graph, 120.0)
    assert jump['snap'] == 1
    # after the cycle: the springs cool down to IDLE_FRACTION, then sim time stands again
    t = standing('sim time standing after the cycle')
    assert t > jump['landing_time_s']
    for d, got in states.items():
        state, tc = got[-1]
        assert not state.heating and state.t0 <= t
        assert state.at(t, tc) < IDLE_FRACTION, (d, state.at(t, tc))
    assert standing('sim time still standing') == t
