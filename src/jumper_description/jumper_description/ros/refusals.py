"""Refused input of a node, said without flooding the log.

Every node validates what it receives (driver states, acks, /jumper/sim/info, kinematics)
and uses nothing it refuses. A publisher that keeps sending the same bad message must not
fill the log, and no refusal may go unsaid: each cause is logged at its 1st, 11th, 101st
and 1001st time, with the count so far.
"""
from __future__ import annotations

#: the counts (0-based) at which a cause is logged again
LOGGED_AGAIN = (10, 100, 1000)


class Refusals:
    """``refuse(cause, detail)``: count a refusal of ``cause`` and log it (a warning on
    ``logger``, e.g. a node's ``get_logger()``) the first time and at :data:`LOGGED_AGAIN`."""

    def __init__(self, logger):
        self.logger = logger
        self.counts: dict[str, int] = {}

    def __call__(self, cause: str, detail: str) -> None:
        n = self.counts.get(cause, 0)
        self.counts[cause] = n + 1
        if n == 0 or n in LOGGED_AGAIN:
            self.logger.warning(f'refused ({cause}, {n + 1}x): {detail}')
