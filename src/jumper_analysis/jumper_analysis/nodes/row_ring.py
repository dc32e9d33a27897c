"""The analysis node's bounded memory of the stream: the latest rows in one array.

A snap's release time (``/jumper/sim/info``) can arrive after the first rows of the snap, so
the node keeps the latest ``capacity`` rows and, once the release is known, replays them
from the last row before it. One preallocated ``(capacity, width)`` float array holds them:
the memory is bounded by ``capacity * width * 8`` bytes plus nothing per row (a deque of
row views kept each message's array alive and a Python object per row, ~2.5x the data).
"""
from __future__ import annotations

import numpy as np


class RowRing:
    """The latest ``capacity`` rows of ``width`` floats, oldest first on read."""

    def __init__(self, capacity: int, width: int):
        if capacity < 1 or width < 1:
            raise ValueError(f'capacity and width must be >= 1, got {capacity}, {width}')
        self.rows = np.empty((capacity, width))
        self.written = 0                  # rows ever written; the next goes to written % cap

    @property
    def capacity(self) -> int:
        return self.rows.shape[0]

    def __len__(self) -> int:
        return min(self.written, self.capacity)

    def extend(self, rows: np.ndarray) -> None:
        rows = np.asarray(rows, dtype=float).reshape(-1, self.rows.shape[1])
        cap = self.capacity
        if len(rows) >= cap:
            rows = rows[-cap:]
            self.written += len(rows) - cap     # only the last cap rows are kept
        start = self.written % cap
        first = min(cap - start, len(rows))
        self.rows[start:start + first] = rows[:first]
        self.rows[:len(rows) - first] = rows[first:]
        self.written += len(rows)

    def ordered(self) -> np.ndarray:
        """The kept rows, oldest first (a copy)."""
        if self.written <= self.capacity:
            return self.rows[:self.written].copy()
        start = self.written % self.capacity
        return np.concatenate((self.rows[start:], self.rows[:start]))

    def from_last_before(self, t: float) -> np.ndarray:
        """The kept rows from the newest one whose time (column 0) is before ``t`` on (all
        of them when none is)."""
        rows = self.ordered()
        before = np.flatnonzero(rows[:, 0] < t)
        return rows[before[-1]:] if before.size else rows
