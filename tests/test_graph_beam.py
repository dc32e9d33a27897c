"""The beam model through the built node graph (start s1): the three SMA drivers, the
sequencer and the analysis node drive `sim_node -p model:=beam -p start:=s1` through the
whole cycle, S1 -> F1 heat -> snap -> flight -> landing and hops -> S2 -> F2 reset -> S1,
on the cycle engine (the one backend path of both models); its /jumper/markers draw the
beam's own deformed leaves (BeamModel.shape), not the pseudo-rigid arcs, and a recording of
the run animates with them (analyze_bag --animate draws the recorded marker frames).

One test on the fast-cycle design (graph.FAST_CYCLE: short thermal time constants, strong
settling damping) to keep its cost low; the beam's full cycle is slower than real time on a
loaded 2-core machine, so the waits are generous (conditions, not timings)."""
from __future__ import annotations

import subprocess

import numpy as np
import pytest

import graph as G
from jumper_analysis import animation, bag_io
from jumper_description import load_description

pytestmark = pytest.mark.integration

def test_beam_model_runs_the_whole_cycle_through_the_graph(graph, probe, tmp_path):
    from visualization_msgs.msg import MarkerArray
    desc = G.write_description(tmp_path / 'fast.yaml')
    seen = G.watch(probe)
    # leaf points of every marker frame: a LINE_LIST of the two leaves' segments
    leaves = probe.collect('/jumper/markers', MarkerArray, 1000,
                           lambda m: [len(k.points) for k in m.markers if k.ns == 'leaf'])
    # the simulator's liveness at 30 s: one chunk of the beam's hardest phases (the landing's
    # hops) can take seconds of wall time on the loaded machine; this test is about the cycle
    rec = graph.start('recorder', {'output_dir': str(tmp_path / 'bags'), 'label': 'beam'},
                      package='jumper_analysis', exe='recorder')
    G.start_jumper(graph, desc, start='s1', case='with', model='beam',
                   sequencer_extra={'sim_timeout_s': 30.0})
    G.wait_state(probe, seen, 'READY_S1', 120.0, graph)
    jump = G.full_cycle(probe, seen, graph, 400.0)
    assert jump['model'] == 'beam' and jump['case'] == 'with'
    assert 0.0 < jump['transition_time_s'] < 0.05
    assert jump['vertical_ke_j'] > 0.0
    # the beam's leaf: 2 leaves x n elements x 2 end points (the PRB arc has 8 segments)
    n = load_description(str(desc)).beam.leaf_elements
    probe.wait_for(lambda: len(leaves) > 10, 30.0, 'marker frames')
    assert all(ks == [4 * n] for ks in leaves), sorted({tuple(ks) for ks in leaves})
    assert probe.trigger('/jumper/recorder/stop', timeout=30.0).success
    assert rec.popen.wait(timeout=60) == 0, rec.output()
    bag = next(p for p in (tmp_path / 'bags').iterdir() if p.is_dir())
    out = tmp_path / 'anim'
    p = subprocess.run([str(G.executable('jumper_analysis', 'analyze_bag')), str(bag),
                        '--animate', str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert (out / 'snap.gif').is_file() and (out / 'shapes.png').is_file()
    # the frames drawn are the beam's: its leaf polylines (n segments a leaf, NaN between)
    frames = animation.outlines_of(bag_io.open_bag(bag, keep=['/jumper/markers']))
    leaf = [dict(parts)['leaf'] for _t, parts in frames]
    assert len(frames) > 20 and all(len(a) == 2 * n * 3 for a in leaf)
    assert all(np.isfinite(a[::3]).all() for a in leaf)
