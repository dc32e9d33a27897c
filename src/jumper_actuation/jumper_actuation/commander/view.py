"""What a client knows of the graph, from the latched topics (pure: no rclpy).

* the current sequencer state (``/jumper/sequencer/status``, transient local depth 1): what
  :meth:`GraphView.state` answers, and every status received after it (a depth-1 topic
  may skip a state that is left at once, never the one it rests in);
* the transitions (``/jumper/sequencer/history``) from the moment the client matched the
  sequencer (read volatile: the topic's replay of up to 50 old transitions arrives in
  pieces, and a mark taken in the middle of it once let an old cycle's RESETTING pass for
  the answer to a refused reset), in arrival order (one writer: publication order); a
  command marks both counts before it asks, and waits for a state *entered after the mark*
  (:meth:`GraphView.entered`), so no earlier visit of that state answers it;
* the latest jump (``/jumper/jump``) and the simulator's info (``/jumper/sim/info``): a
  snap's result is the jump whose ``snap`` count exceeds the count before the snap
  (:meth:`GraphView.snap_count`), never an older one.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from jumper_actuation.sequencing.sequencer import FAULT


@dataclass(frozen=True)
class Transition:
    """One entry of the sequencer's history: ``index`` in arrival order (0, 1, ...)."""

    index: int
    state: str
    reason: str
    seq: int = 0
    came_from: str = ''


@dataclass(frozen=True)
class Mark:
    """The counts of transitions and of statuses received at one moment."""

    history: int = 0
    status: int = 0


@dataclass
class GraphView:
    status: tuple | None = None                  # (state, reason) now
    statuses: list = field(default_factory=list)  # every (state, reason) received
    history: list = field(default_factory=list)  # Transition, in arrival order
    jump: dict | None = None                     # KeyValues of the latest /jumper/jump
    info: dict | None = None                     # the latest /jumper/sim/info

    # ------------------------------------------------------------------ updates
    def on_status(self, state: str, reason: str) -> None:
        self.status = (state, reason)
        self.statuses.append(self.status)

    def on_transition(self, state: str, reason: str, values: dict) -> Transition:
        seq = values.get('seq', 0.0)
        t = Transition(len(self.history), state, reason,
                       int(seq) if isinstance(seq, float) and math.isfinite(seq) else 0,
                       str(values.get('from', '')))
        self.history.append(t)
        return t

    def on_jump(self, values: dict) -> None:
        self.jump = values

    def on_info(self, text: str) -> bool:
        """The simulator's info JSON; False (and nothing kept) when it is not an object."""
        try:
            info = json.loads(text)
        except ValueError:
            return False
        if not isinstance(info, dict):
            return False
        self.info = info
        return True

    # ------------------------------------------------------------------ queries
    def state(self) -> str | None:
        return None if self.status is None else self.status[0]

    def mark(self) -> Mark:
        """The counts now: what :meth:`entered` waits after."""
        return Mark(len(self.history), len(self.statuses))

    def entered(self, state: str, since: Mark, came_from: str | None = None):
        """The first transition into ``state`` after ``since`` (from ``came_from``, when
        given), else a status of ``state`` received after it (a Transition with index -1;
        not when ``came_from`` is asked: a status does not say where it came from), or
        None."""
        for t in self.history[since.history:]:
            if t.state == state and (came_from is None or t.came_from == came_from):
                return t
        if came_from is None:
            for got, reason in self.statuses[since.status:]:
                if got == state:
                    return Transition(-1, got, reason)
        return None

    def fault(self, since: Mark):
        """The first FAULT entered after ``since``, or None."""
        return self.entered(FAULT, since)

    def snap_count(self) -> int:
        """Snaps the simulator has started (its info), or that have a jump result."""
        counts = [0]
        if self.info is not None and isinstance(self.info.get('snap_count'), int):
            counts.append(self.info['snap_count'])
        if self.jump is not None and isinstance(self.jump.get('snap'), float):
            counts.append(int(self.jump['snap']))
        return max(counts)

    def jump_after(self, count: int) -> dict | None:
        """The latest jump when it belongs to a snap after the first ``count`` ones."""
        if self.jump is None or not isinstance(self.jump.get('snap'), float):
            return None
        return self.jump if self.jump['snap'] > count else None
