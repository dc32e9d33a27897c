"""Contact force, liftoff and jump metrics of a sampled :class:`Trajectory` (Santer Eqs. 15-17).

THE analysis functions: the report, the live analysis node, the offline bag analysis and the
beam-model rows all call these on a ``jumper_sim_node.trajectory.Trajectory`` (or, online, on
rows of ``trajectory.STREAM_FIELDS`` through :class:`LiftoffDetector`, which gives bit-for-bit
the same :class:`JumpResult` as :func:`jump_metrics` on the same rows).

Definitions (shared/physics-notes.md, "Contact force and liftoff"):

* ground force per foot by the vertical momentum balance of the whole structure (two feet
  carry it): ``F = total_mass * (a_com + gravity) / 2``, positive = the ground pushes up.
  ``gravity`` is the one that acted in the dynamics (``traj.gravity``; 0 for the paper's
  Eq. 4).
* Eq. 15 with its sign: ``R = -eq15_factor * corner_mass * (a_bottom + a_top)``, negative at
  release and rising to zero. For the PRB model with gravity 0 it is ``-eq15_factor`` times
  the momentum force, so both cross zero at the same instant.
* liftoff: the first crossing of the momentum-balance force from > 0 to <= 0 (with a
  ``ZERO_FORCE_TOL_N`` = 1e-9 N allowance for rounding in flight) between two
  samples at or after ``release_time``; the time is linearly interpolated between the two
  samples (when the later sample is already airborne, where the force is identically 0,
  the line through the last two contact samples is used instead, see :func:`_fraction`),
  and ``ke_vertical`` and ``v_com`` are interpolated linearly at that time.
* Eq. 17: ``jump_height_eq17 = ke_vertical(liftoff) / (total_mass * g)``; ``g`` is the
  gravity of the conversion into height (default 9.81 m/s^2, or the description's), kept
  separate from the dynamics' gravity. ``jump_height_com = v_com(liftoff)^2 / (2 g)``, the
  ballistic height of the centre of mass (what a camera sees; lower than Eq. 17 because
  Eq. 17 also counts internal vertical vibration).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from jumper_sim_node.trajectory import (STREAM_FIELDS, Trajectory, com_ballistic_height,
                                      eq15_contact_force, eq17_height)

G_EQ17 = 9.81   # m/s^2, default gravity of the energy-to-height conversion (Eq. 17)
#: A force at or below this counts as "<= 0" (N): in flight the momentum-balance force is 0
#: only up to rounding (|F| ~ 1e-15 N), which must not hide the liftoff.
ZERO_FORCE_TOL_N = 1e-9

_IDX = {name: i for i, name in enumerate(STREAM_FIELDS)}


@dataclass(frozen=True)
class JumpResult:
    """Jump metrics of one trajectory (SI). NaN fields never occur: no liftoff -> no result."""

    liftoff_time_s: float        # absolute, on the trajectory's time axis
    transition_time_s: float     # liftoff - release_time (Table 1 "t")
    vertical_ke_j: float         # ke_vertical at liftoff (Eq. 16, Table 1 "Vert. KE")
    jump_height_eq17_m: float    # vertical_ke / (total_mass g)  (Eq. 17, Table 1 "s")
    jump_height_com_m: float     # v_com(liftoff)^2 / (2 g)
    peak_contact_force_n: float  # max momentum-balance force per foot, release .. liftoff
    model: str
    case: str

    def as_dict(self) -> dict:
        return asdict(self)


def momentum_force(total_mass: float, a_com, gravity: float):
    """Ground force per foot from the vertical momentum balance, N (positive = pushing up)."""
    return total_mass * (np.asarray(a_com, dtype=float) + gravity) / 2.0


def contact_force_momentum(traj: Trajectory) -> np.ndarray:
    """Momentum-balance ground force per foot at every sample, N."""
    return momentum_force(traj.total_mass, traj.a_com, traj.gravity)


def contact_force_eq15(traj: Trajectory) -> np.ndarray:
    """Eq. 15 with its sign, R = -b/(b + 2 L2) m (a_b + a_t), N (negative at release)."""
    return eq15_contact_force(traj.eq15_factor, traj.corner_mass, traj.a_bottom, traj.a_top)


def _fraction(fm, tm, f0, t0, f1, t1, release_time) -> float:
    """Where in [t0, t1] the force reaches zero, as a fraction s of the interval.

    The later sample still in contact (f1 < 0): the zero of the line through the two
    samples. The later sample airborne (f1 = 0 up to rounding: there is no ground force in
    flight, so the line through it would put liftoff at t1, an O(h) error): the zero of the
    line through the last two contact samples (tm, fm), (t0, f0), clipped to [t0, t1]
    (O(h^2), like the interpolation)."""
    if abs(f1) <= ZERO_FORCE_TOL_N and fm is not None and tm >= release_time and fm > f0:
        t_star = t0 + f0 * (t0 - tm) / (fm - f0)
        return min(max((t_star - t0) / (t1 - t0), 0.0), 1.0)
    return f0 / (f0 - f1)


def _make_result(*, total_mass, fm, tm, f0, f1, t0, t1, ke0, ke1, v0, v1, peak,
                 release_time, g, model, case) -> JumpResult:
    """The one place where a JumpResult is built from the samples around liftoff."""
    s = _fraction(fm, tm, f0, t0, f1, t1, release_time)
    t_lo = t0 + s * (t1 - t0)
    ke = ke0 + s * (ke1 - ke0)
    v = v0 + s * (v1 - v0)
    return JumpResult(
        liftoff_time_s=float(t_lo), transition_time_s=float(t_lo - release_time),
        vertical_ke_j=float(ke), jump_height_eq17_m=float(eq17_height(ke, total_mass, g)),
        jump_height_com_m=float(com_ballistic_height(v, g)),
        peak_contact_force_n=float(peak), model=model, case=case)


def _first_crossing(force: np.ndarray, t: np.ndarray, release_time: float):
    """Index i of the first pair (i-1, i) with both samples at/after release, force[i-1] > 0
    and force[i] <= 0; None if none."""
    if len(force) < 2:
        return None
    ok = ((t[:-1] >= release_time) & (force[:-1] > ZERO_FORCE_TOL_N)
          & (force[1:] <= ZERO_FORCE_TOL_N))
    hits = np.flatnonzero(ok)
    return int(hits[0]) + 1 if hits.size else None


def locate_liftoff(traj: Trajectory):
    """Liftoff time (s, absolute, linearly interpolated) or None if the force never crosses."""
    force = contact_force_momentum(traj)
    t = np.asarray(traj.t, dtype=float)
    i = _first_crossing(force, t, traj.release_time)
    if i is None:
        return None
    fm, tm = (float(force[i - 2]), float(t[i - 2])) if i >= 2 else (None, None)
    s = _fraction(fm, tm, float(force[i - 1]), float(t[i - 1]), float(force[i]), float(t[i]),
                  traj.release_time)
    return float(t[i - 1] + s * (t[i] - t[i - 1]))


def jump_metrics(traj: Trajectory, *, model: str | None = None, case: str | None = None,
                 g: float = G_EQ17):
    """:class:`JumpResult` of ``traj`` or None when it has no liftoff. ``model``/``case``
    default to the trajectory's labels; ``g`` converts energy into height (Eq. 17)."""
    force = contact_force_momentum(traj)
    t = np.asarray(traj.t, dtype=float)
    i = _first_crossing(force, t, traj.release_time)
    if i is None:
        return None
    window = force[:i][t[:i] >= traj.release_time]
    ke, v = np.asarray(traj.ke_vertical, dtype=float), np.asarray(traj.v_com, dtype=float)
    fm, tm = (float(force[i - 2]), float(t[i - 2])) if i >= 2 else (None, None)
    return _make_result(
        total_mass=traj.total_mass, fm=fm, tm=tm, f0=float(force[i - 1]), f1=float(force[i]),
        t0=float(t[i - 1]), t1=float(t[i]), ke0=float(ke[i - 1]), ke1=float(ke[i]),
        v0=float(v[i - 1]), v1=float(v[i]), peak=float(np.max(window)),
        release_time=traj.release_time, g=g,
        model=traj.model if model is None else model, case=traj.case if case is None else case)


class LiftoffDetector:
    """Online liftoff detection on rows of ``STREAM_FIELDS`` fed one at a time.

    ``feed(row)`` returns None until the row that completes the first force crossing after
    ``release_time``, then the :class:`JumpResult` (the same as :func:`jump_metrics` on the
    same rows); later rows return None until :meth:`reset`.
    """

    def __init__(self, *, total_mass: float, gravity: float, release_time: float = 0.0,
                 g: float = G_EQ17, model: str = '', case: str = ''):
        self.total_mass = float(total_mass)
        self.gravity = float(gravity)
        self.release_time = float(release_time)
        self.g = float(g)
        self.model = model
        self.case = case
        self.reset()

    def reset(self, release_time: float | None = None) -> None:
        """Forget everything (a new snap); optionally a new release time."""
        if release_time is not None:
            self.release_time = float(release_time)
        self._prev = None           # (t, force, ke, v_com) of the previous row
        self._prev2 = None          # (t, force) of the row before it
        self._peak = -math.inf
        self.result = None

    @property
    def done(self) -> bool:
        return self.result is not None

    def feed(self, row):
        """One row (sequence in STREAM_FIELDS order); the JumpResult on liftoff, else None."""
        if self.result is not None:
            return None
        t = float(row[_IDX['t']])
        force = float(momentum_force(self.total_mass, float(row[_IDX['a_com']]),
                                     self.gravity))
        ke, v = float(row[_IDX['ke_vertical']]), float(row[_IDX['v_com']])
        prev, prev2 = self._prev, self._prev2
        self._prev = (t, force, ke, v)
        self._prev2 = None if prev is None else (prev[0], prev[1])
        if prev is None or prev[0] < self.release_time:
            if t >= self.release_time:
                self._peak = max(self._peak, force)
            return None
        if prev[1] > ZERO_FORCE_TOL_N and force <= ZERO_FORCE_TOL_N:
            self.result = _make_result(
                total_mass=self.total_mass, fm=None if prev2 is None else prev2[1],
                tm=None if prev2 is None else prev2[0], f0=prev[1], f1=force, t0=prev[0], t1=t,
                ke0=prev[2], ke1=ke, v0=prev[3], v1=v, peak=self._peak,
                release_time=self.release_time, g=self.g, model=self.model, case=self.case)
            return self.result
        self._peak = max(self._peak, force)
        return None

    def feed_many(self, rows):
        """Feed rows in order; the JumpResult if one of them completes liftoff, else None."""
        for row in np.asarray(rows, dtype=float).reshape(-1, len(STREAM_FIELDS)):
            out = self.feed(row)
            if out is not None:
                return out
        return None


__all__ = ['G_EQ17', 'ZERO_FORCE_TOL_N', 'JumpResult', 'LiftoffDetector', 'contact_force_eq15',
           'contact_force_momentum', 'jump_metrics', 'locate_liftoff', 'momentum_force']
