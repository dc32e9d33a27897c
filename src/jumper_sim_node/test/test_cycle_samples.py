"""The cycle's samples as columns (cycle.samples.sample_arrays): the floats, flags and phase
of every field, as one array per column would hold them, for any samples and none."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_sim_node.cycle.samples import (
    FLAG_FIELDS,
    SAMPLE_FIELDS,
    CycleSample,
    new_sample,
    sample_arrays,
)

NUMBER = st.floats(allow_nan=True, allow_infinity=True, width=64)


def one_per_column(samples) -> dict:
    """The columns built one array per column (the form sample_arrays replaced)."""
    dtype = {'phase': object, **dict.fromkeys(FLAG_FIELDS, bool)}
    return {k: np.array([getattr(s, k) for s in samples], dtype=dtype.get(k, float))
            for k in SAMPLE_FIELDS}


@st.composite
def samples(draw):
    out = []
    for _ in range(draw(st.integers(0, 6))):
        values = [draw(st.booleans()) if k in FLAG_FIELDS
                  else draw(st.sampled_from(['S1', 'SNAPPING', 'AIRBORNE'])) if k == 'phase'
                  else draw(NUMBER) for k in SAMPLE_FIELDS]
        out.append(new_sample(values))
    return out


@settings(max_examples=60, deadline=None)
@given(samples())
def test_the_columns_are_those_of_one_array_per_column(rows):
    got, want = sample_arrays(rows), one_per_column(rows)
    assert list(got) == list(SAMPLE_FIELDS)
    for k in SAMPLE_FIELDS:
        assert got[k].dtype == want[k].dtype and got[k].shape == (len(rows),), k
        assert np.array_equal(got[k], want[k], equal_nan=got[k].dtype == float), k


def test_a_sample_built_by_new_sample_is_the_constructors():
    values = [0.5, 'AIRBORNE', False] + [float(k) for k in range(len(SAMPLE_FIELDS) - 3)]
    for k, name in enumerate(SAMPLE_FIELDS):
        if name in FLAG_FIELDS:
            values[k] = True
    fast, slow = new_sample(values), CycleSample(*values)
    assert fast == slow and fast.shape is None
    assert all(getattr(fast, k) == getattr(slow, k) or math.isnan(getattr(slow, k))
               for k in SAMPLE_FIELDS)
