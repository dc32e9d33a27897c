"""NiTi laws (Eqs. 1-2) and the thermal transition."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_actuation.laws import niti
from jumper_description import load_description

S = load_description().actuation.niti
X = np.linspace(0.0, 0.11, 1101)


def test_eq1_eq2_in_paper_units():
    x_mm = 50.0
    assert niti.hot_force(S, x_mm * 1e-3) == pytest.approx(0.296 * x_mm)
    assert niti.cold_force(S, x_mm * 1e-3) == pytest.approx(
        3.419 * (1 - math.exp(-0.054 * x_mm)) + 0.0072 * x_mm)


def test_hot_exceeds_cold_over_the_stroke():
    assert np.all(niti.hot_force(S, X[50:]) > niti.cold_force(S, X[50:]))


def test_slack_below_l0():
    assert niti.force(S, -0.01, 0.3) == 0.0
    assert niti.force(S, 0.0, 1.0) == 0.0


def test_mixture_and_clipping():
    x = 0.08
    f = niti.force(S, x, 0.25)
    assert f == pytest.approx(0.75 * niti.cold_force(S, x) + 0.25 * niti.hot_force(S, x))
    assert niti.force(S, x, 1.7) == pytest.approx(niti.hot_force(S, x))


@pytest.mark.parametrize('xi', [0.0, 0.4, 1.0])
def test_stiffness_and_energy_are_derivative_and_integral(xi):
    h = 1e-7
    fd = (niti.force(S, X[1:] + h, xi) - niti.force(S, X[1:] - h, xi)) / (2 * h)
    assert np.allclose(niti.stiffness(S, X[1:], xi), fd, rtol=1e-6, atol=1e-6)
    de = (niti.energy(S, X[1:] + h, xi) - niti.energy(S, X[1:] - h, xi)) / (2 * h)
    assert np.allclose(de, niti.force(S, X[1:], xi), rtol=1e-6, atol=1e-7)


def test_thermal_first_order_exact():
    xi = 0.0
    for _ in range(10):
        xi = niti.advance_fraction(xi, True, 0.1 * S.heating_time_constant, S)
    assert xi == pytest.approx(1 - math.exp(-1.0))
    back = niti.advance_fraction(xi, False, S.cooling_time_constant, S)
    assert back == pytest.approx(xi * math.exp(-1.0))
    assert niti.fraction_rate(0.2, True, S) == pytest.approx(0.8 / S.heating_time_constant)
    with pytest.raises(ValueError):
        niti.advance_fraction(0.5, True, -1.0, S)
