"""The main job end to end: ``scripts/demo.py`` (what ``make demo`` runs) on its short
design (tests/graph.py FAST_CYCLE: a full cycle in a few simulated seconds), into a temp
output folder and a temp bag folder; its printed table, files, recording and shutdown."""
from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys

import pytest

from conftest import REPO

# the design tools' figure check, one for every test that looks at a PNG it made
sys.path.insert(0, str(REPO / 'src' / 'jumper_analysis' / 'test'))
from figure_check import assert_figure

pytestmark = pytest.mark.integration

KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
        'peak_contact_force_n')

#: Wall-clock limit of the whole demo: one full cycle at realtime_factor 0 plus the
#: report's twin row; ~1 min on an idle 2-core machine, generous for a busy one.
DEMO_LIMIT_S = 480.0


@pytest.fixture(scope='module')
def demo(ros_env, tmp_path_factory):
    """Run the demo once, as `make demo` without an exported ROS_DOMAIN_ID; (stdout, run
    folder, bags folder). The test session holds its own domain id (ros_env), so the demo
    must pick another one (the lock-file allocator: no two live processes share an id)
    and say so."""
    base = tmp_path_factory.mktemp('demo')
    out, bags = base / 'out', base / 'bags'
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    proc = subprocess.run([sys.executable, str(REPO / 'scripts' / 'demo.py'), '--out',
                           str(out), '--bags', str(bags)], capture_output=True, text=True,
                          timeout=DEMO_LIMIT_S, stdin=subprocess.DEVNULL, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    runs = sorted(out.glob('demo-*'))
    assert len(runs) == 1, runs
    m = re.search(r'^run folder (\S+) \(ROS_DOMAIN_ID (\d+), picked: export ROS_DOMAIN_ID '
                  r'to choose\)$', proc.stdout, re.M)
    assert m and m.group(1) == str(runs[0]), proc.stdout[:500]
    assert m.group(2) != ros_env['ROS_DOMAIN_ID'], (m.group(2), ros_env['ROS_DOMAIN_ID'])
    return proc.stdout, runs[0], bags


def _table(stdout):
    """{key: (node graph, report twin row)} of the printed jump table."""
    rows = {}
    for line in stdout.splitlines():
        words = line.split()
        if len(words) == 3 and words[0] in KEYS:
            rows[words[0]] = (float(words[1]), float(words[2]))
    return rows


def test_printed_table_is_the_written_result(demo):
    stdout, run, _ = demo
    table = _table(stdout)
    assert set(table) == set(KEYS), stdout
    saved = json.loads((run / 'jump.json').read_text())
    for key, (graph_value, twin_value) in table.items():
        # printed with 6 significant digits (%.6g)
        assert graph_value == pytest.approx(float(saved['graph'][key]), rel=5e-6), key
        assert twin_value == pytest.approx(float(saved['twin_row'][key]), rel=5e-6), key
    m = re.search(r'samples received during the snap: (\d+) of (\d+)', stdout)
    assert m and m.group(1) == m.group(2) and int(m.group(1)) > 0, stdout


def test_the_cycle_went_through_every_stage(demo):
    stdout, _, _ = demo
    for service, states in (('snap', ('COOLING_F1', 'READY_S2')),
                            ('reset', ('COOLING_F2', 'READY_S1'))):
        assert re.search(rf'^/jumper/{service}: .*accepted', stdout, re.M), stdout
        for state in states:
            assert re.search(rf'^  sequencer {state} +sim t = +\d', stdout, re.M), state
    phases = re.search(r'^phases: (.+)$', stdout, re.M).group(1).split(' -> ')
    it = iter(phases)
    assert all(any(p == w for p in it) for w in
               ('S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING', 'S1')), phases


def test_jump_is_physical(demo):
    """s1 mode heats F1 until the tape buckles, so its jump releases the tape's drop that
    the paper-mode snap (the twin row) skips: higher, and in the same model."""
    _, run, _ = demo
    saved = json.loads((run / 'jump.json').read_text())
    graph, twin = saved['graph'], saved['twin_row']
    assert graph['model'] == 'prb' and graph['case'] == 'with'
    assert float(graph['jump_height_eq17_m']) > float(twin['jump_height_eq17_m'])
    assert float(graph['vertical_ke_j']) > float(twin['vertical_ke_j'])
    assert float(graph['jump_height_com_m']) < float(graph['jump_height_eq17_m'])


def test_files_of_the_run(demo):
    stdout, run, _ = demo
    for name in ('cycle.png', 'snap_contact_force.png'):
        assert f'wrote {run / name}' in stdout
        assert_figure(run / name)
    assert (run / 'design.yaml').is_file()
    logs = {p.stem for p in (run / 'nodes').glob('*.log')}
    assert {'sim', 'f1', 'f2_left', 'f2_right', 'sequencer', 'analysis', 'recorder'} <= logs


def test_recording_and_clean_shutdown(demo):
    stdout, run, bags = demo
    m = re.search(r'^recording the run to bag (\S+) ', stdout, re.M)
    assert m, stdout
    bag = m.group(1)
    assert bag.startswith(str(bags)) and bag.endswith('_demo')
    meta = (bags / bag.rsplit('/', 1)[-1] / 'metadata.yaml').read_text()
    total = re.search(r'^  message_count: (\d+)$', meta, re.M)
    assert total and int(total.group(1)) > 1000, meta[:800]
    assert f'bag: {bag}' in (run / 'nodes' / 'recorder.log').read_text()
    codes = re.search(r'^stopped: (\{.*\})$', stdout, re.M)
    assert codes, stdout[-1000:]
    assert set(ast.literal_eval(codes.group(1)).values()) == {0}, codes.group(1)
    # a normal shutdown is not an error (the sequencer once logged 'FAULT: simulator
    # missing' at every demo's end: the simulator was stopped before it)
    for log in sorted((run / 'nodes').glob('*.log')):
        errors = [ln for ln in log.read_text().splitlines() if '[ERROR]' in ln]
        assert not errors, (log.name, errors[:3])


def test_an_exported_domain_is_the_demos_and_a_running_graph_there_refuses_it(ros_env,
                                                                             tmp_path):
    """`make demo` with ROS_DOMAIN_ID exported uses it: here the id of a graph that runs
    (a stand-in holding its graph lock), so the demo refuses at once (exit 1, nothing
    started) and says where; a malformed id is a usage error (exit 2)."""
    holder = subprocess.Popen(
        [sys.executable, '-c', 'import sys, time\n'
         'from jumper_actuation.commander import launch\n'
         'launch.claim_graph_domain(int(sys.argv[1])); print("claimed", flush=True)\n'
         'time.sleep(60)', ros_env['ROS_DOMAIN_ID']],
        stdout=subprocess.PIPE, text=True,
        env={**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)})
    try:
        assert holder.stdout.readline().strip() == 'claimed'
        for domain, rc, needle in (
                (ros_env['ROS_DOMAIN_ID'], 1, 'a jumper graph already runs on ROS_DOMAIN_ID '
                                              f'{ros_env["ROS_DOMAIN_ID"]} (pid {holder.pid})'),
                ('x1', 2, "ROS_DOMAIN_ID 'x1' is not an integer")):
            proc = subprocess.run(
                [sys.executable, str(REPO / 'scripts' / 'demo.py'), '--out',
                 str(tmp_path / 'out'), '--bags', str(tmp_path / 'bags')],
                capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL,
                env={**os.environ, 'ROS_DOMAIN_ID': domain})
            assert proc.returncode == rc, proc.stdout + proc.stderr
            assert needle in proc.stderr and 'Traceback' not in proc.stderr, proc.stderr
        assert not (tmp_path / 'out').exists()
    finally:
        holder.kill()
        holder.wait(10.0)
