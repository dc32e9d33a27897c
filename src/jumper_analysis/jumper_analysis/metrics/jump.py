"""Contact force, liftoff and jump metrics of a sampled :class:`Trajectory` (Santer Eqs. 15-17).

THE analysis functions: the report, the live analysis node, the offline bag analysis and the
beam-model rows all call these on a ``jumper_sim_node.models.trajectory.Trajectory`` (or, online, on
rows of ``trajectory.STREAM_FIELDS``). Two readings of "liftoff", each written once:

* **the jump** (:class:`JumpDetector`, :func:`snap_jump`): the twin's definition, the snap's
  flight with the highest centre-of-mass apex (``jumper_sim_node.cycle.flights``, which the
  simulator's phases follow too); the live analysis node and ``analyze_bag`` report it. The
  detector is fed rows one at a time (online) and ``snap_jump`` feeds it a whole trajectory,
  so live and offline give the same :class:`SnapJump` on the same rows.
* **the paper's liftoff** (:func:`jump_metrics`): Table 1's, the first vanishing of the foot
  reaction after the release; the report's Table 1 rows keep it, so they stay comparable
  with the paper (for the default design the two coincide).

Definitions (docs/models.md, "The jump"):

* ground force per foot by the vertical momentum balance of the whole structure (two feet
  carry it): ``F = total_mass * (a_com + gravity) / 2``, positive = the ground pushes up.
  ``gravity`` is the one that acted in the dynamics (``traj.gravity``; 0 for the paper's
  Eq. 4).
* Eq. 15 with its sign: ``R = -eq15_factor * corner_mass * (a_bottom + a_top)``, negative at
  release and rising to zero. For the PRB model with gravity 0 it is ``-eq15_factor`` times
  the momentum force, so both cross zero at the same instant.
* a liftoff: a crossing of the momentum-balance force from > 0 to <= 0 (with a
  ``ZERO_FORCE_TOL_N`` = 1e-9 N allowance for rounding in flight) between two
  samples at or after ``release_time`` (the paper's: the first one; the jump's: the one that
  starts the jump flight, whose samples have the contact flag 0); the time is linearly
  interpolated between the two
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

from jumper_sim_node.cycle.flights import LANDING, FlightLog
from jumper_sim_node.models.trajectory import (
    STREAM_FIELDS,
    Trajectory,
    com_ballistic_height,
    eq15_contact_force,
    eq17_height,
)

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


#: A flight's measured COM rise and its Eq. 17 height farther apart than this factor: the
#: result carries a warning (Eq. 17 counts internal vibration as height; a factor 2 is not
#: vibration any more but a sign that the flight taken is not the one the structure made).
PLAUSIBLE_FACTOR = 2.0


@dataclass(frozen=True)
class SnapJump(JumpResult):
    """The jump (jumper_sim_node.cycle.flights): the :class:`JumpResult` at the jump flight's
    liftoff, with its flight and the snap's precursor flights (the window's others)."""

    landing_time_s: float = math.nan      # the touchdown that ends the jump flight
    flight_time_s: float = math.nan
    com_rise_m: float = math.nan          # measured: highest COM sample in the air - liftoff
    precursor_flights: int = 0
    precursor_air_time_s: float = 0.0
    precursor_largest_rise_m: float = 0.0
    buckled_time_s: float = math.nan      # the tapes had buckled (paper mode: the release)
    warning: str = ''                     # '' or why the figures look implausible


def plausibility(eq17_m: float, com_rise_m: float) -> str:
    """'' when the Eq. 17 height and the measured COM rise of one flight agree within
    PLAUSIBLE_FACTOR, else the warning text."""
    lo, hi = sorted((eq17_m, com_rise_m))
    if lo > 0.0 and hi <= PLAUSIBLE_FACTOR * lo:
        return ''
    return (f'Eq. 17 height {eq17_m:.4g} m and the measured COM rise {com_rise_m:.4g} m of '
            f'the same flight differ by more than a factor {PLAUSIBLE_FACTOR:g}')


def momentum_force(total_mass: float, a_com, gravity: float):
    """Ground force per foot from the vertical momentum balance, N (positive = pushing up)."""
    return total_mass * (np.asarray(a_com, dtype=float) + gravity) / 2.0


def contact_force_momentum(traj: Trajectory) -> np.ndarray:
    """Momentum-balance ground force per foot at every sample, N."""
    return momentum_force(traj.total_mass, traj.a_com, traj.gravity)


def contact_force_eq15(traj: Trajectory) -> np.ndarray:
    """Eq. 15 with its sign, R = -b/(b + 2 L2) m (a_b + a_t), N (negative at release)."""
    return eq15_contact_force(traj.eq15_factor, traj.corner_mass, traj.a_bottom, traj.a_top)


def _fraction(fm, tm, f0, t0, f1, t1, release_time, *, contact1=False) -> float:
    """Where in [t0, t1] the force reaches zero, as a fraction s of the interval.

    The later sample still in contact (f1 < 0): the zero of the line through the two
    samples; with f1 = 0 (``contact1``: the simulator's own sample at the located liftoff)
    it is the zero. The later sample airborne (f1 = 0 up to rounding: there is no ground
    force in flight, so the line through it would put liftoff at t1, an O(h) error): the
    zero of the line through the last two contact samples (tm, fm), (t0, f0), clipped to
    [t0, t1] (O(h^2), like the interpolation)."""
    if t1 <= t0 or (contact1 and abs(f1) <= ZERO_FORCE_TOL_N):
        return 1.0
    if abs(f1) <= ZERO_FORCE_TOL_N and fm is not None and tm >= release_time and fm > f0:
        t_star = t0 + f0 * (t0 - tm) / (fm - f0)
        return min(max((t_star - t0) / (t1 - t0), 0.0), 1.0)
    return f0 / (f0 - f1)


def _make_result(*, total_mass, fm, tm, f0, f1, t0, t1, ke0, ke1, v0, v1, peak,  # noqa: PLR0913
                 release_time, g, model, case, s=None, contact1=False) -> JumpResult:
    """The one place where a JumpResult is built from the samples around liftoff (``s``:
    the liftoff's fraction of [t0, t1], default :func:`_fraction`'s)."""
    if s is None:
        s = _fraction(fm, tm, f0, t0, f1, t1, release_time, contact1=contact1)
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
    """The paper's liftoff time (s, absolute, interpolated) or None if the force never
    crosses."""
    r = jump_metrics(traj)
    return None if r is None else r.liftoff_time_s


def jump_metrics(traj: Trajectory, *, model: str | None = None, case: str | None = None,
                 g: float = G_EQ17):
    """The paper's liftoff (Table 1: the first vanishing of the foot reaction after the
    release) as a :class:`JumpResult`, or None when there is none. ``model``/``case``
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
        release_time=traj.release_time, g=g, contact1=bool(np.asarray(traj.contact)[i]),
        model=traj.model if model is None else model, case=traj.case if case is None else case)


class JumpDetector:
    """The jump (jumper_sim_node.cycle.flights) online, from rows of ``STREAM_FIELDS`` in order.

    A flight is a run of rows with the contact flag 0; its liftoff is located between its
    last contact row and its first airborne row as :func:`jump_metrics` locates the paper's,
    and the COM's height, velocity and the vertical KE are interpolated there. Its touchdown
    is the first contact row after it. The snap's flights go into a
    ``flights.FlightLog`` (onset ``release_time``; a flight counts as after the buckling
    from ``buckled_time`` on, NaN = not known yet: no landing); at the landing ``feed``
    returns the :class:`SnapJump` (the jump flight's), then None until :meth:`reset`.
    ``gravity``: the dynamics' (the flights' ballistics and the momentum-balance force);
    ``g``: Eq. 17's conversion of energy into height.
    """

    def __init__(self, *, total_mass: float, gravity: float, release_time: float = 0.0,
                 buckled_time: float = math.nan, g: float = G_EQ17, model: str = '',
                 case: str = ''):
        self.total_mass = float(total_mass)
        self.gravity = float(gravity)
        self.release_time = float(release_time)
        self.buckled_time = float(buckled_time)
        self.g = float(g)
        self.model = model
        self.case = case
        self.reset()

    def reset(self, release_time: float | None = None,
              buckled_time: float | None = None) -> None:
        """Forget everything (a new snap, or news of its buckling): feed the rows again."""
        if release_time is not None:
            self.release_time = float(release_time)
        if buckled_time is not None:
            self.buckled_time = float(buckled_time)
        self.log = FlightLog(self.release_time, self.gravity)
        self._prev = None           # (t, force, ke, v_com, z_com, contact) of the last row
        self._prev2 = None          # (t, force) of the row before it
        self._peak = -math.inf      # the largest contact force since the release
        self._zmax: list = []       # the highest COM sample of each flight
        self.result = None

    @property
    def done(self) -> bool:
        return self.result is not None

    def feed(self, row):
        """One row (sequence in STREAM_FIELDS order); the SnapJump at the landing, else None."""
        if self.result is not None:
            return None
        t = float(row[_IDX['t']])
        contact = float(row[_IDX['contact']]) > 0.5
        force = float(momentum_force(self.total_mass, float(row[_IDX['a_com']]),
                                     self.gravity))
        ke, v = float(row[_IDX['ke_vertical']]), float(row[_IDX['v_com']])
        z = float(row[_IDX['z_com']])
        prev, prev2 = self._prev, self._prev2
        self._prev = (t, force, ke, v, z, contact)
        self._prev2 = None if prev is None else (prev[0], prev[1])
        if t < self.release_time:
            return None
        log = self.log
        if contact:
            self._peak = max(self._peak, force)
            if log.airborne and log.touchdown(t) == LANDING:
                self.result = self._jump()
                return self.result
        elif prev is not None and prev[5] and prev[0] >= self.release_time:
            self._liftoff(prev, prev2, t, force, ke, v, z)
        elif log.airborne:
            self._zmax[-1] = max(self._zmax[-1], z)
        return None

    def _liftoff(self, prev, prev2, t, force, ke, v, z):
        t0, f0, ke0, v0, z0, _ = prev
        tm, fm = (None, None) if prev2 is None else prev2
        s = (_fraction(fm, tm, f0, t0, force, t, self.release_time)
             if f0 > ZERO_FORCE_TOL_N else 0.0)
        res = _make_result(total_mass=self.total_mass, fm=fm, tm=tm, f0=f0, f1=force, t0=t0,
                           t1=t, ke0=ke0, ke1=ke, v0=v0, v1=v, peak=self._peak,
                           release_time=self.release_time, g=self.g, model=self.model,
                           case=self.case, s=s)
        z_lo = z0 + s * (z - z0)
        t_lo = res.liftoff_time_s
        self.log.liftoff(t_lo, z_lo, v0 + s * (v - v0),
                         res.vertical_ke_j, buckled=t_lo >= self.buckled_time,
                         payload=(res, z_lo))
        self._zmax.append(max(z_lo, z))

    def _jump(self) -> SnapJump:
        log = self.log
        jump = log.jump
        res, z_lo = jump.payload
        rise = self._zmax[log.flights.index(jump)] - z_lo
        summary = log.summary()
        return SnapJump(**res.as_dict(), landing_time_s=jump.touchdown,
                        flight_time_s=jump.air_time, com_rise_m=rise,
                        precursor_flights=summary['precursor_flights'],
                        precursor_air_time_s=summary['precursor_air_time_s'],
                        precursor_largest_rise_m=summary['precursor_largest_rise_m'],
                        buckled_time_s=self.buckled_time,
                        warning=plausibility(res.jump_height_eq17_m, rise))

    def feed_many(self, rows):
        """Feed rows in order; the SnapJump if one of them is the landing, else None."""
        for row in np.asarray(rows, dtype=float).reshape(-1, len(STREAM_FIELDS)):
            out = self.feed(row)
            if out is not None:
                return out
        return None


def snap_jump(traj: Trajectory, *, g: float = G_EQ17, model: str | None = None,
              case: str | None = None) -> SnapJump | None:
    """The jump of ``traj`` (its :class:`JumpDetector` fed every row), or None when the
    snap has not landed in it. A trajectory without a buckling time (NaN) counts its
    release as the buckling (the paper-mode snap starts buckled)."""
    buckled = traj.buckled_time if math.isfinite(traj.buckled_time) else traj.release_time
    det = JumpDetector(total_mass=traj.total_mass, gravity=traj.gravity,
                       release_time=traj.release_time, buckled_time=buckled, g=g,
                       model=traj.model if model is None else model,
                       case=traj.case if case is None else case)
    return det.feed_many(traj.stream_rows())


__all__ = ['G_EQ17', 'PLAUSIBLE_FACTOR', 'ZERO_FORCE_TOL_N', 'JumpDetector', 'JumpResult',
           'SnapJump', 'contact_force_eq15', 'contact_force_momentum',
           'jump_metrics', 'locate_liftoff', 'momentum_force', 'plausibility', 'snap_jump']
