"""The jump of a snap, defined once: flights, the landing and the jump flight (no rclpy).

The simulator's phase machine (cycle.phases), the live analysis node and the offline bag
analysis (jumper_analysis.metrics.jump) all feed one :class:`FlightLog` and read the jump
from it, so the three cannot disagree on which flight is the jump.

Santer (2010) reads the jump off the first vanishing of the foot reaction after the release
(Table 1). In the twin the feet can leave the ground more than once in a snap: the beam's
first tape unlocks before the second and its corner drops (a sub-micrometre hop), its feet
swing into the ground as the corners rotate, and they can touch again right after the
liftoff while the ground still pushes. So here (docs/models.md, "The jump"):

* a **flight** is an interval without ground contact; its liftoff is where the ground force
  falls through zero, its touchdown where the feet are back on the ground;
* in flight the centre of mass (COM) is ballistic (gravity is the only external force), so
  a flight **turns over** when the COM passes its apex in the air: it leaves with
  v_com > 0 and lasts longer than v_com / g;
* its **apex** is the COM's highest point in the air: z + v_com^2 / (2 g) for a flight that
  turns over, else the higher of its two ends (z + v tau - g tau^2 / 2 at touchdown);
* the **landing** is the first touchdown, after the tapes have buckled, that ends a flight
  which turned over; the **snap's window** runs from the snap's onset to the landing;
* **the jump** is the window's flight with the highest apex (the earliest of equal ones);
  its liftoff is the jump's liftoff and Eq. 17 takes the vertical KE there;
* the window's other flights are **precursors**; flights after the landing are **later
  bouts** (the vibrating structure's hops); both are counted, never taken as the jump.

While the window is open, :attr:`FlightLog.jump` is the best candidate so far, the flight in
the air counted with its ballistic apex.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

LANDING = 'landing'          # FlightLog.touchdown: the touchdown that closes the window
PRECURSOR = 'precursor'      # ... one within the window that does not
LATER = 'later'              # ... one after the landing


@dataclass(frozen=True)
class Flight:
    """One flight: the COM's height (m), vertical velocity (m/s) and the vertical KE of the
    whole structure (J) at its liftoff; ``touchdown`` is inf while in the air. ``payload`` is
    the caller's own record of the liftoff (a sample), returned with the jump."""

    liftoff: float
    z_com: float
    v_com: float
    ke_vertical: float
    buckled: bool                          # the tapes had buckled at the liftoff
    touchdown: float = math.inf
    payload: Any = field(default=None, compare=False, repr=False)

    @property
    def air_time(self) -> float:
        return self.touchdown - self.liftoff

    def rise_time(self, g: float) -> float:
        """Time from the liftoff to the COM's highest point in the air (s)."""
        return min(self.air_time, max(self.v_com, 0.0) / g)

    def turned_over(self, g: float) -> bool:
        return self.v_com > 0.0 and self.air_time > self.v_com / g

    def apex(self, g: float) -> float:
        """The COM's highest point in the air (m above the ground; ballistic)."""
        tau = self.rise_time(g)
        return self.z_com + self.v_com * tau - 0.5 * g * tau * tau

    def rise(self, g: float) -> float:
        """The COM's rise in the air above its liftoff height (m)."""
        return self.apex(g) - self.z_com


def _stats(flights, g: float, prefix: str) -> dict:
    done = [f for f in flights if math.isfinite(f.touchdown)]
    return {f'{prefix}_flights': len(flights),
            f'{prefix}_air_time_s': float(sum(f.air_time for f in done)),
            f'{prefix}_largest_rise_m': float(max((f.rise(g) for f in flights), default=0.0))}


class FlightLog:
    """The flights of one snap, fed in time order from its onset: :meth:`liftoff` and
    :meth:`touchdown` alternate. ``gravity`` (m/s^2, > 0) is the one acting in the dynamics:
    the COM's flight is ballistic under it."""

    def __init__(self, onset: float, gravity: float):
        if not (math.isfinite(gravity) and gravity > 0.0):
            raise ValueError(f'a jump needs gravity > 0 to come down, got {gravity!r} m/s^2')
        self.onset = float(onset)
        self.g = float(gravity)
        self.flights: list[Flight] = []
        self.landing: float | None = None      # the landing's time, once landed
        self._n_window = 0                     # flights in the window (fixed at the landing)

    @property
    def airborne(self) -> bool:
        return bool(self.flights) and not math.isfinite(self.flights[-1].touchdown)

    @property
    def landed(self) -> bool:
        return self.landing is not None

    @property
    def window(self) -> list:
        """The snap's flights from its onset to the landing (all so far before it)."""
        return self.flights[:self._n_window] if self.landed else list(self.flights)

    @property
    def later(self) -> list:
        return self.flights[self._n_window:] if self.landed else []

    def liftoff(self, t: float, z_com: float, v_com: float, ke_vertical: float, *,
                buckled: bool, payload=None) -> Flight:
        if self.airborne:
            raise ValueError(f'liftoff at t = {t:.9f} s while in the air since '
                             f'{self.flights[-1].liftoff:.9f} s')
        f = Flight(float(t), float(z_com), float(v_com), float(ke_vertical), bool(buckled),
                   payload=payload)
        self.flights.append(f)
        return f

    def touchdown(self, t: float) -> str:
        """The feet are back at t: LANDING (this touchdown closes the window), PRECURSOR
        (the snap goes on) or LATER (a bout after the landing)."""
        if not self.airborne:
            raise ValueError(f'touchdown at t = {t:.9f} s without a flight')
        f = replace(self.flights[-1], touchdown=float(t))
        self.flights[-1] = f
        if self.landed:
            return LATER
        if f.buckled and f.turned_over(self.g):
            self.landing = f.touchdown
            self._n_window = len(self.flights)
            return LANDING
        return PRECURSOR

    @property
    def jump(self) -> Flight | None:
        """The window's flight with the highest apex (the earliest of equal ones), or None
        before any flight."""
        best = None
        for f in self.window:
            if best is None or f.apex(self.g) > best.apex(self.g):
                best = f
        return best

    def summary(self) -> dict:
        """Counts, air times (s, completed flights) and largest COM rises (m) of the
        precursors (the window's flights but the jump) and of the later bouts."""
        jump = self.jump
        pre = [f for f in self.window if f is not jump]
        return {**_stats(pre, self.g, 'precursor'), **_stats(self.later, self.g, 'later')}


__all__ = ['LANDING', 'LATER', 'PRECURSOR', 'Flight', 'FlightLog']
