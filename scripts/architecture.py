"""Draw docs/architecture.png: the packages and their subpackages with the imports between
them, read from the code (the graph of tests/test_layering.py), and the path of a snap
request through the nodes and the simulator's core.

    python scripts/architecture.py [OUT.png]
"""
from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tests'))
import test_layering as layering  # noqa: E402

#: what each subpackage is for (one line in its box)
JOBS = {
    ('jumper_description', 'design'): 'YAML schema,\nDescription',
    ('jumper_description', 'ros'): 'node shell:\nparams, QoS,\nRefusals',
    ('jumper_description', 'cli'): 'describe',
    ('jumper_description', 'console'): 'CLI manners:\npipes, --out,\nprogress',
    ('jumper_actuation', 'laws'): 'NiTi Eqs. 1-2,\nheater state',
    ('jumper_actuation', 'protocol'): 'phases, sync,\nSimInfo',
    ('jumper_actuation', 'sequencing'): 'Sequencer\n(pure)',
    ('jumper_actuation', 'commander'): 'jumper CLI,\nCommander API',
    ('jumper_actuation', 'nodes'): 'SMA drivers,\nsequencer node',
    ('jumper_sim_node', 'laws'): 'tape, leaf,\nactuator, contact',
    ('jumper_sim_node', 'integrators'): 'DOP853, RK4,\nnumba (jit)',
    ('jumper_sim_node', 'models'): 'prb, beam,\nTrajectory',
    ('jumper_sim_node', 'cycle'): 'CycleEngine,\nCycleRunner',
    ('jumper_sim_node', 'node'): 'sim node,\noutputs, pacing',
    ('jumper_analysis', 'metrics'): 'contact force,\nJumpDetector',
    ('jumper_analysis', 'plots'): 'figures,\nanimation',
    ('jumper_analysis', 'design'): 'report, sweeps,\nequilibria',
    ('jumper_analysis', 'bags'): 'recorder, player,\nanalyze_bag',
    ('jumper_analysis', 'nodes'): 'analysis node',
}
PKG_COLOUR = {'jumper_description': '#e8eef7', 'jumper_actuation': '#eef6e8',
              'jumper_sim_node': '#f7efe4', 'jumper_analysis': '#f3e8f4'}


def part(name: str) -> tuple:
    """(package, subpackage) of a module ('' for a top-level module), as the test ranks it."""
    pkg, _, rest = name.partition('.')
    sub = rest.split('.')[0]
    return pkg, sub if sub in layering.RANKS[pkg] else ''


def subpackage_graph():
    """(subpackages present per package, Counter of (from, to) subpackage imports)."""
    known = layering.modules()
    edges = Counter()
    present = {pkg: set() for pkg in layering.PACKAGES}
    for name, path in known.items():
        a = part(name)
        if a[1]:
            present[a[0]].add(a[1])
        for dep in layering.imports(name, path, known):
            b = part(dep)
            if a != b and a[1] and b[1]:
                edges[a, b] += 1
    return present, edges


def _is_against(a, b) -> bool:
    """An import of subpackage b by subpackage a against the layering."""
    if a[0] != b[0]:
        return layering.PACKAGES.index(b[0]) > layering.PACKAGES.index(a[0])
    return layering.RANKS[a[0]][b[1]] > layering.RANKS[a[0]][a[1]]


def draw_layers(ax, present, edges):
    boxes, pkg_boxes = {}, {}
    height, gap, x0, width = 0.2, 0.04, 0.02, 0.8
    for level, pkg in enumerate(layering.PACKAGES):        # description at the bottom
        y = 0.03 + level * (height + gap)
        pkg_boxes[pkg] = (x0, y, width, height)
        ax.add_patch(FancyBboxPatch((x0, y), width, height, boxstyle='round,pad=0.005',
                                    fc=PKG_COLOUR[pkg], ec='0.3', lw=1.2, zorder=1))
        ax.text(x0 + 0.01, y + height - 0.01, pkg, fontsize=10, weight='bold', va='top',
                zorder=4)
        subs = sorted(present[pkg], key=lambda s: (layering.RANKS[pkg][s], s))
        w = (width - 0.03) / max(len(subs), 1)
        for i, sub in enumerate(subs):
            bx, by, bw, bh = x0 + 0.015 + i * w, y + 0.01, w - 0.02, height - 0.1
            ax.add_patch(FancyBboxPatch((bx, by), bw, bh, boxstyle='round,pad=0.004',
                                        fc='white', ec='0.45', lw=0.8, zorder=2))
            ax.text(bx + bw / 2, by + bh - 0.008, sub, ha='center', va='top', fontsize=8.5,
                    weight='bold', zorder=4)
            ax.text(bx + bw / 2, by + 0.006, JOBS.get((pkg, sub), ''), ha='center',
                    va='bottom', fontsize=6.5, color='0.25', zorder=4)
            boxes[pkg, sub] = (bx, by, bw, bh)
    across = Counter()
    for (a, b), n in sorted(edges.items()):
        if a[0] != b[0]:
            across[a[0], b[0]] += n
            if not _is_against(a, b):
                continue
        ax_, ay, aw, ah = boxes[a]
        bx, by, bw, bh = boxes[b]
        start, end = (ax_ + aw * 0.4, ay + ah), (bx + bw * 0.6, by + bh)
        rad = min(0.9, 0.09 / abs(start[0] - end[0]))      # about 0.045 above the boxes
        rad = rad if start[0] > end[0] else -rad           # arc3 bends to the travel's left
        ax.add_patch(FancyArrowPatch(start, end, connectionstyle=f'arc3,rad={rad}',
                                     arrowstyle='-|>', mutation_scale=8,
                                     lw=0.5 + 0.15 * min(n, 10),
                                     color='#c0392b' if _is_against(a, b) else '0.3',
                                     zorder=3))
    for k, ((pa, pb), n) in enumerate(sorted(across.items(), key=lambda e: (
            layering.PACKAGES.index(e[0][0]) - layering.PACKAGES.index(e[0][1]), e[0]))):
        _, ya, _, ha = pkg_boxes[pa]
        _, yb, _, hb = pkg_boxes[pb]
        xr = x0 + width + 0.02 + 0.028 * k
        bad = layering.PACKAGES.index(pb) > layering.PACKAGES.index(pa)
        ax.add_patch(FancyArrowPatch((xr, ya + 0.5 * ha), (xr, yb + 0.5 * hb),
                                     arrowstyle='-|>', mutation_scale=9, lw=1.2,
                                     color='#c0392b' if bad else '#1f4e79', zorder=3))
        ax.text(xr + 0.003, yb + 0.5 * hb + 0.01, str(n), fontsize=6.5, color='#1f4e79')
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis('off')
    ax.set_title('Packages and subpackages, imports read from the code. Inside a package: an '
                 'arc is "imports"\n(right imports left); right margin: one arrow a pair of '
                 'packages, with the number of module imports\n(higher imports lower). Red: '
                 'an import against the layering (tests/test_layering.py fails on it).',
                 fontsize=8.5)


#: the snap request (start 's1'): (from lane, to lane, text); a lane to itself is work there
SNAP = [
    ('caller', 'sequencer', 'service /jumper/snap (Trigger)'),
    ('sequencer', 'sequencer', 'Sequencer.request_snap: accepted, answered at once'),
    ('sequencer', 'sim', 'ack with a new hold id (/jumper/sequencer/ack)'),
    ('sim', 'sim', 'SyncGate: at the chunk end T, sim time held'),
    ('sim', 'sequencer', '/jumper/sim/sync (reason hold, t = T)'),
    ('sequencer', 'f1', '/jumper/f1/command: heat on at T'),
    ('sequencer', 'sim', 'ack: expect f1 = on at T'),
    ('f1', 'sim', '/jumper/f1/state (ThermalState, stamped T)'),
    ('sim', 'sim', 'take_driver_state; hold released'),
    ('sim', 'sim', 'CycleRunner.step -> CycleEngine -> model (prb | beam)'),
    ('sim', 'analysis', 'samples: /jumper/kinematics, phase SNAPPING, /jumper/sim/info'),
    ('analysis', 'analysis', 'JumpDetector fed every row'),
    ('analysis', 'caller', '/jumper/jump at the landing'),
]
LANES = ('caller', 'sequencer', 'f1', 'sim', 'analysis')
LANE_NAME = {'caller': 'caller', 'sequencer': '/jumper/sequencer', 'f1': '/jumper/f1',
             'sim': '/jumper/sim', 'analysis': '/jumper/analysis'}


def draw_snap(ax):
    xs = {lane: 0.08 + i * 0.21 for i, lane in enumerate(LANES)}
    top, step = 0.93, 0.066
    for lane, x in xs.items():
        ax.plot([x, x], [0.03, top + 0.01], color='0.7', lw=1, zorder=0)
        ax.text(x, top + 0.025, LANE_NAME[lane], ha='center', fontsize=8.5, weight='bold')
    for i, (a, b, text) in enumerate(SNAP):
        y = top - (i + 0.6) * step
        if a == b:
            ax.add_patch(FancyBboxPatch((xs[a] - 0.012, y - 0.012), 0.024, 0.024,
                                        boxstyle='round,pad=0.002', fc='#fdebd0',
                                        ec='0.4', lw=0.6))
            ax.text(xs[a] + 0.02 if a != 'analysis' else xs[a] - 0.02, y, text,
                    ha='left' if a != 'analysis' else 'right', va='center', fontsize=7)
        else:
            ax.add_patch(FancyArrowPatch((xs[a], y), (xs[b], y), arrowstyle='-|>',
                                         mutation_scale=9, lw=1.0, color='#1f4e79'))
            ax.text((xs[a] + xs[b]) / 2, y + 0.008, text, ha='center', va='bottom',
                    fontsize=7, color='#1f4e79')
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis('off')
    ax.set_title('A snap request through the nodes and the core (start s1), time downwards',
                 fontsize=8.5)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else ROOT / 'docs' / 'architecture.png'
    present, edges = subpackage_graph()
    fig, (left, right) = plt.subplots(1, 2, figsize=(16, 8.5),
                                      gridspec_kw={'width_ratios': [1.05, 1.0]})
    draw_layers(left, present, edges)
    draw_snap(right)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print(out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
