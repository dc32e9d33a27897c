"""The laws' energies on plain floats that the beam's compiled observation calls
(laws.actuator.spring_energy_scalar, laws.tape.energy_scalar and cumulative_energies):
equal to the bit to the forms the models called before (the closures' scalar law, the
tape's array law), in Python and compiled, and the energies of their forces (a central
difference of the energy is the force or moment)."""
from __future__ import annotations

import numba
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_actuation.laws import niti
from jumper_description import load_description
from jumper_sim_node.integrators import jit
from jumper_sim_node.laws.actuator import (
    COLD,
    ActuatorLaw,
    Fractions,
    law_coefficients,
    law_row,
    spring_energy_scalar,
    spring_fields,
    spring_law_scalar,
    spring_laws,
    spring_state,
)
from jumper_sim_node.laws.tape import cumulative_energies, energy_scalar, tape_spring

D = load_description()
S = D.actuation.niti
TAPE = tape_spring(D.tape_law)
R, MO, K, CUM = TAPE.table
jit.compile_source(law_coefficients, spring_energy_scalar, energy_scalar)


@numba.njit
def _spring_energy_compiled(row, kind, x, xi):
    return spring_energy_scalar(law_coefficients(row), kind, x, xi)


@numba.njit
def _tape_energy_compiled(r, mo, k, cum, th):
    return energy_scalar(r, mo, k, cum, th)


def _bits(a, b) -> bool:
    return np.float64(a).tobytes() == np.float64(b).tobytes()


extension = st.floats(-0.05, 0.15, allow_nan=False)
fraction = st.floats(-0.5, 1.5, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(x=extension, xi1=fraction, xi2=fraction, taut=st.booleans(), unilateral=st.booleans())
def test_spring_energy_scalar_is_the_closures_to_the_bit(x, xi1, xi2, taut, unilateral):
    """Every kind (with its state) gives the energy of the closures the beam called, in
    Python and compiled; the cold kind the cold law's scalar form."""
    law = ActuatorLaw(S, unilateral)
    fr = Fractions()
    fr.xi1, fr.xi2, fr.f1_taut = xi1, xi2, taut
    row = np.array(law_row(S))
    for w in (1, 2):
        kind, xi = spring_state(law, fr, w)()
        want = spring_laws(law, fr, w)[2](x)
        for got in (spring_energy_scalar(spring_fields(S), kind, x, xi),
                    _spring_energy_compiled(row, kind, x, xi)):
            assert _bits(got, want), (kind, got, want)
    assert _bits(spring_energy_scalar(spring_fields(S), COLD, x, 0.0),
                 niti.cold_energy_scalar(S, x))


@settings(max_examples=200, deadline=None)
@given(x=st.floats(0.001, 0.15), xi=st.floats(0.0, 1.0), kind=st.sampled_from([0, 1, 3]))
def test_spring_energy_is_the_integral_of_the_force(x, xi, kind):
    h = 1e-7
    row = law_coefficients(np.array(law_row(S)))
    fd = (spring_energy_scalar(row, kind, x + h, xi)
          - spring_energy_scalar(row, kind, x - h, xi)) / (2 * h)
    f = spring_law_scalar(row, kind, x, xi, False)[0]
    assert abs(fd - f) <= 1e-6 * max(abs(f), 1.0)


@settings(max_examples=300, deadline=None)
@given(th=st.one_of(st.floats(-0.5, 2.0, allow_nan=False), st.sampled_from(list(R))))
def test_tape_energy_scalar_is_the_law_to_the_bit(th):
    """Floats (the lists), arrays (searchsorted) and compiled: one expression, the same
    bits; its derivative is the moment off the kinks."""
    e = energy_scalar(R, MO, K, CUM, th)
    assert _bits(e, TAPE.energy(th)) and _bits(e, TAPE.energy(np.array([th]))[0])
    assert _bits(_tape_energy_compiled(R, MO, K, CUM, th), e)
    h = 1e-7
    if min(abs(th - r) for r in R) > 10 * h:
        fd = (energy_scalar(R, MO, K, CUM, th + h) - energy_scalar(R, MO, K, CUM, th - h)) / (2 * h)
        assert abs(fd - TAPE.moment(th)) <= 1e-6 * max(abs(TAPE.moment(th)), 1e-3)


def test_cumulative_energies_are_the_moments_trapezoids():
    """cum[i] = integral of the piecewise linear moment from the first point: np.trapezoid
    on the points, and the table's own."""
    cum = cumulative_energies(list(R), list(MO))
    assert cum == CUM.tolist()
    for i in range(len(R)):
        assert np.isclose(cum[i], np.trapezoid(MO[:i + 1], R[:i + 1]), rtol=1e-14, atol=1e-18)
