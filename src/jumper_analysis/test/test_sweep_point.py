"""The beam sweep's task (beam_sweep.sweep_point: the loaded base description with a
point's overrides, the grid checked before) computes what beam_point (which reads the YAML
and checks the one design) computes for the design the point names, bit for bit; and a
Ctrl-C stops a serial run at once."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from jumper_analysis.design import parallel
from jumper_analysis.design.beam_sweep import (
    METRICS,
    beam_point,
    design_overrides,
    run_beam_sweep,
    sweep_point,
)
from jumper_analysis.design.sweep import COLUMNS, KEYS
from jumper_description.design.description import DescriptionError, load_description

SWEPT = [v[0] for v in KEYS.values()]


def built(base, point):
    """The Description of ``base`` + ``point`` (override lists) as beam_point builds it
    (from the YAML) and as sweep_point does (from the loaded base), or their refusals."""
    try:
        whole = load_description(None, [*base, *point])
    except DescriptionError as exc:
        whole = f'refused: {exc}'
    loaded = load_description(None, base or None)
    try:
        derived = loaded.with_overrides(point)
    except DescriptionError as exc:
        derived = f'refused: {exc}'
    return whole, derived


def fields(desc) -> dict:
    """Every field of a Description but its ``source`` (the text naming where it came
    from, which no model reads)."""
    return {f.name: getattr(desc, f.name) for f in dataclasses.fields(desc)
            if f.name != 'source'}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.filter_too_much])
@given(data=st.data())
def test_the_point_on_the_loaded_base_is_the_design_the_yaml_names(overlays, data):
    """Any base overlay that loads and any overrides of the swept keys (near the default,
    at and beyond their domains, junk): the same Description but its source, or the same
    refusal."""
    base = data.draw(overlays(near=0.9), label='base')
    try:
        load_description(None, base)
    except DescriptionError:
        assume(False)                                # the sweep refuses it before any task
    point = data.draw(overlays(keys=SWEPT), label='point')
    whole, derived = built(base, point)
    if isinstance(whole, str) or isinstance(derived, str):
        assert whole == derived
    else:
        assert fields(whole) == fields(derived)


def bits(r: dict) -> tuple:
    return tuple(np.float64(r[k]).view(np.int64) for k in METRICS) + (r['reason'],)


def test_sweep_point_equals_beam_point_bitwise():
    """A design that lifts off and one the description refuses (a swept key out of its
    domain): the same metrics to the bit, the same reason."""
    base = load_description()
    lifts = sweep_point(base, ('corner.alpha_deg=52.5', 'mass.total_g=66.0'), 'with', 0.0)
    assert lifts['reason'] == ''
    refused = sweep_point(base, ('corner.alpha_deg=95.0',), 'with', 0.0)
    assert refused['reason'].startswith('corner.alpha_deg: must be < 90')
    assert bits(lifts) == bits(beam_point(None, ('corner.alpha_deg=52.5', 'mass.total_g=66.0'),
                                          'with', 0.0))
    assert bits(refused) == bits(beam_point(None, ('corner.alpha_deg=95.0',), 'with', 0.0))


def test_the_sweep_gives_each_design_beam_point_s_figures():
    """run_beam_sweep (serial) against beam_point of each design's overrides, bitwise."""
    axes = [('alpha_deg', np.array([51.0, 57.5])), ('l0_mm', np.array([27.0]))]
    out = run_beam_sweep(None, [], axes, KEYS, COLUMNS, case='with', workers=1)
    mesh = np.meshgrid(*[a[1] for a in axes], indexing='ij')
    flat = {a[0]: m.ravel() for a, m in zip(axes, mesh)}
    for i in range(2):
        r = beam_point(None, design_overrides(flat, i, KEYS), 'with', 0.0)
        assert bits({k: out[k][i] for k in (*METRICS, 'reason')}) == bits(r)


def _interrupt():
    raise KeyboardInterrupt


def test_ctrl_c_stops_the_serial_run_at_once():
    """A KeyboardInterrupt is the user's, not a design's: it leaves submit, not a future
    (the serial sweep used to run every remaining design first)."""
    with pytest.raises(KeyboardInterrupt):
        parallel.InlineExecutor().submit(_interrupt)
