"""Fixtures shared by the packages' unit tests (src/*/test) and tests/."""
from __future__ import annotations

import copy

import pytest


@pytest.fixture(scope='module')
def rclpy_context(tmp_path_factory):
    """An rclpy Context of its own, without discovery (no DDS traffic), logs in a temp
    directory; shut down after the module."""
    mp = pytest.MonkeyPatch()
    mp.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'OFF')
    mp.setenv('ROS_LOG_DIR', str(tmp_path_factory.mktemp('ros_log')))
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
        mp.undo()


@pytest.fixture(scope='session', autouse=True)
def user_cache(tmp_path_factory):
    """The tests' own user cache directory (XDG_CACHE_HOME, also for the CLIs they start):
    a report cached by a user's run is never what a test reads."""
    mp = pytest.MonkeyPatch()
    mp.setenv('XDG_CACHE_HOME', str(tmp_path_factory.mktemp('xdg_cache')))
    yield
    mp.undo()


@pytest.fixture(scope='session')
def overlays():
    """``overlays(keys=None, near=0.7)``: a hypothesis strategy of partial description
    overlays, lists of ``key=value`` texts as ``--set`` takes them (one to four keys of
    ``keys``, default every key of the schema). A value is near the default (a factor in
    [0.5, 1.5], with probability about ``near``), at or just beyond an end of the key's
    domain, or beyond it in every way a user may type: 0, negative, 1e-300, 1e300, NaN,
    inf, a number written as 1e7, a string, a list, nothing. The property tests of every
    entry point that takes a design draw from it."""
    from hypothesis import strategies as st

    from jumper_description.design.description import load_description
    from jumper_description.design.schema import SCHEMA
    from jumper_description.design.tree import flatten

    default = dict(load_description().raw)
    schema = dict(flatten(SCHEMA))
    junk = st.sampled_from(['.nan', '.inf', '-.inf', '1e300', '-1e300', '1e-300', '0', '-1',
                            '1e7', '1E-3', 'abc', "'12'", '[1, 2]', '{a: 1}', 'null', 'true',
                            ''])

    def setting(key_value) -> str:       # a named function: failing examples show the key
        return '='.join(key_value)

    def number_text(x: float) -> str:
        return repr(float(x))

    def near_value(key):
        d = default[key]
        spec = schema[key]
        if spec.kind == 'str':
            return st.sampled_from(list(spec.choices) or [str(d), 'x'])
        if spec.kind == 'int':
            return st.sampled_from([d, d - 1, d + 1]).map(str)
        if spec.kind == 'floats':
            return st.floats(0.9, 1.1).map(lambda f: '[' + ', '.join(
                number_text(v * f) for v in d) + ']')
        return st.floats(0.5, 1.5).map(lambda f: number_text(d * f))

    def edge_value(key):
        spec = schema[key]
        ends = [e for e in (spec.low, spec.high) if e is not None]
        if not ends or spec.kind in ('str', 'floats'):
            return junk
        step = st.sampled_from([0.0, 1e-9, -1e-9, 1e-3, -1e-3])
        return st.tuples(st.sampled_from(ends), step).map(
            lambda es: number_text(es[0] * (1.0 + es[1]) + es[1]))

    def build(keys=None, near: float = 0.7):
        keys = sorted(schema) if keys is None else list(keys)
        pick = st.lists(st.sampled_from(keys), min_size=1, max_size=min(4, len(keys)),
                        unique=True)
        weighted = st.floats(0.0, 1.0)
        return pick.flatmap(lambda ks: st.tuples(*[
            st.tuples(st.just(k), weighted.flatmap(
                lambda w, k=k: (near_value(k) if w < near else
                                st.one_of(edge_value(k), junk)))).map(setting)
            for k in ks])).map(list)

    return build


@pytest.fixture(scope='session')
def prb_default_cycle():
    """``prb_default_cycle(case)``: ``run_full_cycle(load_description(), case=case)`` (the
    PRB's whole cycle of the default design at the default rates), computed once for the
    session and shared by the modules that test that one run (test_cycle_figures,
    test_cycle_ledger, test_cycle_identity). Each call returns a deep copy, so no test can
    see what another did to its result."""
    from jumper_description import load_description
    from jumper_sim_node.cycle.runner import run_full_cycle

    runs: dict = {}

    def run(case: str):
        if case not in runs:
            runs[case] = run_full_cycle(load_description(), case=case)
        return copy.deepcopy(runs[case])

    return run
