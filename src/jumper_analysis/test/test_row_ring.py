"""The analysis node's bounded row memory (jumper_analysis.nodes.row_ring) against a deque."""
from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from jumper_analysis.nodes.row_ring import RowRing


def _rows(start, n, width=3):
    t = np.arange(start, start + n, dtype=float)
    return np.column_stack([t] + [t * (k + 2) for k in range(width - 1)])


@pytest.mark.parametrize('sizes', [[1] * 12, [3, 4, 5], [7], [10], [25], [2, 9, 1, 11, 3]])
def test_keeps_the_latest_rows_in_order_like_a_bounded_deque(sizes):
    ring, ref, start = RowRing(10, 3), deque(maxlen=10), 0
    for n in sizes:
        block = _rows(start, n)
        start += n
        ring.extend(block)
        ref.extend(block)
        assert len(ring) == len(ref)
        np.testing.assert_array_equal(ring.ordered(), np.array(ref))


def test_from_last_before_is_the_reverse_scan():
    ring = RowRing(10, 3)
    ring.extend(_rows(0, 14))                       # keeps t = 4..13
    np.testing.assert_array_equal(ring.from_last_before(8.5)[:, 0], [8, 9, 10, 11, 12, 13])
    np.testing.assert_array_equal(ring.from_last_before(8.0)[:, 0], [7] + list(range(8, 14)))
    np.testing.assert_array_equal(ring.from_last_before(2.0)[:, 0], list(range(4, 14)))


def test_memory_is_the_preallocated_array_and_bad_sizes_refused():
    ring = RowRing(1000, 12)
    for _ in range(50):
        ring.extend(np.ones((97, 12)))
    assert ring.rows.nbytes == 1000 * 12 * 8 and len(ring) == 1000
    with pytest.raises(ValueError):
        RowRing(0, 12)
    with pytest.raises(ValueError):
        ring.extend(np.ones((2, 5)))
