"""The laws' plain-float forms that the beam's compiled assembly calls (laws.actuator's
spring_law_scalar, laws.tape's moment_scalar and tangent_scalar, niti's
cold_stiffness_scalar): each equal to the bit to the form the models called before
(the closures, the methods, the array laws), in Python and compiled."""
from __future__ import annotations

import bisect
import dataclasses

import numba
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_actuation.laws import niti
from jumper_description import load_description
from jumper_sim_node.integrators import jit
from jumper_sim_node.laws.actuator import (
    COLD,
    MIXED,
    SLACK,
    UNILATERAL,
    ActuatorLaw,
    Fractions,
    cold_spring_laws,
    cold_state,
    law_coefficients,
    law_row,
    spring_fields,
    spring_law_scalar,
    spring_laws,
    spring_state,
)
from jumper_sim_node.laws.tape import (
    TANGENT_STEP,
    moment_scalar,
    segment_index,
    tangent_scalar,
    tape_spring,
)

D = load_description()
S = D.actuation.niti
TAPE = tape_spring(D.tape_law)
R, MO, K = TAPE.table[:3]
jit.compile_source(law_coefficients, spring_law_scalar, moment_scalar, tangent_scalar)


@numba.njit
def _spring_law_compiled(row, kind, x, xi, want_k):
    return spring_law_scalar(law_coefficients(row), kind, x, xi, want_k)    # as the beam


@numba.njit
def _tape_compiled(r, mo, k, th):
    return moment_scalar(r, mo, k, th), tangent_scalar(r, mo, k, th)


extension = st.floats(-0.05, 0.15, allow_nan=False)
rotation = st.one_of(st.floats(-0.5, 2.0, allow_nan=False), st.sampled_from(list(R)))
fraction = st.floats(-0.5, 1.5, allow_nan=False)


def _bits(a, b) -> bool:
    return np.float64(a).tobytes() == np.float64(b).tobytes()


@settings(max_examples=300, deadline=None)
@given(x=st.one_of(extension, st.sampled_from([0.0, -0.0, 5e-324, 1e-12])),
       plateau=st.floats(0.0, 1e3), decay=st.floats(1e-3, 1e6), stiff=st.floats(0.0, 1e4))
def test_cold_stiffness_scalar_is_the_array_law_to_the_bit(x, plateau, decay, stiff):
    spring = dataclasses.replace(S, cold_plateau=plateau, cold_decay=decay,
                                 cold_stiffness=stiff)
    assert _bits(niti.cold_stiffness_scalar(spring, x), niti.cold_stiffness(spring, x))
    assert _bits(niti.cold_stiffness_scalar(spring, x),
                 niti.cold_stiffness(spring, np.array([x]))[0])


@settings(max_examples=300, deadline=None)
@given(th=rotation)
def test_tape_scalar_forms_are_the_law_to_the_bit(th):
    """The bisection is bisect_right's; the moment the table's (lists, arrays, the array
    law); the tangent the central difference of the moment; compiled the same bits."""
    r = TAPE.table[0].tolist()
    assert segment_index(r, th) == max(bisect.bisect_right(r, th) - 1, 0)
    m = moment_scalar(R, MO, K, th)
    assert _bits(m, TAPE.moment(np.array([th]))[0]) and _bits(m, TAPE.moment(th))
    h = TANGENT_STEP
    old = (TAPE.moment(np.array([th + h]))[0] - TAPE.moment(np.array([th - h]))[0]) / (2 * h)
    assert _bits(tangent_scalar(R, MO, K, th), old) and _bits(TAPE.tangent(th), old)
    cm, ck = _tape_compiled(R, MO, K, th)
    assert _bits(cm, m) and _bits(ck, old)


@settings(max_examples=300, deadline=None)
@given(x=extension, xi1=fraction, xi2=fraction, taut=st.booleans(),
       unilateral=st.booleans(), want_k=st.booleans())
def test_spring_law_scalar_is_the_closures_to_the_bit(x, xi1, xi2, taut, unilateral,
                                                      want_k):
    """Every kind of spring_law_scalar (with its state) gives the force and stiffness of
    the closures the beam's Python assembly called, in Python and compiled."""
    law = ActuatorLaw(S, unilateral)
    fr = Fractions()
    fr.xi1, fr.xi2, fr.f1_taut = xi1, xi2, taut
    coefs, row = spring_fields(S), np.array(law_row(S))
    cases = [(spring_laws(law, fr, w)[:2], spring_state(law, fr, w)) for w in (1, 2)]
    cases.append((cold_spring_laws(S)[:2], cold_state))
    for (force, stiffness), state in cases:
        kind, xi = state()
        want = (force(x), stiffness(x) if want_k else 0.0)
        for got in (spring_law_scalar(coefs, kind, x, xi, want_k),
                    spring_law_scalar(law_coefficients(row), kind, x, xi, want_k),
                    _spring_law_compiled(row, kind, x, xi, want_k)):
            assert _bits(got[0], want[0]) and _bits(got[1], want[1]), (kind, got, want)
    assert spring_state(law, fr, 1)()[0] == (
        SLACK if not taut else (UNILATERAL if unilateral else MIXED))
    assert cold_state()[0] == COLD
