"""(issue 25) The loop closed: the installed ``optimize`` finds a front, and its best design's
YAML, as it is, runs in the live graph (sim_node with the PRB, the three drivers, the
sequencer, the analysis node). /jumper/jump must equal front.json's figures for that design:

* the ``twin_*`` figures to 1e-9 relative: the same code computes both (the simulator
  node's cycle engine in paper mode, read by the analysis node's function; optimize runs it
  offline as ``optimize_confirm.twin_point``);
* the batch's own row (``jump_height_eq17_m`` ...) to 1e-8 relative, because optimize runs
  here with the graph's gravity in the dynamics (``--gravity 9.81``; the default 0 is the
  paper's Eq. 4 and differs by ~3 %): the same equations, two integrators (the batch's
  fixed-step RK4 at 0.1 ms with its liftoff located in the step, the engine's adaptive
  DOP853 with its event location), measured to agree to <= 1.4e-9 on the paper's design
  and a front design in both cases (docs/optimize.md).

The graph runs in paper mode (``start:=paper``): the sweep's row is the paper-mode snap,
released at rest at the start angle, and for the PRB its first liftoff is the jump's
flight (docs/models.md, "The jump").
"""
from __future__ import annotations

import json
import subprocess

import graph as G
import pytest

from conftest import executable

pytestmark = pytest.mark.integration

TWIN_KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
             'peak_contact_force_n')
BATCH_KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m')
TWIN_REL = 1e-9
BATCH_REL = 1e-8


def test_the_best_design_through_the_live_graph(graph, probe, tmp_path):
    out = tmp_path / 'optimize'
    cmd = [str(executable('jumper_analysis', 'optimize')),
           '--vary', 'alpha_deg=45:65', '--vary', 'l2_mm=15:35', '--vary', 'l1_mm=10:25',
           '--maximize', 'jump_height_eq17_m', '--maximize', 'reset_min_margin_n',
           '--constraint', 'reset_min_margin_n>=1', '--constraint', 'f2_stroke_mm<=110',
           '--gravity', '9.81', '--evaluations', '1000', '--seed', '1', '--out', str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                          stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    assert proc.stderr == ''              # stderr is not a terminal: no progress bar
    doc = json.loads((out / 'front.json').read_text())
    best = doc['rows'][0]
    assert best['design'] == '00' and best['rank'] == 1 and best['twin_reason'] == ''
    yaml = out / 'designs' / '00.yaml'
    describe = subprocess.run([str(executable('jumper_description', 'describe')), str(yaml)],
                              capture_output=True, text=True, timeout=60)
    assert describe.returncode == 0, describe.stderr

    seen = G.watch(probe)
    G.start_jumper(graph, yaml, start='paper', case='with', model='prb')
    G.wait_state(probe, seen, 'READY_S1', 30.0, graph)
    answer = probe.trigger('/jumper/snap')
    assert answer.success, answer.message
    probe.wait_for(lambda: seen['jump'], 60.0, '/jumper/jump')      # at the landing
    jump = seen['jump'][-1]
    assert jump['model'] == 'prb' and jump['case'] == 'with'
    probe.wait_for(lambda: seen['info'], 30.0, '/jumper/sim/info')  # latched: may come last
    assert str(yaml) in seen['info'][-1]['description']
    for key in TWIN_KEYS:
        assert jump[key] == pytest.approx(best[f'twin_{key}'], rel=TWIN_REL), key
    for key in BATCH_KEYS:
        assert jump[key] == pytest.approx(best[key], rel=BATCH_REL), key
    assert jump['snap_samples_received'] == jump['snap_samples_expected']
