"""The simulator's pacing (no rclpy): which sim time wall time allows, when real time is
dropped, and how long the stepping timer sleeps (docs/coupling.md).

Pacing never changes a result: chunk ends are pure functions of the model's state and the
heaters' thermal states (cycle_runner), and pacing only decides when a computed chunk's
samples and /clock are revealed. With ``realtime_factor`` r > 0 sim time follows wall time
x r; r = 0 runs as fast as possible while something moves (a spring's last cooling tail
included) and waits when the graph is idle: at rest with every heater off and cold (each
fraction below ``IDLE_FRACTION``: READY_S1, READY_S2 once the springs have cooled) sim
time stands still until a request (the hold of a snap or a reset) or a heater switch moves
it on, so a graph left idle does not race sim time ahead (it ran at 10x, 86 s of rest
before a first snap), a recording of one cycle holds the cycle, and where it waits is a
function of the state alone. At rest with a heater on (a spring at its saturation, a snap
that does not come) it runs at ``RESTING_PACE``: the sequencer's sim-time timeouts run,
and a heater left on by hand does not spin sim time away at full speed.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from enum import Enum
from typing import NamedTuple

TICK_S = 0.001                 # wall period of the stepping timer while there is work
REST_TICK_S = 0.5              # ... at rest at r > 0: /clock and the stream at 2 Hz
                               # (each message wakes every node: at 5 Hz the graph's idle
                               # cost was 1.5 % of a core more); requests, acks and driver
                               # states are served by callbacks, not by this tick
IDLE_TICK_S = 0.2              # ... held, paused or stopped (the /clock keepalive); also
                               # r = 0's rest tick (2 s of sim per tick at RESTING_PACE)
QS_TICK_S = 0.02               # ... quasistatic under moving fractions (r > 0: its 5 ms
                               # chunks are cheap, but at the idle period they fell behind
                               # real time)
RESTING_PACE = 10.0            # sim s per wall s at r = 0 at rest with a heater on
IDLE_FRACTION = 1e-9           # every fraction below this (and every heater off): idle.
                               # At rest a cooling fraction moves < 4e-9 /s (the chunking's
                               # 1e-9 per 0.25 s), the default design's from 1.2e-8: its
                               # tail to 1e-9 is 7.5 s of sim (30 chunks, computed at once)
MAX_LAG_S = 2.0                # wall s the sim may stay behind after a tick's work before
                               # it drops real time; less is caught up (holds, the rest
                               # tick, and the 20 kHz dynamics, which the simulator computes
                               # and publishes at 0.5-1x real time on the 2-core machine:
                               # 0.7-1.4 s behind after a FAST_CYCLE jump, caught up in
                               # the quasistatic phases; at 0.5 s real time was dropped
                               # and r = 1 ran at 0.58-0.63 of wall time)


class Rest(Enum):
    """What the structure and the heaters do (asked at r = 0 only: it costs a chunk-end
    computation)."""

    MOVING = 'moving'          # the structure or a fraction moves: as fast as possible
    PACED = 'paced'            # at rest with a heater on: RESTING_PACE
    IDLE = 'idle'              # at rest, every heater off and cold: sim time waits


class Anchor(NamedTuple):
    """Wall time ``wall`` showed sim time ``sim``; sim time advances at ``rate``."""

    wall: float
    sim: float
    rate: float


class Pacing:
    """Sim time against wall time for a realtime factor (0 = as fast as possible)."""

    def __init__(self, realtime_factor: float):
        self.rtf = float(realtime_factor)
        self.anchor: Anchor | None = None

    def restart(self, realtime_factor: float | None = None) -> None:
        """Pace anew from the next call (a new factor, an unpause, a reset)."""
        if realtime_factor is not None:
            self.rtf = float(realtime_factor)
        self.anchor = None

    def rate(self, rest: Callable[[], Rest]) -> float:
        """Sim s per wall s now (0: as fast as possible, or waiting when idle)."""
        if self.rtf > 0.0:
            return self.rtf
        return RESTING_PACE if rest() is Rest.PACED else 0.0

    def target(self, wall: float, t_pub: float, t_model: float,
               rest: Callable[[], Rest]) -> float:
        """The sim time wall time allows (inf: as fast as possible); ``t_pub``: the sim
        time published so far, where a new anchor starts; ``t_model``: the end of what is
        computed, which an idle graph at r = 0 reveals and then waits at."""
        if self.rtf > 0.0:
            rate = self.rtf
        else:
            kind = rest()
            if kind is not Rest.PACED:
                self.anchor = None
                return t_model if kind is Rest.IDLE else math.inf
            rate = RESTING_PACE
        if self.anchor is None or self.anchor.rate != rate:
            self.anchor = Anchor(wall, t_pub, rate)
        return self.anchor.sim + (wall - self.anchor.wall) * rate

    def keep_up(self, wall: float, t_pub: float) -> None:
        """After a tick's work: still more than MAX_LAG_S behind the pacing (the computation
        cannot keep up, a long hold) drops real time. Judged after the work, not before it:
        the published time lags by a tick period between ticks (0.5 s at rest), and a hold
        by its length; both are caught up, not dropped."""
        a = self.anchor
        if a is None:
            return
        if wall - a.wall - (t_pub - a.sim) / a.rate > MAX_LAG_S:
            self.anchor = Anchor(wall - MAX_LAG_S, t_pub, a.rate)

    def tick_period(self, *, held: bool, resting: bool, sync_ahead: bool,
                    quasistatic: bool, t_model: float, t_pub: float) -> float:
        """Wall s until the next tick: IDLE_TICK_S held, TICK_S while the structure moves (or
        as fast as possible), QS_TICK_S while it is quasistatic under moving fractions,
        REST_TICK_S at rest (r > 0; r = 0 rests at IDLE_TICK_S). ``sync_ahead``: a hold or a
        phase sync waits at the computed chunk's end ``t_model``: the tick comes when that
        end may be revealed (a rest tick would serve it late: r = 1 lost pace at every hold,
        a snap request waited up to a rest tick); at r = 0 the resting pace reveals it (an
        idle graph has revealed it already: t_model = t_pub)."""
        if held:
            return IDLE_TICK_S
        if resting:
            if sync_ahead:
                rate = self.rtf if self.rtf > 0.0 else RESTING_PACE
                return min(REST_TICK_S, max(TICK_S, (t_model - t_pub) / rate))
            return REST_TICK_S if self.rtf > 0.0 else IDLE_TICK_S
        if self.rtf == 0.0 or not quasistatic:
            return TICK_S
        return QS_TICK_S
