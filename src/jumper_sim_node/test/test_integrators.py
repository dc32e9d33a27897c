"""The integrators module against scipy's public DOP853 and the RK4 order of accuracy."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import DOP853

from jumper_description import load_description
from jumper_sim_node.integrators.explicit import (
    Dop853Step,
    IntegrationError,
    rk4_march,
    rk4_second_order_step,
    rk4_step,
)
from jumper_sim_node.models.prb.model import ATOL, RTOL_REF, PrbModel
from jumper_sim_node.models.structure import Mode

D = load_description()


def _flight_rhs():
    """The PRB flight equations (F1 taut, cold F2, S2 side): a stiff-enough nonlinear test
    problem."""
    return PrbModel(D, 'with').rhs(Mode(False, False, 0.0, 0.0), 0.3)


def test_a_step_and_its_dense_output_are_scipys():
    """Same start, same first step: state, proposal and dense output equal to rounding."""
    fun = _flight_rhs()
    y0 = [0.3, 20.0, 0.01, 1.0, 0.0]
    ref = DOP853(lambda t, y: np.array(fun(t, list(y))), 0.0, np.array(y0), 0.02,
                 rtol=RTOL_REF, atol=np.array(ATOL), first_step=2e-4)
    ref.step()
    st = Dop853Step(fun, 0.0, y0, fun(0.0, y0), 2e-4, 0.02, RTOL_REF, ATOL)
    assert st.t == ref.t
    assert np.allclose(st.y, ref.y, rtol=1e-14, atol=1e-16)
    assert st.h_next == pytest.approx(ref.h_abs, rel=1e-6)
    dense = ref.dense_output()
    for tt in np.linspace(0.0, st.t, 7):
        assert np.allclose(st(tt), dense(tt), rtol=1e-13, atol=1e-15)


def test_the_step_sequence_is_scipys():
    """Over a whole interval: the same number of steps (rounding may move one) and the same
    end state to the tolerance."""
    fun = _flight_rhs()
    y0 = [0.3, 20.0, 0.01, 1.0, 0.0]
    ref = DOP853(lambda t, y: np.array(fun(t, list(y))), 0.0, np.array(y0), 0.02,
                 rtol=RTOL_REF, atol=np.array(ATOL), first_step=2e-4)
    n_ref = 0
    while ref.status == 'running':
        ref.step()
        n_ref += 1
    t, y, h, n = 0.0, y0, 2e-4, 0
    f = fun(t, y)
    while t < 0.02:
        st = Dop853Step(fun, t, y, f, h, 0.02, RTOL_REF, ATOL)
        t, y, f, h, n = st.t, st.y, st.f, st.h_next, n + 1
    assert abs(n - n_ref) <= 1
    assert np.allclose(y[:4], ref.y[:4], rtol=1e-8, atol=1e-10)


def test_step_collapse_is_an_error():
    def blowup(_t, y):
        return [1.0 / (1.0 - y[0]) ** 3]
    t, y, h = 0.0, [0.0], 0.1
    with pytest.raises(IntegrationError, match='step size too small'):
        for _ in range(10000):
            st = Dop853Step(blowup, t, y, blowup(t, y), h, 10.0, 1e-10, [1e-12])
            t, y, h = st.t, st.y, st.h_next


@pytest.mark.parametrize('vector', [False, True])
def test_rk4_is_fourth_order_on_a_pendulum(vector):
    """theta'' = -sin(theta): the error ratio between h and h/2 approaches 2^4 = 16, for a
    float state and for an array (batch) state alike."""
    def f(y):
        return (y[1], -np.sin(y[0]) if vector else -math.sin(y[0]))

    def solve(n):
        y = (np.array([1.0, 0.5]), np.zeros(2)) if vector else (1.0, 0.0)
        return np.asarray(rk4_march(f, y, 2.0 / n, n)[0], dtype=float)
    ref = solve(4096)
    e1, e2 = np.abs(solve(32) - ref), np.abs(solve(64) - ref)
    assert np.all((e1 / e2 > 14.0) & (e1 / e2 < 18.0))
    # the second-order form (acceleration at the start known) is the same step
    y0 = (np.array([1.0, 0.5]), np.array([0.2, -0.1])) if vector else (1.0, 0.2)

    def acc(x, v):
        return (-np.sin(x) if vector else -math.sin(x)), None
    got = rk4_second_order_step(acc, y0[0], y0[1], acc(*y0)[0], 0.01)
    for a, b in zip(got, rk4_step(f, y0, 0.01)):
        assert np.array_equal(a, b)
