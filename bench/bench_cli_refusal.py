#!/usr/bin/env python3
"""How fast describe, report and sweep refuse a bad command line (goal: <= 1 s each), and the
memory of refusing an alias bomb. Runs the installed executables (make build) when they exist,
else ``python -m``. Prints, over 5 runs: best and median wall time, the least CPU time
(user + sys, about the wall time on an idle machine whatever the load) and the peak RSS.
For scale: a bare interpreter, and importing the numeric stack, which every refusal paid on
top before the CLIs validated first (3-13 s on a busy machine).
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
RUNS = 5
GOAL_S = 1.0
BOMB = ('corner:\n  foot_length_L2_mm: &a0 [1, 1]\n'
        + ''.join(f'  x{i}: &a{i} [*a{i - 1}, *a{i - 1}]\n' for i in range(1, 30))
        + '  alpha_deg: *a29\n')


def command(pkg: str, exe: str, module: str) -> list[str]:
    installed = REPO / 'install' / pkg / 'lib' / pkg / exe
    return [str(installed)] if installed.is_file() else [sys.executable, '-m', module]


def run_once(argv: list[str], env) -> tuple[float, int, float, float]:
    """(wall s, exit code, peak RSS MiB, CPU s) of one run."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    return wall, proc.returncode, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def measure(label: str, argv: list[str], env, expect_rc: int | None = 2):
    runs = [run_once(argv, env) for _ in range(RUNS)]
    walls = [r[0] for r in runs]
    codes = {r[1] for r in runs}
    rss = max(r[2] for r in runs)
    cpu = min(r[3] for r in runs)
    flag = '' if expect_rc is None or codes == {expect_rc} else f'  UNEXPECTED exit {codes}'
    goal = '' if expect_rc is None else ('  (goal <= 1 s: met)' if min(walls) <= GOAL_S
                                         else '  (goal <= 1 s: MISSED)')
    print(f'{label:<42} best {min(walls):6.3f} s  median {statistics.median(walls):6.3f} s  '
          f'CPU {cpu:5.3f} s  RSS {rss:5.1f} MiB  exit {sorted(codes)}{goal}{flag}')


def main():
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(SRC + [os.environ.get('PYTHONPATH',
                                                                            '')]),
           'MPLBACKEND': 'Agg'}
    describe = command('jumper_description', 'describe', 'jumper_description.cli')
    report = command('jumper_analysis', 'report', 'jumper_analysis.design.report')
    sweep = command('jumper_analysis', 'sweep', 'jumper_analysis.design.sweep')
    how = 'installed executables' if len(describe) == 1 else 'python -m (not built)'
    print(f'{RUNS} runs each, {how}; load average {os.getloadavg()[0]:.1f} on '
          f'{os.cpu_count()} CPUs')
    with tempfile.TemporaryDirectory() as tmp:
        bomb = Path(tmp) / 'bomb.yaml'
        bomb.write_text(BOMB)
        out = ['--out', tmp]
        measure('python -c pass (interpreter start)', [sys.executable, '-c', 'pass'], env,
                None)
        measure('import the numeric stack (old extra cost)',
                [sys.executable, '-c', 'import jumper_analysis.design.report, '
                 'jumper_analysis.design.reset, jumper_analysis.design.equilibria, '
                 'jumper_sim_node.models.prb.snap'], env, None)
        measure('describe --set corner.alpha_deg=foo', describe + ['--set',
                                                                   'corner.alpha_deg=foo'], env)
        measure('describe BOMB.yaml (alias bomb)', describe + [str(bomb)], env)
        measure('report --set corner.alpha_deg=foo', report + ['--set', 'corner.alpha_deg=foo']
                + out, env)
        measure('report --set corner.nope=1', report + ['--set', 'corner.nope=1'] + out, env)
        measure('report --description BOMB.yaml', report + ['--description', str(bomb)] + out,
                env)
        measure('sweep --vary alpha_deg=50 --set ...=95', sweep + [
            '--vary', 'alpha_deg=50', '--set', 'corner.alpha_deg=95'] + out, env)


if __name__ == '__main__':
    main()
