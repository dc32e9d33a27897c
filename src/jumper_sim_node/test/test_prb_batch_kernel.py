"""The compiled PRB batch (prb.batch on prb.batch_kernel, numba): the same answers as the
numpy march it replaced, the same equations as the scalar path, and the same numbers
compiled and interpreted (NUMBA_DISABLE_JIT=1).

data/prb_batch_before_jit.json holds the figures of main 7210ab4's batch_snap (the numpy
march, before the kernel), written by :func:`figures` on that tree for the CASES below.
They agree to ~1.5e-15 relative, not to the bit: the numpy march took np.sin/np.cos on
arrays, the kernel takes the C library's sin/cos on floats (the same as ScalarPrb), which
differ in the last ulp; the tolerance is 1e-12 relative. Status codes and step counts are
equal.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jumper_description import load_description
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb import batch_kernel as kern
from jumper_sim_node.models.prb.batch import batch_snap_description
from jumper_sim_node.models.prb.dynamics import PrbParameters, ScalarPrb

DATA = Path(__file__).parent / 'data' / 'prb_batch_before_jit.json'
ALPHA = np.radians(np.linspace(45.0, 65.0, 12))
LOSSES = ['losses.foot_friction_coefficient=0.3', 'losses.fold_damping_Nmm_s_per_rad=0.5']
#: name: (overrides, batch_snap_description keywords): both cases, gravity, friction,
#: damping, extra masses, and designs that run out of time (status 3)
CASES = {
    'with': (None, {'case': 'with'}),
    'without_gravity': (None, {'case': 'without', 'gravity': 9.81}),
    'losses_mtop': (LOSSES, {'case': 'with', 'gravity': 9.81, 'm_top': np.linspace(0.0, 2e-3, 12)}),
    'short': (None, {'case': 'with', 't_end': 2.5e-3}),
}
FIELDS = ('t_liftoff', 'theta', 'theta_dot', 'ke_vertical', 'v_com')


def figures(name: str) -> dict:
    over, kw = CASES[name]
    r = batch_snap_description(load_description(None, over), alpha=ALPHA, **kw)
    out = {f: [None if not math.isfinite(v) else float(v) for v in getattr(r, f)]
           for f in FIELDS}
    return {**out, 'status': [int(s) for s in r.status], 'steps': int(r.steps)}


@pytest.mark.parametrize('name', sorted(CASES))
def test_the_compiled_batch_gives_the_numpy_marchs_figures(name):
    want, got = json.loads(DATA.read_text())[name], figures(name)
    assert got['status'] == want['status'] and got['steps'] == want['steps']
    for f in FIELDS:
        w = np.array([np.nan if v is None else v for v in want[f]])
        g = np.array([np.nan if v is None else v for v in got[f]])
        assert np.array_equal(np.isnan(g), np.isnan(w)), f
        ok = ~np.isnan(w)
        np.testing.assert_allclose(g[ok], w[ok], rtol=1e-12, atol=0.0, err_msg=f)


def _kernel_args(p: PrbParameters) -> tuple:
    """The per-design arguments of batch_kernel.contact for scalar parameters (as
    prb.batch's _run_kernel lays them out for one design)."""
    g = p.geometry
    ex = g.extra_masses
    return ((g.a, g.b, g.alpha, g.l1, g.l2, g.l0, g.ei), g.m,
            None if ex is None else tuple(float(v) for v in ex),
            tape_spring(p.tape_law).table[:3], kern.spring_fields(p.niti), p.unilateral,
            float(p.f2_count), p.f1_share, p.gravity, p.damping, p.friction,
            p.friction * float(g.foot_lever), p.slip_rate)


@settings(max_examples=60, deadline=None)
@given(th=st.floats(0.05, 1.2), thd=st.floats(-50.0, 200.0),
       case=st.sampled_from(['with', 'without']), friction=st.sampled_from([0.0, 0.4]),
       damping=st.sampled_from([0.0, 1e-3]), gravity=st.sampled_from([0.0, 9.81]),
       m_top=st.sampled_from([None, 1e-3]))
def test_the_kernels_contact_is_scalar_prbs_to_the_bit(th, thd, case, friction, damping,
                                                        gravity, m_top):
    over = [f'losses.foot_friction_coefficient={friction}']
    p = PrbParameters.from_description(load_description(None, over), case=case,
                                       gravity=gravity, damping=damping)
    if m_top is not None:
        p = replace(p, geometry=replace(p.geometry, m_top=m_top))
        assert p.geometry.extra_masses is not None
    want = ScalarPrb(p).contact(th, thd, 0.0, 0.0, f1_active=False)
    got = kern.contact(th, thd, *_kernel_args(p))
    assert got == tuple(want)


PROBE = r'''
import json, sys
sys.path[:0] = json.loads(sys.argv[1])
from test_prb_batch_kernel import CASES, figures
print(json.dumps({n: figures(n) for n in CASES}))
'''


def test_interpreted_and_compiled_kernels_agree_to_the_bit():
    """NUMBA_DISABLE_JIT=1 runs the same functions in Python: the very same numbers."""
    env = {**os.environ, 'NUMBA_DISABLE_JIT': '1'}
    proc = subprocess.run([sys.executable, '-c', PROBE,
                           json.dumps([str(Path(__file__).parent), *sys.path])],
                          check=False, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    interpreted = json.loads(proc.stdout.strip().splitlines()[-1])
    assert interpreted == {n: figures(n) for n in CASES}     # JSON floats: repr, exact
