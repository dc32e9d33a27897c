"""NiTi shape-memory spring laws (Santer Sec. 3.2, Eqs. 1-2) and their thermal transition.

This is the one implementation of the actuator laws: the simulator, the analyses and the
driver nodes all call it. Extensions ``x`` are measured from the unstretched length L0, in m;
forces in N. The springs are tension springs: below L0 (x < 0) they are slack and exert no
force (both laws vanish at x = 0, so the force stays continuous).

Eq. 1 (hot, austenite):  F_hot  = k_hot * x
Eq. 2 (cold, martensite): F_cold = P * (1 - exp(-lam * x)) + k_cold * x
Mixed:                    F = (1 - xi) * F_cold + xi * F_hot, xi in [0, 1] the transformation
                          fraction, which follows heating and cooling with first-order time
                          constants (an assumption: the paper gives none).
"""
from __future__ import annotations

import math

import numpy as np

from jumper_description.design.description import NitiSpring


def _out(val):
    """Arrays stay arrays; scalars come back as float."""
    return val if np.ndim(val) else float(val)


# -- the laws, once: expressions of a taut extension xp >= 0 (floats or arrays) -------------
def _hot_force_law(spring: NitiSpring, xp):
    return spring.hot_stiffness * xp


def _cold_force_law(spring: NitiSpring, xp, expm1):
    return spring.cold_plateau * -expm1(-spring.cold_decay * xp) + spring.cold_stiffness * xp


def _cold_stiffness_law(spring: NitiSpring, xp, exp):
    return spring.cold_plateau * spring.cold_decay * exp(-spring.cold_decay * xp) + \
        spring.cold_stiffness


def _hot_energy_law(spring: NitiSpring, xp):
    return 0.5 * spring.hot_stiffness * xp * xp


def _cold_energy_law(spring: NitiSpring, xp, expm1):
    lam = spring.cold_decay
    return (spring.cold_plateau * (xp + expm1(-lam * xp) / lam)
            + 0.5 * spring.cold_stiffness * xp * xp)


def _mix(cold, hot, xi):
    """(1 - xi) cold + xi hot: the mixed spring of fraction xi."""
    return (1.0 - xi) * cold + xi * hot


# -- on arrays (or numpy scalars) ----------------------------------------------------------
def hot_force(spring: NitiSpring, x):
    """Eq. 1: force of the heated spring at extension x (m), N."""
    return _out(_hot_force_law(spring, np.maximum(np.asarray(x, dtype=float), 0.0)))


def cold_force(spring: NitiSpring, x):
    """Eq. 2: force needed to extend the cold spring to x (m), N."""
    xp = np.maximum(np.asarray(x, dtype=float), 0.0)
    return _out(_cold_force_law(spring, xp, np.expm1))


def hot_stiffness(spring: NitiSpring, x):
    """dF_hot/dx, N/m."""
    x = np.asarray(x, dtype=float)
    return _out(np.where(x > 0.0, spring.hot_stiffness, 0.0))


def cold_stiffness(spring: NitiSpring, x):
    """dF_cold/dx, N/m."""
    x = np.asarray(x, dtype=float)
    val = _cold_stiffness_law(spring, np.maximum(x, 0.0), np.exp)
    return _out(np.where(x > 0.0, val, 0.0))


def force(spring: NitiSpring, x, xi):
    """F = (1 - xi) F_cold + xi F_hot at extension x (m) and transformation fraction xi."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out(_mix(cold_force(spring, x), hot_force(spring, x), xi))


def stiffness(spring: NitiSpring, x, xi):
    """dF/dx at fixed fraction, N/m."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out(_mix(cold_stiffness(spring, x), hot_stiffness(spring, x), xi))


def cold_energy(spring: NitiSpring, x):
    """Work to extend the cold spring from 0 to x: integral of Eq. 2, J."""
    xp = np.maximum(np.asarray(x, dtype=float), 0.0)
    return _out(_cold_energy_law(spring, xp, np.expm1))


def hot_energy(spring: NitiSpring, x):
    """Integral of Eq. 1 from 0 to x, J."""
    return _out(_hot_energy_law(spring, np.maximum(np.asarray(x, dtype=float), 0.0)))


def energy(spring: NitiSpring, x, xi):
    """Elastic energy at fixed fraction, (1 - xi) E_cold + xi E_hot, J. With xi changing
    in time the spring is not conservative: the simulator books that as actuator work."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out(_mix(cold_energy(spring, x), hot_energy(spring, x), xi))


# -- on one float with plain math (the simulators' hot loops): the same law expressions ----
#    by law: Eq. 1 (force, energy), Eq. 2 (force, stiffness, energy), the mixed spring
#    (force, energy)
def _clip01(xi: float) -> float:
    return 0.0 if xi < 0.0 else (1.0 if xi > 1.0 else xi)


def hot_force_scalar(spring: NitiSpring, x: float) -> float:
    """Eq. 1 at one extension x (float), N: :func:`hot_force` without numpy."""
    return _hot_force_law(spring, x) if x > 0.0 else 0.0


def hot_energy_scalar(spring: NitiSpring, x: float) -> float:
    """:func:`hot_energy` at one extension (float), J."""
    return _hot_energy_law(spring, x) if x > 0.0 else 0.0


def cold_force_scalar(spring: NitiSpring, x: float) -> float:
    """Eq. 2 at one extension x (float), N: :func:`cold_force` without numpy."""
    return _cold_force_law(spring, x, math.expm1) if x > 0.0 else 0.0


def cold_stiffness_scalar(spring: NitiSpring, x: float) -> float:
    """:func:`cold_stiffness` at one extension (float), N/m (the paper-mode F2's Newton
    tangent in compiled code)."""
    return _cold_stiffness_law(spring, x, math.exp) if x > 0.0 else 0.0


def cold_energy_scalar(spring: NitiSpring, x: float) -> float:
    """:func:`cold_energy` at one extension (float), J."""
    return _cold_energy_law(spring, x, math.expm1) if x > 0.0 else 0.0


def force_scalar(spring: NitiSpring, x: float, xi: float) -> float:
    """:func:`force` at one extension and fraction (floats), N."""
    return _mix(cold_force_scalar(spring, x), hot_force_scalar(spring, x), _clip01(xi))


def energy_scalar(spring: NitiSpring, x: float, xi: float) -> float:
    """:func:`energy` at one extension and fraction (floats), J."""
    return _mix(cold_energy_scalar(spring, x), hot_energy_scalar(spring, x), _clip01(xi))


def advance_fraction(xi: float, heating: bool, dt: float, spring: NitiSpring) -> float:
    """Transformation fraction after dt seconds of heating (towards 1) or cooling (towards
    0): exact solution of the first-order law d xi/dt = (target - xi) / tau."""
    if dt < 0.0:
        raise ValueError(f'dt must be >= 0, got {dt}')
    xi = min(max(float(xi), 0.0), 1.0)
    if heating:
        return 1.0 - (1.0 - xi) * math.exp(-dt / spring.heating_time_constant)
    return xi * math.exp(-dt / spring.cooling_time_constant)


def fraction_rate(xi: float, heating: bool, spring: NitiSpring) -> float:
    """d xi / dt of the first-order thermal law, 1/s."""
    if heating:
        return (1.0 - xi) / spring.heating_time_constant
    return -xi / spring.cooling_time_constant
