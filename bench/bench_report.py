#!/usr/bin/env python3
"""How long ``report`` takes by default (goal: <= 3 s on the 2-core machine), and with
``--json``: computed afresh (``--no-cache``, what a new design costs) and read from the user
cache (the same description, options and code again). Runs the installed executable (make
build) when it exists, else ``python -m``, with a cache directory of its own. Prints, over
3 runs: best and median wall time and the least CPU time (user + sys: about the wall time
on an idle machine whatever the load).
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = [str(REPO / 'src' / p) for p in ('jumper_description', 'jumper_actuation',
                                       'jumper_sim_node', 'jumper_analysis')]
RUNS = 3
GOAL_S = 3.0


def command() -> list[str]:
    installed = REPO / 'install' / 'jumper_analysis' / 'lib' / 'jumper_analysis' / 'report'
    return ([str(installed)] if installed.is_file()
            else [sys.executable, '-m', 'jumper_analysis.design.report'])


def run_once(argv: list[str], env) -> tuple[float, int, float]:
    """(wall s, exit code, CPU s) of one run."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    return (time.perf_counter() - t0, os.waitstatus_to_exitcode(status),
            usage.ru_utime + usage.ru_stime)


def measure(label: str, argv: list[str], env) -> None:
    runs = [run_once(argv, env) for _ in range(RUNS)]
    walls = [r[0] for r in runs]
    codes = sorted({r[1] for r in runs})
    goal = '(goal <= 3 s: met)' if min(walls) <= GOAL_S else '(goal <= 3 s: MISSED)'
    print(f'{label:<36} best {min(walls):6.2f} s  median {statistics.median(walls):6.2f} s  '
          f'CPU {min(r[2] for r in runs):6.2f} s  exit {codes}  {goal}')


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, 'XDG_CACHE_HOME': str(Path(tmp) / 'cache'), 'MPLBACKEND': 'Agg',
               'PYTHONPATH': os.pathsep.join(SRC + [os.environ.get('PYTHONPATH', '')])}
        base = command() + ['--out', str(Path(tmp) / 'out')]
        print(f'report: {" ".join(command())} (best of {RUNS}; figures written)')
        measure('report (default), computed', base + ['--no-cache'], env)
        measure('report --json, computed', base + ['--json', '--no-cache'], env)
        run_once(base, env)                                         # fills the cache
        measure('report (default), cached', base, env)
        measure('report --json, cached', base + ['--json'], env)


if __name__ == '__main__':
    main()
