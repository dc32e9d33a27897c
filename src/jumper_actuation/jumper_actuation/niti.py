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

from jumper_description.description import NitiSpring


def _out(val):
    """Arrays stay arrays; scalars come back as float."""
    return val if np.ndim(val) else float(val)


def hot_force(spring: NitiSpring, x):
    """Eq. 1: force of the heated spring at extension x (m), N."""
    x = np.asarray(x, dtype=float)
    return _out(np.where(x > 0.0, spring.hot_stiffness * x, 0.0))


def cold_force(spring: NitiSpring, x):
    """Eq. 2: force needed to extend the cold spring to x (m), N."""
    x = np.asarray(x, dtype=float)
    xp = np.maximum(x, 0.0)
    val = spring.cold_plateau * (-np.expm1(-spring.cold_decay * xp)) + spring.cold_stiffness * xp
    return _out(val)


def hot_stiffness(spring: NitiSpring, x):
    """dF_hot/dx, N/m."""
    x = np.asarray(x, dtype=float)
    return _out(np.where(x > 0.0, spring.hot_stiffness, 0.0))


def cold_stiffness(spring: NitiSpring, x):
    """dF_cold/dx, N/m."""
    x = np.asarray(x, dtype=float)
    val = (spring.cold_plateau * spring.cold_decay * np.exp(-spring.cold_decay *
                                                            np.maximum(x, 0.0))
           + spring.cold_stiffness)
    return _out(np.where(x > 0.0, val, 0.0))


def force(spring: NitiSpring, x, xi):
    """F = (1 - xi) F_cold + xi F_hot at extension x (m) and transformation fraction xi."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out((1.0 - xi) * cold_force(spring, x) + xi * hot_force(spring, x))


def stiffness(spring: NitiSpring, x, xi):
    """dF/dx at fixed fraction, N/m."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out((1.0 - xi) * cold_stiffness(spring, x) + xi * hot_stiffness(spring, x))


def cold_energy(spring: NitiSpring, x):
    """Work to extend the cold spring from 0 to x: integral of Eq. 2, J."""
    x = np.asarray(x, dtype=float)
    xp = np.maximum(x, 0.0)
    lam = spring.cold_decay
    val = (spring.cold_plateau * (xp + np.expm1(-lam * xp) / lam)
           + 0.5 * spring.cold_stiffness * xp * xp)
    return _out(val)


def hot_energy(spring: NitiSpring, x):
    """Integral of Eq. 1 from 0 to x, J."""
    x = np.asarray(x, dtype=float)
    xp = np.maximum(x, 0.0)
    return _out(0.5 * spring.hot_stiffness * xp * xp)


def energy(spring: NitiSpring, x, xi):
    """Elastic energy at fixed fraction, (1 - xi) E_cold + xi E_hot, J. With xi changing
    in time the spring is not conservative: the simulator books that as actuator work."""
    xi = np.clip(np.asarray(xi, dtype=float), 0.0, 1.0)
    return _out((1.0 - xi) * cold_energy(spring, x) + xi * hot_energy(spring, x))


# -- scalar variants: the same laws on one float with plain math (the simulators' hot loops;
# tested equal to the vectorised functions above) --------------------------------------------
def _clip01(xi: float) -> float:
    return 0.0 if xi < 0.0 else (1.0 if xi > 1.0 else xi)


def hot_force_scalar(spring: NitiSpring, x: float) -> float:
    """Eq. 1 at one extension x (float), N: :func:`hot_force` without numpy."""
    return spring.hot_stiffness * x if x > 0.0 else 0.0


def cold_force_scalar(spring: NitiSpring, x: float) -> float:
    """Eq. 2 at one extension x (float), N: :func:`cold_force` without numpy."""
    if not x > 0.0:
        return 0.0
    return spring.cold_plateau * -math.expm1(-spring.cold_decay * x) + spring.cold_stiffness * x


def force_scalar(spring: NitiSpring, x: float, xi: float) -> float:
    """:func:`force` at one extension and fraction (floats), N."""
    xi = _clip01(xi)
    return (1.0 - xi) * cold_force_scalar(spring, x) + xi * hot_force_scalar(spring, x)


def hot_energy_scalar(spring: NitiSpring, x: float) -> float:
    """:func:`hot_energy` at one extension (float), J."""
    return 0.5 * spring.hot_stiffness * x * x if x > 0.0 else 0.0


def cold_energy_scalar(spring: NitiSpring, x: float) -> float:
    """:func:`cold_energy` at one extension (float), J."""
    if not x > 0.0:
        return 0.0
    lam = spring.cold_decay
    return (spring.cold_plateau * (x + math.expm1(-lam * x) / lam)
            + 0.5 * spring.cold_stiffness * x * x)


def energy_scalar(spring: NitiSpring, x: float, xi: float) -> float:
    """:func:`energy` at one extension and fraction (floats), J."""
    xi = _clip01(xi)
    return (1.0 - xi) * cold_energy_scalar(spring, x) + xi * hot_energy_scalar(spring, x)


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
