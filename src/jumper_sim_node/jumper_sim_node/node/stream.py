"""The simulator's samples on their way out: computed, revealed as sim time reaches them,
then published (pure: no rclpy).

The model computes a chunk of samples ahead; with ``realtime_factor`` r > 0 they are
revealed only as wall time reaches them (``Pacing.target``), so that /clock and the data
never run ahead of the wall clock times r. Revealed samples wait in the outbox until the
node publishes them, one message per run of equal phase.
"""
from __future__ import annotations

EPS_S = 1e-12                  # sample times are multiples of 1/rate: a rounding margin


class Revealed:
    """``queue``: samples computed but not revealed yet (engine time); ``outbox``: revealed,
    not published yet; ``t_pub``: the sim time revealed (what /clock says)."""

    def __init__(self, first):
        self.queue: list = [first]
        self.outbox: list = []
        self.t_pub = 0.0

    def reveal(self, target: float, offset: float) -> None:
        """Move the queued samples up to sim time ``target`` (engine time + ``offset``)
        into the outbox; ``t_pub`` follows the last one moved."""
        n = 0
        while n < len(self.queue) and self.queue[n].t + offset <= target + EPS_S:
            n += 1
        if n == 0:
            return
        self.outbox.extend(self.queue[:n])
        self.t_pub = max(self.t_pub, self.queue[n - 1].t + offset)
        self.queue = self.queue[n:]

    def take_runs(self) -> list:
        """The outbox, emptied, as runs of samples of equal phase, in order."""
        batch, self.outbox = self.outbox, []
        runs, start = [], 0
        for i in range(1, len(batch) + 1):
            if i == len(batch) or batch[i].phase != batch[start].phase:
                runs.append(batch[start:i])
                start = i
        return runs

    def restart(self, first, t: float) -> None:
        """After a reset: the stream starts again with sample ``first``; sim time never goes
        back (it stays at least ``t``)."""
        self.queue = [first]
        self.t_pub = max(self.t_pub, t)
