"""describe, report and sweep refuse a bad command line (--set, --description, options) with
one line and exit 2 BEFORE the numeric stack is imported: each CLI runs in a fresh
interpreter, which then reports the heavy modules it had loaded. No timing is asserted here;
bench/bench_cli_refusal.py prints the wall times."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

#: top-level packages a refusal must not load, and jumper_analysis modules beyond the CLI's own
HEAVY = ('scipy', 'matplotlib', 'rclpy', 'jumper_sim_node', 'jumper_actuation')
#: jumper_analysis modules every design tool's parser needs (argparse only)
LIGHT = ('jumper_analysis.design.options',)

PROBE = rf'''
import importlib, json, sys
module, call, args = sys.argv[1], sys.argv[2] == 'main', sys.argv[3:]
mod = importlib.import_module(module)
rc = mod.main(args) if call else None
heavy = sorted({{m.split('.')[0] for m in sys.modules if m.split('.')[0] in {HEAVY!r}}}
               | {{m for m in sys.modules if m.startswith('jumper_analysis.') and m != module
                  and not module.startswith(m + '.')            # the CLI's own subpackage
                  and m not in {LIGHT!r}}})
print(json.dumps({{'rc': rc, 'heavy': heavy}}))
'''

BOMB = ('corner:\n  foot_length_L2_mm: &a0 [1, 1]\n'
        + ''.join(f'  x{i}: &a{i} [*a{i - 1}, *a{i - 1}]\n' for i in range(1, 30))
        + '  alpha_deg: *a29\n')


def _probe(module: str, args, call: bool = True):
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path), 'MPLBACKEND': 'Agg'}
    proc = subprocess.run([sys.executable, '-c', PROBE, module, 'main' if call else '-',
                           *args], check=False, capture_output=True, text=True, env=env,
                          timeout=300)
    assert 'Traceback' not in proc.stderr, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    return result['rc'], result['heavy'], proc.stderr


REPORT, SWEEP = 'jumper_analysis.design.report', 'jumper_analysis.design.sweep'
REFUSALS = [
    ('describe', 'jumper_description.cli', ['--set', 'corner.alpha_deg=foo'],
     'corner.alpha_deg: must be a number'),
    ('report', REPORT, ['--set', 'corner.alpha_deg=foo'],
     'corner.alpha_deg: must be a number'),
    ('report', REPORT, ['--set', 'corner.nope=1'], 'corner.nope: unknown key'),
    ('report', REPORT, ['--set', 'snap.start_angle_deg=40'],
     'snap.start_angle_deg: must be below the straight-leaf angle'),
    ('report', REPORT, ['--set', 'corner.alpha_deg=[&a 1, *a]'], 'aliases'),
    ('report', REPORT, ['--description', '{bomb}'], 'aliases'),
    ('report', REPORT, ['--sample-rate', '-5'],
     '--sample-rate must be a positive number'),
    ('sweep', SWEEP, ['--vary', 'alpha_deg=50', '--set', 'corner.alpha_deg=95'],
     'corner.alpha_deg: must be < 90'),
    ('sweep', SWEEP, ['--vary', 'alpha_deg=50', '--set', 'x.y=1'],
     'x: unknown key'),
    ('sweep', SWEEP, ['--vary', 'nope=1:2:3'], 'not a sweepable key'),
    ('sweep', SWEEP, ['--vary', 'alpha_deg=50', '--description', '{bomb}'],
     'aliases'),
]


@pytest.mark.parametrize('prog,module,args,reason', REFUSALS,
                         ids=[f'{r[0]}-{i}' for i, r in enumerate(REFUSALS)])
def test_refusal_is_one_line_exit_2_without_the_numeric_stack(tmp_path, prog, module, args,
                                                              reason):
    bomb = tmp_path / 'bomb.yaml'
    bomb.write_text(BOMB)
    args = [str(bomb) if a == '{bomb}' else a for a in args]
    if prog != 'describe':
        args += ['--out', str(tmp_path)]      # nothing is written: a refusal comes first
    rc, heavy, err = _probe(module, args)
    assert rc == 2
    assert err.count('\n') == 1 and err.startswith(f'{prog}: error: ') and reason in err
    assert heavy == []


def test_the_probe_sees_the_numeric_stack():
    """Control: the same probe reports scipy and the simulator once they are imported."""
    _, heavy, _ = _probe('jumper_analysis.design.equilibria', [], call=False)
    assert 'scipy' in heavy and 'jumper_sim_node' in heavy


def test_a_valid_sweep_does_load_the_simulator(tmp_path):
    """Control: a valid request gets past validation and imports the simulator."""
    rc, heavy, _ = _probe(SWEEP,
                          ['--vary', 'alpha_deg=55', '--no-plot', '--out', str(tmp_path)])
    assert rc == 0 and (tmp_path / 'sweep.csv').is_file()
    assert 'jumper_sim_node' in heavy and 'jumper_analysis.design.reset' in heavy
