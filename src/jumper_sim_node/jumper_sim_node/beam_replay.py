"""A precomputed snap trajectory replayed with the cycle API (beam model, paper mode).

Stand-in until the beam model runs the whole cycle on ``cycle_engine``: held at the snap
start angle until :meth:`ReplayCycle.release`, then the samples of
``beam.simulate_beam_snap(...).trajectory`` on sim time; after the last sample the structure
rests in S2 (the replay covers the snap only). It has the attributes the simulator and
``cycle_runner.CycleRunner`` use: ``advance``, ``release``, ``reset``, ``t``, ``phase``,
``quasistatic``, ``state``, ``phase_log``, ``snap_onset_time``, ``sample_rate_hz``,
``quasistatic_rate_hz``.
"""
from __future__ import annotations

import math

import numpy as np

from .trajectory import STREAM_FIELDS

#: sample attributes that a Trajectory row does not carry (nan unless in the extras)
_EXTRA = ('theta', 'theta_dot', 'z', 'z_dot', 'x1', 'x1_dot', 'f1_force', 'x2', 'x2_dot',
          'f2_force', 'm_tape', 'm_leaf', 'ground_force_per_foot')
_FROM_EXTRAS = (('theta', 'theta'), ('theta', 'theta_bottom'), ('theta_dot', 'theta_dot'),
                ('z', 'z_feet'), ('ground_force_per_foot', 'ground_force_per_foot'))


class RowSample:
    """A sample of a replayed Trajectory with the attribute names of CycleSample."""

    def __init__(self, row, phase, extras: dict, i: int):
        for j, f in enumerate(STREAM_FIELDS):
            setattr(self, f, float(row[j]))
        self.contact = bool(row[1] > 0.5)
        self.phase = phase
        for name in _EXTRA:
            setattr(self, name, float('nan'))
        for name, key in _FROM_EXTRAS:
            series = extras.get(key)
            if not math.isfinite(getattr(self, name)) and series is not None \
                    and len(series) > i:
                setattr(self, name, float(series[i]))


class ReplayCycle:
    def __init__(self, traj, sample_rate_hz: float, quasistatic_rate_hz: float):
        self.sample_rate_hz = float(sample_rate_hz)
        self.quasistatic_rate_hz = float(quasistatic_rate_hz)
        self.rows = traj.stream_rows()
        self.rows[:, 0] -= traj.release_time
        self.qs_dt = 1.0 / quasistatic_rate_hz
        self.extras = traj.extras or {}
        self.reset()

    def reset(self, start: str | None = None) -> None:
        if start not in (None, 'paper'):
            raise ValueError("the beam replay starts 'paper' only")
        self.t = 0.0
        self.released_at = None
        self.index = 0
        self.phase = 'S1'
        self.phase_log = [('S1', 0.0)]
        self._next_hold = self.qs_dt      # the state at 0 is the start sample

    @property
    def quasistatic(self) -> bool:
        return self.released_at is None or self.index >= len(self.rows)

    @property
    def state(self) -> RowSample:
        i = 0 if self.released_at is None else min(self.index, len(self.rows) - 1)
        s = RowSample(self.rows[i], self.phase, self.extras, i)
        s.t = self.t
        return s

    @property
    def snap_onset_time(self) -> float:
        return float('nan') if self.released_at is None else self.released_at

    def _set_phase(self, phase, t):
        if phase != self.phase:
            self.phase = phase
            self.phase_log.append((phase, t))

    def release(self):
        if self.released_at is not None:
            raise ValueError('already released')
        self.released_at = self.t
        self._set_phase('SNAPPING', self.t)
        # the row at the release instant is the held state, already streamed (releases
        # happen at chunk ends, on the hold grid, or at the start state)
        self.index = int(np.searchsorted(self.rows[:, 0], 1e-12, side='right'))

    def _hold(self, t_target, i, out):
        while self._next_hold <= t_target + 1e-12:
            out.append(RowSample(self.rows[i], self.phase, self.extras, i))
            out[-1].t = self._next_hold
            self._next_hold += self.qs_dt

    def advance(self, t_target, xi1, xi2):
        out = []
        if self.quasistatic:
            self._hold(t_target, 0 if self.released_at is None else len(self.rows) - 1, out)
            self.t = t_target
            return out
        while self.index < len(self.rows):
            t = self.released_at + self.rows[self.index, 0]
            if t > t_target:
                break
            self._set_phase('SNAPPING' if self.rows[self.index, 1] > 0.5 else 'AIRBORNE', t)
            out.append(RowSample(self.rows[self.index], self.phase, self.extras, self.index))
            out[-1].t = t
            self.index += 1
        if self.index >= len(self.rows):
            self._set_phase('S2', t_target)
            self._next_hold = (math.floor(t_target / self.qs_dt) + 1) * self.qs_dt
        self.t = t_target
        return out


def make_replay(desc, case: str, sample_rate_hz: float, quasistatic_rate_hz: float):
    from .beam import simulate_beam_snap
    traj = simulate_beam_snap(desc, case, gravity=desc.environment.gravity,
                              sample_rate_hz=sample_rate_hz).trajectory
    return ReplayCycle(traj, sample_rate_hz, quasistatic_rate_hz)
