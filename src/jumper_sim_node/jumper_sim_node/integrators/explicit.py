"""The explicit integrators of the pseudo-rigid-body model, written once (no rclpy).

* :func:`rk4_step`: the classical fourth-order Runge-Kutta step on a tuple state whose
  components are floats or numpy arrays (one design or a batch), the one RK4 of the
  project: :func:`rk4_second_order_step` is the same step on x'' = acc(x, x') with the
  acceleration at the start known, written out operation for operation so that numba can
  compile it (the paper-mode snap and, compiled, the design batch prb.batch_kernel),
  :func:`rk4_march` repeats it (a flight, the tests' reference solutions).
* :class:`Dop853Step`: one accepted step of Dormand and Prince's DOP853 with scipy's error
  norm, step-size control and dense output (scipy.integrate.DOP853's algorithm, tableau in
  :mod:`jumper_sim_node.integrators.dop853_tableau`) on lists of plain floats: the full
  cycle's state has 3 to 5 components, where numpy's per-call overhead dominated the step.
  test_integrators holds its steps and dense output equal to scipy.integrate.DOP853 (public
  API) to rounding.
"""
from __future__ import annotations

import math

from jumper_sim_node.integrators.dop853_tableau import (
    N_STAGES,
    N_STAGES_EXTENDED,
    STAGES,
    C,
    dense,
    err3,
    err5,
    step_b,
)

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0      # scipy's RungeKutta step control
ERROR_EXPONENT = -1.0 / 8.0                          # -1 / (error estimator order + 1)


class IntegrationError(RuntimeError):
    """The step size collapsed (one-line message naming the time)."""


def rk4_step(f, y: tuple, h, k1: tuple | None = None) -> tuple:
    """One classical RK4 step of y' = f(y) (autonomous) from the tuple y with step h (a
    float, or an array for per-design steps); ``k1`` = f(y) when already known."""
    hh = 0.5 * h
    k1 = f(y) if k1 is None else k1
    k2 = f(tuple(a + hh * b for a, b in zip(y, k1)))
    k3 = f(tuple(a + hh * b for a, b in zip(y, k2)))
    k4 = f(tuple(a + h * b for a, b in zip(y, k3)))
    h6 = h / 6.0
    return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4))


def rk4_second_order_step(acc, x, v, a, h, *args) -> tuple:
    """One :func:`rk4_step` of x'' = acc(x, x', *args)[0] from (x, v) with
    a = acc(x, v, *args)[0] known: (x, v) after h. Floats or per-design arrays (then h may
    be per design too). The same step as rk4_step on the state (x, v) with the derivative
    (v, acc), operation for operation (test_integrators holds them equal to the bit),
    written out on plain arithmetic so that the compiled batch (prb.batch_kernel, through
    integrators.jit) runs this very function."""
    hh = 0.5 * h
    x2, v2 = x + hh * v, v + hh * a
    a2 = acc(x2, v2, *args)[0]
    x3, v3 = x + hh * v2, v + hh * a2
    a3 = acc(x3, v3, *args)[0]
    x4, v4 = x + h * v3, v + h * a3
    a4 = acc(x4, v4, *args)[0]
    h6 = h / 6.0
    return (x + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + h6 * (a + 2.0 * a2 + 2.0 * a3 + a4))


def rk4_march(f, y: tuple, h, n: int) -> tuple:
    """n :func:`rk4_step` of y' = f(y) with the step h from the tuple y: the state after."""
    for _ in range(n):
        y = rk4_step(f, y, h)
    return y


class Dop853Step:
    """One accepted DOP853 step of y' = fun(t, y) (lists of floats); its dense output is
    built on first use (three more evaluations of the right-hand side).

    Attributes: ``t_old``, ``t``, ``y_old``, ``y``, ``f`` = fun(t, y), ``h`` (the step
    taken) and ``h_next`` (the size scipy would try next)."""

    __slots__ = ('K', '_F', 'f', 'fun', 'h', 'h_next', 't', 't_old', 'y', 'y_old')

    def __init__(self, fun, t, y, f, h_abs, t_bound, rtol, atol, n_norm=None):  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
        """From (t, y, f = fun(t, y)) trying the step h_abs, clipped at t_bound; rejected
        tries shrink it as scipy's RungeKutta does. ``atol``: per component. ``n_norm``:
        the dimension of the RMS error norm (default len(y); components a caller does not
        integrate count as exact zeros)."""
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        n = len(y)
        n_norm = n if n_norm is None else n_norm
        rejected = False
        while True:
            if h_abs < min_step:
                raise IntegrationError(f'integration failed at t = {t:.6f} s (step size '
                                       'too small)')
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)
            K = [f]
            for s in range(1, N_STAGES):
                K.append(fun(t + C[s] * h, STAGES[s](y, K, h)))
            y_new = step_b(y, K, h)
            f_new = fun(t + h, y_new)
            K.append(f_new)
            err = _error_norm(err5(K), err3(K), y, y_new, h_abs, rtol, atol, n, n_norm)
            if err < 1.0:
                factor = (MAX_FACTOR if err == 0.0
                          else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
            rejected = True
        self.fun, self.t_old, self.t, self.y_old, self.y = fun, t, t_new, y, y_new
        self.f, self.K, self.h, self.h_next, self._F = f_new, K, h, h_abs, None

    def __call__(self, t):
        """The dense output (scipy's Dop853DenseOutput) at t, a list of floats."""
        F = self._F
        if F is None:
            K, h, t0, y0 = self.K, self.h, self.t_old, self.y_old
            for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
                K.append(self.fun(t0 + C[s] * h, STAGES[s](y0, K, h)))
            dy = [b - a for a, b in zip(y0, self.y)]
            f0 = K[0]
            rows = [dy, [h * a - d for a, d in zip(f0, dy)],
                    [2.0 * d - h * (a + b) for d, a, b in zip(dy, f0, self.f)]]
            rows += [[h * v for v in row] for row in dense(K)]
            F = self._F = list(zip(*rows[::-1]))      # per component, highest power first
        x = (t - self.t_old) / self.h
        x1 = 1.0 - x
        return [y0 + ((((((c6 * x + c5) * x1 + c4) * x + c3) * x1 + c2) * x + c1) * x1 + c0) * x
                for y0, (c6, c5, c4, c3, c2, c1, c0) in zip(self.y_old, F)]


def _error_norm(e5, e3, y, y_new, h_abs, rtol, atol, n, n_norm) -> float:  # noqa: PLR0917  (plain floats: compiled by numba, where a record costs a call)
    """scipy's DOP853 error norm: h |e5| / sqrt(|e5|^2 + 0.01 |e3|^2) in the RMS norm."""
    n5 = n3 = 0.0
    for i in range(n):
        sc = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
        a5, a3 = e5[i] / sc, e3[i] / sc
        n5 += a5 * a5
        n3 += a3 * a3
    if n5 == 0.0 and n3 == 0.0:
        return 0.0
    return h_abs * n5 / math.sqrt((n5 + 0.01 * n3) * n_norm)
