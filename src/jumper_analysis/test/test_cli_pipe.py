"""Every command line into a closed pipe (``report | head -3``): no BrokenPipeError
traceback, exit 0, nothing on stderr. The reader is gone before the command writes."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
BAG = next((REPO / 'bags' / 'reference').glob('*'), None)


def _into_closed_pipe(module: str, *args, cwd=None) -> tuple:
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path), 'MPLBACKEND': 'Agg'}
    proc = subprocess.Popen([sys.executable, '-m', module, *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=cwd)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    return proc.wait(timeout=300), err


@pytest.mark.parametrize('module,args', [
    ('jumper_analysis.design.report', ['--no-plots']),
    ('jumper_analysis.design.sweep', ['--vary', 'alpha_deg=50,55', '--no-plot', '--out',
                                      '{tmp}']),
    ('jumper_analysis.bags.info', ['{bag}']),
    ('jumper_analysis.bags.analyze', ['{bag}', '--json']),
], ids=['report', 'sweep', 'bag_info', 'analyze_bag'])
def test_a_closed_pipe_ends_quietly(tmp_path, module, args):
    if '{bag}' in args and BAG is None:
        pytest.fail('bags/reference holds no bag (the reference bag is part of the repo)')
    args = [str(tmp_path) if a == '{tmp}' else str(BAG) if a == '{bag}' else a for a in args]
    rc, err = _into_closed_pipe(module, *args, cwd=tmp_path)
    assert (rc, err) == (0, '')
