"""A heater's thermal state as every node of the graph sees it (pure: no rclpy).

An SMA driver is the source of truth for its spring's heating and transformation fraction.
It publishes its state only when the heating switches (and, for liveness, at a low rate):
``(t0, xi0, heating)`` = at sim time t0 the fraction was xi0 and the heater has been on
(heating) or off since. Between switches the fraction follows the exact first-order law
:func:`jumper_actuation.laws.niti.advance_fraction`, so the driver, the simulator, the sequencer
and ``cycle_runner.run_full_cycle`` all evaluate the same float at the same sim time with
the same function: :meth:`ThermalState.at`. A switch at sim time t gives the new state
:meth:`ThermalState.switched`. No rate of messages enters the physics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from jumper_actuation.laws import niti


@dataclass(frozen=True)
class TimeConstants:
    """The two time constants of the thermal law (what ``advance_fraction`` reads), s."""
    heating_time_constant: float
    cooling_time_constant: float

    def __post_init__(self):
        for name in ('heating_time_constant', 'cooling_time_constant'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name} must be a positive finite number, got {v!r}')

    @classmethod
    def of(cls, spring) -> TimeConstants:
        return cls(float(spring.heating_time_constant), float(spring.cooling_time_constant))


@dataclass(frozen=True)
class ThermalState:
    """Fraction ``xi0`` at sim time ``t0`` (s), heater ``heating`` since then."""
    t0: float = 0.0
    xi0: float = 0.0
    heating: bool = False

    def __post_init__(self):
        if not math.isfinite(self.t0):
            raise ValueError(f't0 must be finite, got {self.t0!r}')
        if not (math.isfinite(self.xi0) and 0.0 <= self.xi0 <= 1.0):
            raise ValueError(f'xi0 must lie in [0, 1], got {self.xi0!r}')

    def at(self, t: float, tc: TimeConstants) -> float:
        """The fraction at sim time t >= t0 (the exact law; t < t0 is a ValueError)."""
        dt = t - self.t0
        if dt < 0.0:
            raise ValueError(f'fraction asked at t = {t!r} s, before its state at '
                             f'{self.t0!r} s')
        return niti.advance_fraction(self.xi0, self.heating, dt, tc)

    def rate(self, t: float, tc: TimeConstants) -> float:
        """d xi / dt at sim time t, 1/s."""
        return niti.fraction_rate(self.at(t, tc), self.heating, tc)

    def switched(self, t: float, heating: bool, tc: TimeConstants) -> ThermalState:
        """The state after switching the heater to ``heating`` at sim time t."""
        return ThermalState(float(t), self.at(t, tc), bool(heating))

    def time_to_reach(self, xi: float, tc: TimeConstants) -> float:
        """Sim time at which the fraction reaches ``xi`` (inf if it never does)."""
        if self.heating:
            if not (self.xi0 <= xi < 1.0):
                return self.t0 if xi <= self.xi0 else math.inf
            return self.t0 + tc.heating_time_constant * math.log((1.0 - self.xi0) / (1.0 - xi))
        if not (0.0 < xi <= self.xi0):
            return self.t0 if xi >= self.xi0 else math.inf
        return self.t0 + tc.cooling_time_constant * math.log(self.xi0 / xi)


def thermal_of(msg, driver: str):
    """(ThermalState, TimeConstants) of a driver's ``/jumper/<d>/state`` (a
    sensor_msgs/JointState, read by attribute), or ValueError with the reason."""
    names = list(msg.name)
    if msg.header.frame_id != driver:
        raise ValueError(f'frame_id {msg.header.frame_id[:40]!r} is not {driver}')
    try:
        i, ih, ic = (names.index(driver + k) for k in ('_fraction', '_tau_heat', '_tau_cool'))
        xi, heat = float(msg.position[i]), float(msg.effort[i])
        tc = TimeConstants(float(msg.position[ih]), float(msg.position[ic]))
    except (ValueError, IndexError) as exc:
        raise ValueError(f'not a driver state ({str(exc)[:60]})') from None
    if heat not in (0.0, 1.0):
        raise ValueError(f'heating effort must be 0 or 1, got {heat!r}')
    t0 = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
    return ThermalState(t0, xi, heat == 1.0), tc
