"""The measured failures of issue 24 in the design tools, each pinned (report, sweep with
either model, optimize): one validation for every path, Eq. 17 with the description's
gravity in both models, sizes and ``--out`` checked before any work, no progress bar into a
file, every refusal one line naming the flag or key, no numpy warning on a terminal."""
from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys

import numpy as np
import pytest

from jumper_analysis.design import report, sweep
from jumper_description.design.description import load_description


def _one_line(capsys, prog: str) -> str:
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith(f'{prog}: error: '), err
    assert 'Traceback' not in err and 'Warning' not in err, err
    return err


# ------------------------------------------------------------------------------- report
@pytest.mark.parametrize('setting,key', [
    # ZeroDivisionError traceback, exit 1 (energy_bound.height, calibration.jump_height)
    ('environment.gravity_m_s2=0', 'environment.gravity_m_s2'),
    # numpy divide-by-zero warning, then a TypeError traceback from the text formatter
    ('actuators.f2_springs_per_half=0', 'actuators.f2_springs_per_half'),
])
@pytest.mark.parametrize('json_flag', [[], ['--json']])
def test_report_refuses_designs_it_cannot_compute(capsys, tmp_path, setting, key, json_flag):
    rc = report.main(['--set', setting, '--no-plots', '--out', str(tmp_path)] + json_flag)
    assert rc == 2
    assert key in _one_line(capsys, 'report')


@pytest.fixture(scope='module')
def beam_rows_by_gravity():
    from jumper_analysis.design import beam_report
    out = {}
    for g in (9.81, 19.62):
        d = load_description(overrides=[f'environment.gravity_m_s2={g}'])
        out[g] = {(r['name'], r['case']): r for r in beam_report.rows(d)}
    return out


def test_beam_rows_take_eq17s_gravity_from_the_description(beam_rows_by_gravity):
    """Eq. 17, s = KE / (M g): with g doubled the snap (gravity 0 in its dynamics, as the
    analytic row's) is the same and both heights halve. They stayed at 0.2993 / 0.2309 m
    while the analytic rows halved."""
    a, b = beam_rows_by_gravity[9.81], beam_rows_by_gravity[19.62]
    assert set(a) == set(b) and len(a) == 4
    for k in a:
        assert b[k]['vertical_ke_j'] == pytest.approx(a[k]['vertical_ke_j'], rel=1e-12)
        assert b[k]['jump_height_eq17_m'] == pytest.approx(0.5 * a[k]['jump_height_eq17_m'],
                                                           rel=1e-12)
        assert b[k]['jump_height_com_m'] == pytest.approx(0.5 * a[k]['jump_height_com_m'],
                                                          rel=1e-12)


# -------------------------------------------------------------------------------- sweep
def test_sweep_draws_no_progress_bar_into_a_file(capsys, tmp_path):
    """stderr is captured here (not a terminal): it holds the errors only."""
    assert sweep.main(['--vary', 'alpha_deg=50,55', '--no-plot', '--out', str(tmp_path)]) == 0
    assert capsys.readouterr().err == ''


@pytest.mark.parametrize('vary,needle', [
    # bypassed the rule snap.start_angle_deg > 0 and reported a 0.027 m "jump"
    ('start_deg=0', 'snap.start_angle_deg: must be > 0'),
    ('start_deg=-3,5', 'snap.start_angle_deg: must be > 0'),
    # half a spring
    ('f2_per_half=0.5', 'actuators.f2_springs_per_half: must be an integer'),
    ('f2_per_half=0', 'actuators.f2_springs_per_half: must be >= 1'),
    ('mass_g=1.0e-300,70', 'mass.total_g: must be >= 0.1'),
    ('ei_nmm2=1e+300', 'leaf_spring.bending_stiffness_Nmm2: must be <= 1e+09'),
    ('alpha_deg=90', 'corner.alpha_deg: must be < 90'),
])
@pytest.mark.parametrize('model', ['prb', 'beam'])
def test_sweep_values_outside_a_keys_domain_are_refused(capsys, tmp_path, vary, needle,
                                                        model):
    """The description's own domain, for either model, with the same words."""
    rc = sweep.main(['--vary', vary, '--model', model, '--workers', '1', '--no-plot',
                     '--out', str(tmp_path)] if model == 'beam' else
                    ['--vary', vary, '--no-plot', '--out', str(tmp_path)])
    assert rc == 2
    err = _one_line(capsys, 'sweep')
    assert f'--vary {vary.split("=")[0]}' in err and needle in err, err
    assert not (tmp_path / 'sweep.csv').exists()


@pytest.mark.parametrize('flag', [['--scheduler', 'tcp://127.0.0.1:1'], ['--workers', '2']])
def test_sweep_refuses_executor_flags_the_prb_sweep_ignores(capsys, tmp_path, flag):
    rc = sweep.main(['--vary', 'alpha_deg=50', '--out', str(tmp_path)] + flag)
    assert rc == 2
    assert flag[0] in _one_line(capsys, 'sweep')


def test_sweep_checks_out_before_computing(capsys, tmp_path, monkeypatch):
    """An --out that cannot be written was found 15 s into 100,000 designs."""
    def computed(*_a, **_k):
        raise AssertionError('the sweep computed before checking --out')
    monkeypatch.setattr(sweep, 'evaluate', computed)
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    rc = sweep.main(['--vary', 'alpha_deg=50:60:11', '--out', str(blocker / 'sub')])
    assert rc == 2
    assert '--out' in _one_line(capsys, 'sweep')


def _limited(cmd, gib: float):
    """``cmd`` in a child whose address space is limited to ``gib`` GiB (a sweep that would
    fill the machine fails there, not here)."""
    def limit():
        n = int(gib * 2 ** 30)
        resource.setrlimit(resource.RLIMIT_AS, (n, n))
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path), 'OPENBLAS_NUM_THREADS': '1',
           'OMP_NUM_THREADS': '1', 'MPLBACKEND': 'Agg'}
    return subprocess.run(cmd, check=False, capture_output=True, text=True, env=env,
                          preexec_fn=limit,
                          timeout=120)


@pytest.mark.parametrize('vary', [['alpha_deg=45:65:100000000'],
                                  ['alpha_deg=45:65:20000', 'l2_mm=10:40:20000']])
def test_sweep_estimates_its_memory_and_refuses_with_the_figure(tmp_path, vary):
    """100,000,000 designs grew to 7.1 GB and ended in a MemoryError traceback."""
    args = [a for v in vary for a in ('--vary', v)]
    proc = _limited([sys.executable, '-m', 'jumper_analysis.design.sweep', *args,
                     '--out', str(tmp_path)], 1.5)
    assert proc.returncode == 2, proc.stderr[-2000:]
    err = proc.stderr
    assert err.count('\n') == 1 and 'Traceback' not in err, err
    assert 'designs' in err and 'GB' in err and '--vary' in err, err


def test_memory_estimate_bounds_the_peak():
    """The estimate check_size refuses by is above what a batch really takes (tracemalloc
    sees numpy's allocations): 10,000 random designs, a fifth of them runnable."""
    import tracemalloc
    desc = load_description()
    rng = np.random.default_rng(1)
    n = 10000
    values = {'alpha_deg': rng.uniform(20, 88, n), 'l2_mm': rng.uniform(1, 60, n),
              'ei_nmm2': rng.uniform(1e3, 2e5, n), 'start_deg': rng.uniform(1, 10, n)}
    sweep.evaluate(desc, {'alpha_deg': np.array([55.0])})      # imports, caches: not counted
    tracemalloc.start()
    try:
        out = sweep.evaluate(desc, values)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert 0.1 < np.mean(out['reason'] == '') < 0.5
    assert peak < sweep.estimate_bytes(n), (peak, sweep.estimate_bytes(n))


@pytest.fixture(scope='module')
def both_models():
    """The PRB batch and the beam sweep over EIs of which 1e6 N mm^2 has no S2 (a 7.41 m
    beam jump before), and 47,000 (the paper's) runs."""
    from jumper_analysis.design.beam_sweep import run_beam_sweep
    desc = load_description()
    axes = [sweep.parse_vary('ei_nmm2=47000,1e6')]
    prb = sweep.run_sweep(desc, axes, case='with')
    beam = run_beam_sweep(None, [], axes, sweep.KEYS, sweep.COLUMNS, case='with', workers=1)
    return prb, beam


def test_one_model_refuses_what_the_other_refuses_with_the_same_reason(both_models):
    prb, beam = both_models
    assert prb['reason'][0] == beam['reason'][0] == ''
    assert prb['reason'][1] and prb['reason'][1] == beam['reason'][1], \
        (prb['reason'][1], beam['reason'][1])
    # the stable state of EI = 1e6 N mm^2 lies on the post-buckled branch: no S1 (the
    # report's root search called it S1 and said 'no S2' before)
    assert prb['reason'][1].startswith('no S1'), prb['reason'][1]
    for out in (prb, beam):
        assert math.isfinite(out['jump_height_eq17_m'][0])
        assert math.isnan(out['jump_height_eq17_m'][1])


def test_report_refuses_with_the_batchs_reason(both_models, capsys, tmp_path):
    prb, _ = both_models
    rc = report.main(['--set', 'leaf_spring.bending_stiffness_Nmm2=1e6', '--no-plots',
                      '--out', str(tmp_path)])
    assert rc == 2
    assert prb['reason'][1] in _one_line(capsys, 'report')


def test_beam_sweep_heights_use_the_descriptions_gravity():
    from jumper_analysis.design.beam_sweep import beam_point
    a = beam_point(None, (), 'with', 0.0)
    b = beam_point(None, ('environment.gravity_m_s2=19.62',), 'with', 0.0)
    assert a['reason'] == b['reason'] == ''
    assert b['vertical_ke_j'] == pytest.approx(a['vertical_ke_j'], rel=1e-12)
    assert b['jump_height_eq17_m'] == pytest.approx(0.5 * a['jump_height_eq17_m'], rel=1e-12)


def test_every_nan_of_the_batch_has_its_reason():
    """A design the batch cannot run has NaN heights AND a reason (they were empty)."""
    desc = load_description()
    out = sweep.evaluate(desc, {'alpha_deg': np.array([20.0, 55.0, 80.0, 86.0]),
                                'l1_mm': np.array([17.0, 17.0, 59.0, 17.0])})
    bad = ~np.isfinite(out['jump_height_eq17_m'])
    assert bad.any() and all(out['reason'][bad]), out['reason']
    assert not any(out['reason'][~bad])


# ----------------------------------------------------------------------------- optimize
def test_optimize_checks_out_before_searching(capsys, tmp_path, monkeypatch):
    from jumper_analysis.design import optimize, optimize_run

    def searched(*_a, **_k):
        raise AssertionError('optimize searched before checking --out')
    monkeypatch.setattr(optimize_run, 'run', searched)
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    rc = optimize.main(['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m',
                        '--evaluations', '100', '--out', str(blocker / 'sub')])
    assert rc == 2
    assert '--out' in _one_line(capsys, 'optimize')


def test_optimize_estimates_its_memory_and_refuses_with_the_figure(tmp_path):
    proc = _limited([sys.executable, '-m', 'jumper_analysis.design.optimize',
                     '--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m',
                     '--evaluations', '10000000000', '--population', '1000',
                     '--out', str(tmp_path)], 1.5)
    assert proc.returncode == 2, proc.stderr[-2000:]
    err = proc.stderr
    assert err.count('\n') == 1 and 'GB' in err and '--evaluations' in err, err
    assert not any(tmp_path.iterdir())


# ------------------------------------------------------------------ the fast report
def test_report_json_is_the_same_bytes_twice(capsys, tmp_path):
    """Computed here, computed afresh in another process (no in-process cache of any
    kind), stored in the user cache and read back: the same bytes each time."""
    argv = ['--json', '--no-plots', '--out', str(tmp_path)]
    assert report.main(argv + ['--no-cache']) == 0
    first = capsys.readouterr().out
    proc = subprocess.run([sys.executable, '-m', 'jumper_analysis.design.report', *argv,
                           '--no-cache'], check=False, capture_output=True, text=True,
                          timeout=300,
                          env={**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)})
    assert proc.returncode == 0 and proc.stderr == '', proc.stderr[-2000:]
    assert proc.stdout == first
    for _ in ('stored', 'read back'):
        assert report.main(argv) == 0
        assert capsys.readouterr().out == first
    rep = json.loads(first)
    assert rep['rows'] and rep['paper_design']


def test_default_report_skips_the_slow_parts_and_says_how_to_get_them(capsys, tmp_path,
                                                                       monkeypatch):
    """The loss calibrations (8 of them, 8 s) and the cycle engine's paper-mode snaps to
    their landing (the twin rows' main flights, the beam's twin row: 27 s) are opt-in."""
    from jumper_analysis.design import calibration, paper_snap

    def slow(*_a, **_k):
        raise AssertionError('the default report ran a slow part')
    monkeypatch.setattr(calibration, 'calibrate_all', slow)
    monkeypatch.setattr(paper_snap, 'main_flight', slow)
    assert report.main(['--json', '--no-plots', '--out', str(tmp_path)]) == 0
    rep = json.loads(capsys.readouterr().out)
    notes = ' '.join(rep['notes'])
    assert '--losses' in notes and '--cycle' in notes, notes
    assert rep['calibration'] == []
