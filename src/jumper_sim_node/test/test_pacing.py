"""pacing: sim time against wall time, dropping real time only beyond MAX_LAG_S, and the
stepping timer's period in each state (no rclpy)."""
from __future__ import annotations

import math

import pytest

from jumper_sim_node.node.pacing import (
    IDLE_TICK_S,
    MAX_LAG_S,
    QS_TICK_S,
    REST_TICK_S,
    RESTING_PACE,
    TICK_S,
    Pacing,
    Rest,
)


def never():
    raise AssertionError('resting() asked at r > 0')


def test_r1_follows_wall_time_from_the_published_time():
    p = Pacing(1.0)
    assert p.target(100.0, 3.0, 9.0, never) == 3.0          # anchored where it stands
    assert p.target(100.25, 3.1, 9.0, never) == pytest.approx(3.25)
    p.restart(2.0)                                         # a new factor: a new anchor
    assert p.target(200.0, 3.2, 9.0, never) == 3.2
    assert p.target(200.5, 3.3, 9.0, never) == pytest.approx(4.2)


def test_r0_runs_free_while_moving_and_at_the_resting_pace_at_rest_but_not_idle():
    p = Pacing(0.0)
    assert p.target(10.0, 5.0, 5.5, lambda: Rest.MOVING) == math.inf
    assert p.anchor is None
    assert p.target(10.0, 5.0, 5.5, lambda: Rest.PACED) == 5.0
    assert p.target(10.1, 5.0, 5.5, lambda: Rest.PACED) == \
        pytest.approx(5.0 + 0.1 * RESTING_PACE)
    assert p.target(10.2, 6.0, 6.5, lambda: Rest.MOVING) == math.inf and p.anchor is None


def test_r0_idle_reveals_what_is_computed_and_then_waits_whatever_the_wall_time():
    """An idle graph at r = 0 (at rest, every heater off): sim time stands at the end of
    what is computed, however much wall time passes (it ran at RESTING_PACE before: a
    graph left idle for 8.6 s stood at 86 s of sim time before its first snap)."""
    p = Pacing(0.0)
    for wall in (10.0, 11.0, 1e6):
        assert p.target(wall, 5.0, 5.25, lambda: Rest.IDLE) == 5.25
        assert p.anchor is None
    assert p.target(1e6, 5.25, 5.25, lambda: Rest.PACED) == 5.25   # a heater on: paced
    assert p.target(1e6 + 0.1, 5.25, 5.25, lambda: Rest.PACED) == \
        pytest.approx(5.25 + 0.1 * RESTING_PACE)
    assert p.target(1e6 + 0.2, 5.3, 5.5, lambda: Rest.IDLE) == 5.5 and p.anchor is None


def test_r1_never_asks_what_rests():
    p = Pacing(1.0)
    assert p.target(0.0, 0.0, 0.0, never) == 0.0
    assert p.rate(never) == 1.0


def test_a_lag_below_max_lag_is_caught_up_and_a_larger_one_dropped():
    p = Pacing(1.0)
    p.target(0.0, 0.0, 9.0, never)
    p.keep_up(0.5 * MAX_LAG_S, 0.0)                        # behind, within the bound
    assert p.target(0.5 * MAX_LAG_S, 0.0, 9.0, never) == pytest.approx(0.5 * MAX_LAG_S)
    p.keep_up(MAX_LAG_S + 3.0, 1.0)                        # 4 s behind: 2 s of it dropped
    assert p.target(MAX_LAG_S + 3.0, 1.0, 9.0, never) == pytest.approx(1.0 + MAX_LAG_S)
    p.keep_up(MAX_LAG_S + 3.0, 1.0 + MAX_LAG_S)            # caught up: nothing more dropped
    assert p.target(MAX_LAG_S + 4.0, 1.0 + MAX_LAG_S, 9.0, never) == \
        pytest.approx(2.0 + MAX_LAG_S)


def test_keep_up_without_an_anchor_does_nothing():
    p = Pacing(0.0)
    p.keep_up(1e6, 0.0)
    assert p.anchor is None


@pytest.mark.parametrize('rtf,state,period', [
    (1.0, {'held': True}, IDLE_TICK_S),
    (0.0, {'held': True}, IDLE_TICK_S),
    (1.0, {'resting': True}, REST_TICK_S),
    (0.0, {'resting': True}, IDLE_TICK_S),
    (1.0, {'quasistatic': True}, QS_TICK_S),
    (0.0, {'quasistatic': True}, TICK_S),
    (1.0, {}, TICK_S),                                  # the structure moves
    (0.0, {}, TICK_S),
])
def test_tick_period_in_each_state(rtf, state, period):
    kw = {'held': False, 'resting': False, 'sync_ahead': False, 'quasistatic': False,
          't_model': 1.0, 't_pub': 1.0}
    kw.update(state)
    assert Pacing(rtf).tick_period(**kw) == period


def test_a_sync_ahead_at_rest_ticks_when_its_chunk_end_may_be_revealed():
    kw = {'held': False, 'resting': True, 'sync_ahead': True, 'quasistatic': True}
    assert Pacing(1.0).tick_period(t_model=1.1, t_pub=1.0, **kw) == pytest.approx(0.1)
    assert Pacing(0.5).tick_period(t_model=1.1, t_pub=1.0, **kw) == pytest.approx(0.2)
    assert Pacing(0.0).tick_period(t_model=1.1, t_pub=1.0, **kw) == \
        pytest.approx(0.1 / RESTING_PACE)
    assert Pacing(1.0).tick_period(t_model=9.0, t_pub=1.0, **kw) == REST_TICK_S
    assert Pacing(1.0).tick_period(t_model=1.0, t_pub=1.0, **kw) == TICK_S
