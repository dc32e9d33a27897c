"""The design tools on the compiled PRB batch (issue 25): sweep.evaluate's figures equal
those of the numpy march it replaced, and a refused command line never loads the compiler.

data/sweep_before_jit.json: sweep.evaluate at main 7210ab4 (before the kernel) for 20
designs drawn in optimize's bench box (bench/bench_optimize.py, seed 25, rounded to 1e-3),
case 'with'. The snap's figures agree to ~5e-16 relative (the numpy march took np.sin on
arrays, the kernel the C library's sin on floats: an ulp apart), held to 1e-12; the reset
margin and the F2 stroke do not go through the kernel and are equal to the bit.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from jumper_analysis.design import sweep
from jumper_description import load_description

DATA = Path(__file__).parent / 'data' / 'sweep_before_jit.json'
SNAP = ('jump_height_eq17_m', 'transition_time_s', 'vertical_ke_j')
EXACT = ('reset_min_margin_n', 'f2_stroke_mm')


def _array(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def test_evaluate_gives_the_numpy_marchs_figures():
    want = json.loads(DATA.read_text())
    out = sweep.evaluate(load_description(),
                         {k: _array(v) for k, v in want['values'].items()}, case='with')
    assert list(out['reason']) == want['reason']
    assert 10 <= sum(r == '' for r in want['reason']) < 20     # both kinds are in the set
    for c in SNAP + EXACT:
        w, g = _array(want[c]), out[c]
        assert np.array_equal(np.isnan(g), np.isnan(w)), c
        ok = ~np.isnan(w)
        if c in EXACT:
            assert np.array_equal(g[ok], w[ok]), c
        else:
            np.testing.assert_allclose(g[ok], w[ok], rtol=1e-12, atol=0.0, err_msg=c)


PROBE = r'''
import json, sys
from jumper_analysis.design import optimize, sweep
rc = {'optimize': optimize, 'sweep': sweep}[sys.argv[1]].main(sys.argv[2:])
print(json.dumps({'rc': rc, 'numba': 'numba' in sys.modules}))
'''


def _probe(*args):
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path), 'MPLBACKEND': 'Agg'}
    proc = subprocess.run([sys.executable, '-c', PROBE, *args], check=False, capture_output=True,
                          text=True, env=env, timeout=300)
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def test_a_refused_optimize_does_not_load_the_compiler(tmp_path):
    got, err = _probe('optimize', '--vary', 'alpha_deg=70:40', '--maximize',
                      'jump_height_eq17_m', '--out', str(tmp_path / 'o'))
    assert got == {'rc': 2, 'numba': False}
    assert err.startswith('optimize: error: ') and err.count('\n') == 1


def test_a_sweep_that_runs_loads_the_compiler(tmp_path):
    """Control: the probe sees numba once a batch runs."""
    got, _ = _probe('sweep', '--vary', 'alpha_deg=55', '--no-plot', '--out', str(tmp_path))
    assert got == {'rc': 0, 'numba': True}
