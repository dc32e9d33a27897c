"""The parallel executor path of the sweep: serial, local processes and a Dask LocalCluster
give the same design results; failures and bad options are one line."""
from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import subprocess
import sys

import numpy as np
import pytest
from distributed import LocalCluster

from jumper_analysis.design import parallel
from jumper_analysis.design.beam_sweep import (
    beam_point,
    design_points,
    run_beam_sweep,
    sweep_point,
)
from jumper_analysis.design.sweep import COLUMNS, KEYS
from jumper_description.design.description import load_description

#: two designs either side of the default alpha = 55 deg (the default's beam row is known)
AXES = [('alpha_deg', np.array([52.0, 58.0]))]


def _square(x):
    return x * x


def _fail(x):
    raise ZeroDivisionError(f'bad {x}')


def test_run_points_keeps_order_and_reports_progress():
    seen = []
    with parallel.executor(1) as ex:
        assert isinstance(ex, parallel.InlineExecutor)
        out = parallel.run_points(ex, _square, [(3,), (1,), (2,)],
                                  lambda d, n: seen.append((d, n)))
    assert out == [9, 1, 4]
    assert seen == [(1, 3), (2, 3), (3, 3)]


def test_a_failing_point_raises_not_hides():
    with parallel.executor(1) as ex, pytest.raises(ZeroDivisionError, match='bad 7'):
        parallel.run_points(ex, _fail, [(7,)])


def test_workers_must_be_positive():
    with pytest.raises(ValueError, match='workers must be >= 1'), parallel.executor(0):
        pass


def test_unreachable_scheduler_is_one_line():
    with pytest.raises(parallel.ParallelError, match='cannot reach the Dask scheduler'), \
            parallel.executor(scheduler='tcp://127.0.0.1:1'):
        pass


def test_a_closed_port_is_refused_at_once_and_a_listening_one_is_left_to_dask():
    """Dask retried a refused connection for 10 s before its one line."""
    import socket
    with socket.socket() as server:
        server.bind(('127.0.0.1', 0))
        server.listen()
        port = server.getsockname()[1]
        assert parallel.refused_now(f'tcp://127.0.0.1:{port}') == ''
    assert parallel.refused_now(f'tcp://127.0.0.1:{port}') == 'connection refused'
    assert parallel.refused_now('inproc://x') == parallel.refused_now('tcp://h:x') == ''


def test_default_design_point_is_the_beam_row():
    """The worker function rebuilds the named design: at the default alpha it gives the
    report's simplified-FEA 'with' row (7.374 ms, 0.134 J; docs/models.md) to 0.1 %."""
    r = beam_point(None, ('corner.alpha_deg=55.0',), 'with', 0.0)
    assert r['reason'] == ''
    assert r['transition_time_s'] == pytest.approx(7.374e-3, rel=1e-3)
    assert r['vertical_ke_j'] == pytest.approx(0.134, rel=2e-3)


def test_a_bad_design_is_a_reason_not_a_crash():
    r = beam_point(None, ('corner.alpha_deg=95.0',), 'with', 0.0)
    assert r['reason'].startswith('corner.alpha_deg: must be < 90')
    assert math.isnan(r['vertical_ke_j'])


@pytest.fixture(scope='module')
def serial():
    return run_beam_sweep(None, [], AXES, KEYS, COLUMNS, case='with', workers=1)


def _same(a, b):
    for k in ('jump_height_eq17_m', 'transition_time_s', 'vertical_ke_j'):
        assert np.array_equal(a[k], b[k]), k
    assert list(a['reason']) == list(b['reason'])


def test_local_processes_equal_serial(serial):
    assert np.all(np.isfinite(serial['vertical_ke_j']))
    _same(serial, run_beam_sweep(None, [], AXES, KEYS, COLUMNS, case='with', workers=2))


def test_a_spawned_process_computes_the_same_bits(serial):
    """The sweep's task in a spawned process (where the local pool's workers run it)
    against the serial sweep: bit-identical."""
    desc = load_description()
    _, points = design_points(AXES, KEYS)
    with cf.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn')) as pool:
        out = [pool.submit(sweep_point, desc, p, 'with', 0.0).result() for p in points]
    for k in ('jump_height_eq17_m', 'transition_time_s', 'vertical_ke_j'):
        assert np.array_equal(serial[k], [r[k] for r in out]), k


def test_dask_local_cluster_equals_serial(serial):
    """A LocalCluster with 2 workers through --scheduler's code path: bit-identical."""
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        out = run_beam_sweep(None, [], AXES, KEYS, COLUMNS, case='with',
                             scheduler=cluster.scheduler_address)
    _same(serial, out)


@pytest.mark.parametrize('args, reason', [
    (['--workers', '0'], '--workers must be >= 1'),
    (['--scheduler', 'tcp://127.0.0.1:1'], 'cannot reach the Dask scheduler'),
])
def test_cli_refusals(tmp_path, args, reason):
    p = subprocess.run([sys.executable, '-m', 'jumper_analysis.design.sweep', '--model', 'beam',
                        '--vary', 'alpha_deg=55', '--out', str(tmp_path), *args],
                       check=False, capture_output=True, text=True, timeout=120,
                       env={**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)})
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith('sweep:')]
    assert len(lines) == 1 and reason in lines[0], p.stderr
