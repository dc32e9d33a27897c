"""Property-based tests of the design tools over random partial overlays (conftest's
``overlays``: values near the default, at and beyond each key's domain, everything a user
may type), each tool called in process as its command line is: ``report`` (the fast
default), the ``sweep`` batch (and the PRB and beam sweeps against each other),
``optimize`` (a small budget), and the sim node's start (its cycle engine, without ROS).

Each either exits 0 with finite figures (the report: every figure the paper's design
has; the sweep: every numeric column finite where the reason is empty, NaN where it is
not) or exits 2 with one line on stderr naming a key at fault (a key of the overlay, or
the key of a rule reading one); never another exception or exit status, never a numpy
warning (warnings are errors here). The deadline (30 s an example) catches hangs only.
Failing examples hypothesis found are kept as @example. ``JUMPER_PROPERTY_SCALE=20``
searches 20 times longer.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from jumper_analysis.design import optimize, report, sweep
from jumper_description.design.rules import RULES

SCALE = int(os.environ.get('JUMPER_PROPERTY_SCALE', '1'))


def bounded(n: int):
    """Settings of a property test: ``n`` examples (times the scale), 30 s an example."""
    return settings(max_examples=n * SCALE, deadline=30000,
                    suppress_health_check=[HealthCheck.too_slow])


def keys_at_fault(overlay) -> set:
    """The keys a refusal of ``overlay`` may name: its own, and the key of every rule that
    reads one of them (a rule between keys names one of its keys)."""
    own = {text.partition('=')[0] for text in overlay}
    return own | {r.key for r in RULES if own & set(r.reads)}


def call(main, argv) -> tuple:
    """(exit status, stdout, stderr) of a command line's main, every warning an error."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def assert_refusal(prog: str, err: str, overlay, flags=()) -> None:
    """One line, the tool's prefix, a key at fault (or one of ``flags``) named."""
    assert err.count('\n') == 1 and err.startswith(f'{prog}: error: '), err
    assert any(k in err for k in keys_at_fault(overlay) | set(flags)), (err, overlay)


def sets(overlay) -> list:
    return [a for text in overlay for a in ('--set', text)]


# -------------------------------------------------------------------------------- report
SKIP = {'paper', 'rel_diff', 'figures', 'notes', 'overrides', 'description', 'calibration'}
#: figures null by definition where their state does not exist: the compliant tape's
#: one-bent state on its rising branch (equilibria.OneTapeBentCheck, NaN if none)
OPTIONAL = {('one_tape_bent', 'compliant_theta_straight_deg'),
            ('one_tape_bent', 'compliant_moment_nmm')}


def figure_paths(obj, path=()):
    """(path, value) of every number of a report (what the paper's design computes)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k not in SKIP:
                yield from figure_paths(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            key = v.get('row', v.get('counting', i)) if isinstance(v, dict) else i
            yield from figure_paths(v, path + (key,))
    else:
        yield path, obj


@pytest.fixture(scope='module')
def paper_figures():
    """The report's figures of the paper's design: every accepted design has them all."""
    rc, out, err = call(report.main, ['--json', '--no-plots'])
    assert rc == 0, err
    rep = json.loads(out)
    return {p for p, v in figure_paths(rep)
            if isinstance(v, (int, float)) and not isinstance(v, bool)} - OPTIONAL


def check_report(overlay, paper_figures) -> None:
    rc, out, err = call(report.main, ['--json', '--no-plots'] + sets(overlay))
    if rc == 2:
        assert out == ''
        assert_refusal('report', err, overlay)
        return
    assert rc == 0 and err == '', (rc, err)
    rep = json.loads(out)
    got = dict(figure_paths(rep))
    missing = [p for p in paper_figures if not isinstance(got.get(p), (int, float))
               or isinstance(got.get(p), bool) or not math.isfinite(got[p])]
    assert not missing, (overlay, missing[:5])
    # the text table of the same (cached) report
    rc, text, err = call(report.main, ['--no-plots'] + sets(overlay))
    assert rc == 0 and err == '' and text, (rc, err)


def test_report_over_overlays(overlays, paper_figures):
    @bounded(6)
    @example(['environment.gravity_m_s2=0'])
    @example(['actuators.f2_springs_per_half=0'])
    @example(['leaf_spring.bending_stiffness_Nmm2=1e6'])
    # found: a RuntimeError traceback (the distributed-mass beam rows' 'no liftoff')
    @example(['material.density_kg_m3=9998.4375'])
    # found: the compliant one-bent state's figures null (there is none: OPTIONAL)
    @example(['leaf_spring.bending_stiffness_Nmm2=58750.0'])
    # found: numpy overflow warnings from the beam rows of an axially soft leaf
    @example(['material.youngs_modulus_GPa=0.001', 'actuators.cold_plateau_N=4.65'])
    @given(overlays())
    def run(overlay):
        check_report(overlay, paper_figures)
    run()


# --------------------------------------------------------------------------------- sweep
#: (short name, three values near the default: the sweep's own axis)
AXES = {'alpha_deg': '50,55,60', 'l1_mm': '12,17,22', 'l2_mm': '20,25,30',
        'ei_nmm2': '40000,47000,54000', 'mass_g': '60,70,80', 'start_deg': '3,5,7',
        'f2_per_half': '1,2'}


def check_sweep(overlay, axis: str, folder: Path) -> None:
    argv = ['--vary', f'{axis}={AXES[axis]}', '--no-plot', '--out', str(folder)]
    rc, _out, err = call(sweep.main, argv + sets(overlay))
    if rc == 2:
        assert_refusal('sweep', err, overlay)
        return
    assert rc == 0 and err == '', (rc, err)
    with (folder / 'sweep.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(AXES[axis].split(','))
    for row in rows:
        values = [float(row[c]) for c in sweep.NUMERIC]
        if row['reason']:
            assert all(math.isnan(v) for v in values), row
        else:
            assert all(math.isfinite(v) for v in values), (overlay, row)


def test_sweep_over_overlays(overlays, tmp_path):
    folder = tmp_path

    @bounded(20)
    @example(['environment.gravity_m_s2=0'], 'alpha_deg')
    @example(['actuators.f2_springs_per_half=0'], 'f2_per_half')
    # found: a parasitic mass met the reset margin's (designs x path) arrays as (designs,):
    # a broadcast ValueError traceback
    @example(['losses.parasitic_mass_top_corners_g=30.0'], 'alpha_deg')
    @example(['losses.actuator_spring_mass_g=1e-09'], 'l1_mm')
    @given(overlays(), st.sampled_from(sorted(AXES)))
    def run(overlay, axis):
        check_sweep(overlay, axis, folder)
    run()


def sweep_rows(overlay, axis: str, folder: Path, model: str):
    """The CSV rows of a sweep over ``axis`` (None where it refused, checked)."""
    argv = ['--vary', f'{axis}={AXES[axis]}', '--no-plot', '--out', str(folder)]
    if model == 'beam':
        argv += ['--model', 'beam', '--workers', '1']
    rc, _out, err = call(sweep.main, argv + sets(overlay))
    if rc == 2:
        assert_refusal('sweep', err, overlay)
        return None
    assert rc == 0 and err == '', (rc, err)
    with (folder / 'sweep.csv').open() as fh:
        return list(csv.DictReader(fh))


def test_both_models_refuse_the_same_designs_over_overlays(overlays, tmp_path):
    """One validation for every path: a design the PRB batch refuses before its snap (the
    domain, the rules, the derived checks), the beam sweep refuses with the same reason
    (where the PRB's snap runs, the beam's may fail on its own: an extensible leaf); the
    beam's figures are finite where its reason is empty, NaN where it is not."""
    root = tmp_path

    @bounded(4)
    @example(['leaf_spring.bending_stiffness_Nmm2=1e6'], 'ei_nmm2')
    # found: an axially soft leaf (EA = 9.9 N) overflowed the beam's snap: numpy
    # RuntimeWarnings on the terminal, then a Newton failure
    @example(['material.youngs_modulus_GPa=0.001', 'actuators.cold_plateau_N=4.65'],
             'alpha_deg')
    @given(overlays(), st.sampled_from(sorted(AXES)))
    def run(overlay, axis):
        prb = sweep_rows(overlay, axis, root / 'prb', 'prb')
        beam = sweep_rows(overlay, axis, root / 'beam', 'beam')
        assert (prb is None) == (beam is None)
        for p, b in zip(prb or [], beam or []):
            if p['reason'] and not p['reason'].startswith('no liftoff'):
                assert b['reason'] == p['reason'], (overlay, p, b)
            h = float(b['jump_height_eq17_m'])
            assert math.isfinite(h) if not b['reason'] else math.isnan(h), (overlay, b)
    run()


# ------------------------------------------------------------------------------ optimize
def check_optimize(overlay, folder: Path) -> None:
    argv = ['--vary', 'alpha_deg=50:60', '--maximize', 'jump_height_eq17_m',
            '--evaluations', '20', '--population', '10', '--quiet', '--out', str(folder)]
    rc, _out, err = call(optimize.main, argv + sets(overlay))
    if rc == 2:
        assert_refusal('optimize', err, overlay)
        return
    assert rc in (0, 1), (rc, err)
    # exit 1: no feasible design, one line naming the binding constraint
    assert err == '' if rc == 0 else (err.count('\n') == 1
                                       and 'binding constraint' in err), err
    with (folder / 'front.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    if rc == 0:
        for row in rows:
            assert math.isfinite(float(row['jump_height_eq17_m'])), (overlay, row)


def test_optimize_over_overlays(overlays, tmp_path):
    root = tmp_path
    runs = iter(range(10 ** 6))

    @bounded(4)
    @example(['environment.gravity_m_s2=0'])
    @example(['losses.parasitic_mass_bottom_tape_midspan_g=30.0'])     # the same ValueError
    @given(overlays())
    def run(overlay):
        check_optimize(overlay, root / str(next(runs)))
    run()


# ------------------------------------------------------------------- the sim node's start
def check_node_start(overlay) -> None:
    from jumper_analysis.design.feasibility import reason_of
    from jumper_description.design.description import DescriptionError, load_description
    from jumper_description.ros.params import ParameterError
    from jumper_sim_node.node.sim_node import PARAMS, start_model
    try:
        desc = load_description(overrides=overlay)
    except DescriptionError:
        return                       # the node's description_file: test_description_...
    params = {p.name: p.default for p in PARAMS}
    why = reason_of(desc, params['case'])
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        try:
            start_model(desc, params)
        except ParameterError as exc:
            assert '\n' not in str(exc) and why, (overlay, str(exc), why)
            assert any(k in str(exc) for k in keys_at_fault(overlay)), (overlay, str(exc))
            return
    assert why == '', (overlay, why)


def test_the_sim_node_starts_what_the_batch_runs_over_overlays(overlays):
    """The sim node's start (its cycle engine, in S1, the default case; no ROS) and the
    design batch's checks agree: the node refuses, one line, exactly the designs the
    batch cannot run before its snap, naming the keys where the design differs from the
    paper's."""
    @bounded(30)
    @example(['leaf_spring.bending_stiffness_Nmm2=1e6'])
    @example(['leaf_spring.bending_stiffness_Nmm2=6000'])
    @example(['corner.alpha_deg=82.5'])     # no bare S2; the cold actuators made one
    @given(overlays())
    def run(overlay):
        check_node_start(overlay)
    run()
