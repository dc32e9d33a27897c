"""The PRB model's laws as the beam's springs see them (beam_model): the NiTi spring of
prb_dynamics at the mode's held fraction (F1 exerting nothing while slack) and the tape
law of one tape end, each as (force or moment, tangent, energy), the scalar law for the
Newton loop's floats and the vectorised one for energy series. One source: ScalarPrb and
prb_dynamics; the tangents are central differences of the same laws."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.models.prb.dynamics import PrbParameters, ScalarPrb, actuator_energy


class Fractions:
    """The mode's actuator state, read by the spring laws at every evaluation."""

    def __init__(self):
        self.xi1 = self.xi2 = 0.0
        self.f1_taut = True


_FD = 1e-9      # m or rad: central difference of a law for its tangent (exact off kinks)


def _either(scalar, vector):
    """One float (the Newton loop) -> the scalar law, arrays (energy series) -> vectorised."""
    def law(x):
        if np.size(x) == 1:
            return scalar(float(np.asarray(x).reshape(-1)[0]))
        return vector(x)
    return law


def actuator_laws(prb: ScalarPrb, params: PrbParameters, fr: Fractions, which: int):
    """(force, stiffness, energy) of one NiTi spring (per member) at the held fraction:
    prb_dynamics' actuator law (niti's mixed law, or xi F_hot without reset actuation);
    F1 exerts nothing while slack. The tangent is a central difference of the force."""
    def xi():
        return (fr.xi1 if fr.f1_taut else None) if which == 1 else fr.xi2

    def force(x):
        k = xi()
        return 0.0 if k is None else prb.actuator_force(x, k)

    def stiffness(x):
        k = xi()
        if k is None:
            return 0.0
        return (prb.actuator_force(x + _FD, k) - prb.actuator_force(x - _FD, k)) / (2 * _FD)

    def energy_scalar(x):
        k = xi()
        return 0.0 if k is None else prb.actuator_energy(x, k)

    def energy_vector(x):
        k = xi()
        x = np.asarray(x, dtype=float)
        return 0.0 * x if k is None else actuator_energy(params, x, k)
    return force, stiffness, _either(energy_scalar, energy_vector)


def tape_laws(prb: ScalarPrb, law):
    """(moment, stiffness, energy) of one tape end: ScalarPrb's scalar tape law (held equal
    to TapeLaw's), TapeLaw.energy_at on arrays, the tangent by central difference."""
    def stiffness(th):
        return (prb.tape_moment(th + _FD) - prb.tape_moment(th - _FD)) / (2 * _FD)
    return prb.tape_moment, stiffness, _either(prb.tape_energy, law.energy_at)
