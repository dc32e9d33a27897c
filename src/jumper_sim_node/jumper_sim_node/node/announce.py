"""What the simulator announces on ``/jumper/sim/info``: the run (model, case, start,
design, rates) and where its snap stands, as one
:class:`jumper_actuation.protocol.info.SimInfo`."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from jumper_actuation.protocol.info import SimInfo
from jumper_actuation.protocol.phases import S1, SNAPPING
from jumper_sim_node.models.trajectory import STREAM_FIELDS


@dataclass
class SnapLog:
    """The snap in progress, from the published samples: its release (the onset, once
    the samples reach SNAPPING), when its tapes buckled (sim s, None until known), the
    snaps so far; back in S1 after leaving it, ready for the next."""

    release_time: float | None = None
    buckled_time: float | None = None
    count: int = 0
    left_s1: bool = False

    def see(self, phase: str, t_last: float, offset: float, onset: float, buckled: float,
            announce: Callable[[str], None]) -> None:
        """A batch of published samples, all in ``phase``, the last at engine time
        ``t_last``; ``onset``, ``buckled``: the engine's snap onset and buckling times (NaN:
        not yet), ``offset`` the engine's time origin. ``announce('release')``,
        ``announce('buckled')`` when that became known (in that order)."""
        if self.release_time is None and phase == SNAPPING:
            self.release_time = offset + onset
            self.count += 1
            announce('release')
        if self.release_time is not None and self.buckled_time is None \
                and t_last >= buckled:         # NaN (not buckled yet): False
            self.buckled_time = offset + buckled
            announce('buckled')
        if phase != S1:
            self.left_s1 = True
        elif self.left_s1:
            self.forget()                      # back in S1: ready for the next snap

    def forget(self) -> None:
        """No snap in progress (back in S1, or a reset); the count stays."""
        self.release_time = self.buckled_time = None
        self.left_s1 = False


def sim_info(p: dict, desc, realtime_factor: float, snap: SnapLog, *, paused: bool,
             stopped: str) -> SimInfo:
    """The info of a simulator with parameters ``p`` on design ``desc``."""
    return SimInfo(
        model=p['model'], case=p['case'], start=p['start'], description=desc.source,
        description_name=desc.name, publish_rate_hz=p['publish_rate_hz'],
        quasistatic_rate_hz=p['quasistatic_rate_hz'], realtime_factor=realtime_factor,
        total_mass_kg=desc.masses.total, corner_mass_kg=desc.masses.lumped,
        gravity_m_s2=desc.environment.gravity, eq15_factor=desc.eq15_factor,
        stream_fields=tuple(STREAM_FIELDS), release_time_s=snap.release_time,
        buckled_time_s=snap.buckled_time, snap_count=snap.count, paused=paused,
        stopped=stopped)
