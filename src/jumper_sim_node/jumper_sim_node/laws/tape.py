"""The tape spring law of both structure models (no rclpy): the corner moment of one tape
end as a function of its rotation theta, from the description's TapeLaw points (Fig. 1a).

Piecewise linear through the points, continued linearly below the first and constant
beyond the last; its energy is the integral of the moment from the first point. Written
once, on one table (points, slopes, cumulative energies) for floats
(:func:`segment_index`'s bisection: the hot loops of both models, compiled or not) and
arrays (``searchsorted``: designs, series): the same arithmetic, so both forms agree to the
bit; the design tools (jumper_analysis.design) evaluate the law
here too. The landmarks the models and the cycle use: the kinks (where
the slope changes: integration events), the peak (lock) rotation and the foot of the drop
(the buckled rotation)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from jumper_description.design.description import TapeLaw

#: rad: the central difference of the moment that gives the Newton tangent (exact off kinks)
TANGENT_STEP = 1e-9


class TapeSpringLaw:
    """M_tape(theta) of one tape end from ``law``'s points (see the module doc)."""

    def __init__(self, law: TapeLaw):
        r = [float(v) for v in law.rotation]
        mo = [float(v) for v in law.moment]
        k = [(mo[i + 1] - mo[i]) / (r[i + 1] - r[i]) for i in range(len(r) - 1)]
        cum = cumulative_energies(r, mo)
        k_ext = k + [0.0]                  # beyond the last point: constant
        self.law = law
        self._last = len(r) - 1
        self._r, self._mo, self._k, self._cum = r, mo, k_ext, cum      # floats
        #: the table as arrays (rotations, moments, slopes, cumulative energies): the
        #: vectorised form and compiled code (prb.batch_kernel) look segments up in it
        self.table = tuple(np.array(v) for v in (r, mo, k_ext, cum))
        self.lock_rotation = law.lock_rotation
        self.lock_moment = law.lock_moment
        self.kinks = _kinks(law)
        self.buckled_rotation = _buckled_rotation(law)

    def _index(self, th):
        """The index of the segment holding the array th, and the table as arrays."""
        r = self.table[0]
        return np.clip(np.searchsorted(r, th, side='right') - 1, 0, self._last), self.table

    def moment(self, th):
        """M_tape(th), N m (float or array)."""
        if isinstance(th, np.ndarray):
            i, (r, mo, k, _) = self._index(th)
            return segment_moment(r, mo, k, i, th)
        return moment_scalar(self._r, self._mo, self._k, th)     # the hot loops

    def energy(self, th):
        """Strain energy of one tape end, the integral of M_tape from the first point, J."""
        if isinstance(th, np.ndarray):
            i, (r, mo, k, cum) = self._index(th)
            return segment_energy(r, mo, k, cum, i, th)
        return energy_scalar(self._r, self._mo, self._k, self._cum, th)

    def stiffness(self, th):
        """dM_tape/dtheta, N m/rad: the slope of the segment holding th (the first one's
        below the first point, 0 beyond the last; float or array)."""
        if isinstance(th, np.ndarray):
            i, (_, _, k, _) = self._index(th)
            return k[i]
        return self._k[segment_index(self._r, th)]

    def tangent(self, th: float) -> float:
        """dM_tape/dtheta by a central difference of :meth:`moment` (the Newton tangent of
        the beam's tape ends; the slope of the segment off the kinks), N m/rad."""
        return tangent_scalar(self._r, self._mo, self._k, th)


def segment_moment(r, mo, k, i, th):
    """M_tape at th on segment i of the table (r, mo, k): mo[i] + k[i] (th - r[i]), the
    law's one expression (floats, arrays of indices and rotations, or compiled code)."""
    return mo[i] + k[i] * (th - r[i])


def segment_energy(r, mo, k, cum, i, th):
    """The energy at th on segment i of the table (r, mo, k, cum): the integral of the
    moment from the first point (floats, arrays, or compiled code)."""
    d = th - r[i]
    return cum[i] + mo[i] * d + 0.5 * k[i] * d * d


def cumulative_energies(r, mo) -> list:
    """The energies at the table's points, the integral of the moment from the first one
    (trapezoids of the piecewise linear law): the table's ``cum``."""
    cum = [0.0]
    for i in range(len(r) - 1):
        cum.append(cum[-1] + 0.5 * (mo[i + 1] + mo[i]) * (r[i + 1] - r[i]))
    return cum


def segment_index(r, th) -> int:
    """The segment of the table's rotations r holding th: bisect.bisect_right(r, th) - 1,
    at least 0 (the first segment continues below the first point); a plain bisection
    (lists or arrays, compiled code)."""
    lo, hi = 0, len(r)
    while lo < hi:
        mid = (lo + hi) // 2
        if th < r[mid]:
            hi = mid
        else:
            lo = mid + 1
    return max(lo - 1, 0)


def moment_scalar(r, mo, k, th: float) -> float:
    """M_tape(th) on floats, N m: the segment's lookup and its moment (the table (r, mo,
    k) as lists or arrays: TapeSpringLaw.moment, compiled code)."""
    return segment_moment(r, mo, k, segment_index(r, th), th)


def energy_scalar(r, mo, k, cum, th: float) -> float:
    """The energy of one tape end at th on floats, J: the segment's lookup and its energy
    (TapeSpringLaw.energy, compiled code: the beam's observed energies)."""
    return segment_energy(r, mo, k, cum, segment_index(r, th), th)


def tangent_scalar(r, mo, k, th: float) -> float:
    """dM_tape/dtheta by a central difference of :func:`moment_scalar` (the Newton tangent
    of the beam's tape ends; the slope of the segment off the kinks), N m/rad."""
    return (moment_scalar(r, mo, k, th + TANGENT_STEP)
            - moment_scalar(r, mo, k, th - TANGENT_STEP)) / (2 * TANGENT_STEP)


@lru_cache(maxsize=32)
def tape_spring(law: TapeLaw) -> TapeSpringLaw:
    """The TapeSpringLaw of ``law`` (one per law: the vectorised equations ask per call)."""
    return TapeSpringLaw(law)


def _kinks(law: TapeLaw) -> tuple:
    """Rotations (rad) where the slope of the tape law changes: the integration events."""
    r = np.asarray(law.rotation, dtype=float)
    m = np.asarray(law.moment, dtype=float)
    k = np.diff(m) / np.diff(r)
    k_ext = np.concatenate([[k[0]], k, [0.0]])   # linear below, constant beyond
    return tuple(float(r[i]) for i in range(len(r))
                 if abs(k_ext[i + 1] - k_ext[i]) > 1e-12 * max(1.0, abs(k_ext[i])))


def _buckled_rotation(law: TapeLaw) -> float:
    """The foot of the tape's drop: first breakpoint after the peak where the moment stops
    falling (rad)."""
    r = np.asarray(law.rotation, dtype=float)
    m = np.asarray(law.moment, dtype=float)
    i = int(np.argmax(m))
    while i + 1 < len(r) and m[i + 1] < m[i]:
        i += 1
    return float(r[i])
