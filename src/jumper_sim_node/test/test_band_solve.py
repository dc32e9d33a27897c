"""The banded solve the beam's compiled Newton iterations call (models.beam.band_solve):
LAPACK's dgbsv reached from compiled code is the routine scipy's wrapper calls, so it gives
the same bits, solves what it is given, and reports a singular matrix instead of dividing
by zero."""
from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_sim_node.models.beam.band_solve import gbsv


def band_system(n, kl, ku, seed, singular_col=None):
    """A random n x n matrix with kl sub- and ku super-diagonals, in LAPACK's gbsv layout
    (2 kl + ku + 1 rows, Fortran order), its dense form and a right-hand side."""
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            A[i, j] = rng.standard_normal()
    if singular_col is not None:
        A[:, singular_col] = 0.0
    nrow = 2 * kl + ku + 1
    ab = np.zeros((nrow, n), order='F')
    for j in range(n):
        for i in range(max(0, j - ku), min(n, j + kl + 1)):
            ab[kl + ku + i - j, j] = A[i, j]
    return A, ab, rng.standard_normal(n)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 60), kl=st.integers(0, 9), ku=st.integers(0, 9),
       seed=st.integers(0, 2**32 - 1))
def test_the_same_bits_as_scipys_dgbsv_and_a_solution(n, kl, ku, seed):
    kl, ku = min(kl, n - 1), min(ku, n - 1)
    A, ab, b = band_system(n, kl, ku, seed)
    _, _, x_ref, info_ref = scipy.linalg.lapack.dgbsv(kl, ku, ab.copy(order='F'), b.copy())
    ab1, x = ab.copy(order='F'), b.copy()
    info = gbsv(kl, ku, ab1.shape[0], ab1.T.reshape(-1), x)      # in place, flat
    assert info == info_ref
    if info == 0:
        np.testing.assert_array_equal(x, x_ref)
        scale = np.abs(A).sum(axis=1) @ np.abs(x) + np.abs(b).max()
        assert np.abs(A @ x - b).max() <= 1e-10 * max(scale, 1.0)


def test_a_singular_matrix_is_reported():
    _, ab, b = band_system(12, 3, 2, seed=7, singular_col=5)
    info = gbsv(3, 2, ab.shape[0], ab.T.reshape(-1), b)
    assert info == 6                     # LAPACK's 1-based column of the zero pivot
