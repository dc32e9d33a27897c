"""The NiTi actuator law as the structure models apply it per spring (no rclpy), on top of
jumper_actuation.laws.niti (the one home of Eqs. 1-2): the mixed law (1 - xi) F_cold +
xi F_hot with reset actuation, xi F_hot without it (``unilateral``: no cold force), on
arrays (designs, series) and on floats (niti's scalar laws: the hot loops); and the
(force, stiffness, energy) of one beam spring at the mode's held fraction (F1 exerting
nothing while slack), or cold (the beam's paper-mode snap)."""
from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, fields

import numpy as np

from jumper_actuation.laws import niti
from jumper_description.design.description import NitiSpring

#: m: the central difference of a spring's force that gives its Newton tangent
TANGENT_STEP = 1e-9
#: the spring's coefficients as compiled code reads them (the NitiSpring's fields, by name)
SPRING_FIELDS = tuple(f.name for f in fields(NitiSpring))
SpringFields = namedtuple('SpringFields', SPRING_FIELDS)
#: the coefficients niti's scalar laws read, by name: what compiled code builds from a row of
#: floats (:func:`law_coefficients`; numba unboxes a named tuple argument slowly, an array fast)
LAW_FIELDS = ('hot_stiffness', 'cold_plateau', 'cold_decay', 'cold_stiffness')
LawCoefficients = namedtuple('LawCoefficients', LAW_FIELDS)
#: a beam spring's law on plain floats (:func:`spring_law_scalar`'s ``kind``): the mixed law,
#: the unilateral one (no cold force), a slack F1 (no force), the cold law (paper-mode F2)
MIXED, UNILATERAL, SLACK, COLD = 0, 1, 2, 3


def spring_fields(niti: NitiSpring) -> SpringFields:
    """The NitiSpring's coefficients as floats in a named tuple (numba takes it as a value:
    the laws read ``spring.cold_plateau`` etc. on either)."""
    return SpringFields(*(float(getattr(niti, f)) for f in SPRING_FIELDS))


def _clip01(xi: float) -> float:
    return 0.0 if xi < 0.0 else (1.0 if xi > 1.0 else xi)


def force_scalar(spring, unilateral: bool, x: float, xi: float) -> float:
    """:meth:`ActuatorLaw.force` on floats, N: a plain function of the spring's
    coefficients (a NitiSpring, or any object with its fields: compiled code passes a
    named tuple, prb.batch_kernel)."""
    if unilateral:
        return 0.0 if xi <= 0.0 else _clip01(xi) * niti.hot_force_scalar(spring, x)
    if xi == 0.0:       # (1 - 0) F_cold + 0 F_hot, to the bit
        return niti.cold_force_scalar(spring, x)
    return niti.force_scalar(spring, x, xi)


def law_row(niti: NitiSpring) -> tuple:
    """The NitiSpring's LAW_FIELDS as floats (a row of :func:`law_coefficients`)."""
    return tuple(float(getattr(niti, f)) for f in LAW_FIELDS)


def law_coefficients(row) -> LawCoefficients:
    """The coefficients of a row of LAW_FIELDS (an array's row in compiled code), as the
    scalar laws read them."""
    return LawCoefficients(row[0], row[1], row[2], row[3])


def stiffness_scalar(spring, unilateral: bool, x: float, xi: float) -> float:
    """The Newton tangent of :func:`force_scalar`: its central difference, N/m."""
    return (force_scalar(spring, unilateral, x + TANGENT_STEP, xi)
            - force_scalar(spring, unilateral, x - TANGENT_STEP, xi)) / (2 * TANGENT_STEP)


def force_tangent_scalar(spring, unilateral: bool, x: float, xi: float) -> tuple:
    """(:func:`force_scalar`, :func:`stiffness_scalar`) at (x, xi)."""
    return force_scalar(spring, unilateral, x, xi), stiffness_scalar(spring, unilateral, x, xi)


def spring_law_scalar(spring, kind: int, x: float, xi: float, want_k: bool) -> tuple:
    """(force, stiffness or 0 without ``want_k``) of one member of a beam spring whose law is
    ``kind`` (MIXED, UNILATERAL, SLACK, COLD) at extension x and fraction xi: what the
    closures of :func:`spring_laws` and :func:`cold_spring_laws` give, on plain floats
    (compiled in the beam's assembly)."""
    if kind == SLACK:
        return 0.0, 0.0
    if kind == COLD:
        return (niti.cold_force_scalar(spring, x),
                niti.cold_stiffness_scalar(spring, x) if want_k else 0.0)
    unilateral = kind == UNILATERAL
    if not want_k:
        return force_scalar(spring, unilateral, x, xi), 0.0
    return force_tangent_scalar(spring, unilateral, x, xi)


def spring_energy_scalar(spring, kind: int, x: float, xi: float) -> float:
    """The elastic energy of one member of a beam spring whose law is ``kind`` (MIXED,
    UNILATERAL, SLACK, COLD) at extension x and fraction xi, J: the energy of
    :func:`spring_law_scalar`'s force, on plain floats (:meth:`ActuatorLaw.energy_scalar`,
    compiled in the beam's observed energies)."""
    if kind == SLACK:
        return 0.0
    if kind == COLD:
        return niti.cold_energy_scalar(spring, x)
    if kind == UNILATERAL:
        return _clip01(xi) * niti.hot_energy_scalar(spring, x)
    return niti.energy_scalar(spring, x, xi)


@dataclass(frozen=True)
class ActuatorLaw:
    """One NiTi spring of ``spring`` at extension x (m) and austenite fraction xi."""

    spring: NitiSpring
    unilateral: bool = False     # True: no cold force ("without reset actuation")

    def force(self, x, xi):
        """Force, N (arrays)."""
        if self.unilateral:
            return np.clip(xi, 0.0, 1.0) * niti.hot_force(self.spring, x)
        return niti.force(self.spring, x, xi)

    def energy(self, x, xi):
        """Elastic energy at fixed fraction, J (arrays)."""
        if self.unilateral:
            return np.clip(xi, 0.0, 1.0) * niti.hot_energy(self.spring, x)
        return niti.energy(self.spring, x, xi)

    def force_scalar(self, x: float, xi: float) -> float:
        """:meth:`force` on floats, N."""
        return force_scalar(self.spring, self.unilateral, x, xi)

    def energy_scalar(self, x: float, xi: float) -> float:
        """:meth:`energy` on floats, J."""
        return spring_energy_scalar(self.spring, UNILATERAL if self.unilateral else MIXED, x,
                                    xi)


class Fractions:
    """The mode's actuator state, read by the spring laws at every evaluation."""

    def __init__(self):
        self.xi1 = self.xi2 = 0.0
        self.f1_taut = True


def either(scalar, vector):
    """One value (the Newton loop) -> the scalar law, arrays (energy series) -> vectorised."""
    def law(x):
        if np.size(x) == 1:
            return scalar(float(np.asarray(x).reshape(-1)[0]))
        return vector(x)
    return law


def spring_laws(law: ActuatorLaw, fr: Fractions, which: int):
    """(force, stiffness, energy) of one spring of F1 (``which`` 1) or F2 (2) per member at
    the held fraction of ``fr``; F1 exerts nothing while slack. The stiffness is a central
    difference of the force."""
    def xi():
        return (fr.xi1 if fr.f1_taut else None) if which == 1 else fr.xi2

    def force(x):
        k = xi()
        return 0.0 if k is None else law.force_scalar(x, k)

    def stiffness(x):
        k = xi()
        return 0.0 if k is None else stiffness_scalar(law.spring, law.unilateral, x, k)

    def energy_scalar(x):
        k = xi()
        return 0.0 if k is None else law.energy_scalar(x, k)

    def energy_vector(x):
        k = xi()
        x = np.asarray(x, dtype=float)
        return 0.0 * x if k is None else law.energy(x, k)
    return force, stiffness, either(energy_scalar, energy_vector)


def spring_state(law: ActuatorLaw, fr: Fractions, which: int):
    """The law of :func:`spring_laws` (same ``which``) on plain floats: () -> (kind, xi) at
    the held fraction of ``fr`` (:func:`spring_law_scalar`; the coefficients are
    law.spring's)."""
    kind = UNILATERAL if law.unilateral else MIXED

    def state():
        if which == 1:
            return (kind, fr.xi1) if fr.f1_taut else (SLACK, 0.0)
        return kind, fr.xi2
    return state


def cold_state():
    """The law of :func:`cold_spring_laws` on plain floats: () -> (COLD, 0)."""
    return COLD, 0.0


def cold_spring_laws(spring: NitiSpring):
    """(force, stiffness, energy) of a cold NiTi spring (the paper-mode snap's F2): niti's
    scalar Eq. 2 for the force (the Newton loop calls it with one float), the vectorised
    laws for stiffness and energy (the energy on whole series of states)."""
    def force(x):
        return niti.cold_force_scalar(spring, float(x))

    def stiffness(x):
        return niti.cold_stiffness(spring, x)

    def energy(x):
        return niti.cold_energy(spring, x)
    return force, stiffness, energy
