"""``front.png`` of an ``optimize`` run (matplotlib, Agg): the front in objective space.

Every evaluated design is a grey dot (hollow where infeasible, filled where feasible but
dominated), the front a coloured line (dots in a pairwise panel of three or more
objectives, where it is a surface) with the written designs numbered on it, the
constraints on a panel's axes dashed green lines, the base (paper's) design a red star, and
a confirmed design's beam figure an open square joined to its PRB point where the
objectives are ones the beam computes. One objective: the objective against the evaluation
count, with the best so far. Three or more: one panel per pair.
"""
from __future__ import annotations

import itertools
import math
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import numpy as np


def _label(o) -> str:
    return f'{o.column} ({"max" if o.sense > 0 else "min"})'


def _panel(ax, i, j, objectives, data):
    """Objective i (y) against objective j (x)."""
    cy, cx = objectives[i].column, objectives[j].column
    rows, feas = data['archive_rows'], data['feasible']
    x, y = rows[cx], rows[cy]
    ax.plot(x[~feas], y[~feas], 'o', ms=2.5, mfc='none', mec='0.75', mew=0.5,
            label='infeasible')
    ax.plot(x[feas], y[feas], 'o', ms=2.5, color='0.6', mew=0, label='feasible, dominated')
    full = data['full_front']
    if len(objectives) == 2:       # a curve; with more objectives a projected surface
        order = np.argsort(full[cx])
        ax.plot(full[cx][order], full[cy][order], '-', color='tab:blue', lw=1.2,
                label='front (every non-dominated design)')
    else:
        ax.plot(full[cx], full[cy], '.', color='tab:cyan', ms=3,
                label='front (every non-dominated design)')
    front = data['front_rows']
    ax.plot([r[cx] for r in front], [r[cy] for r in front], 'o', color='tab:blue', ms=5,
            label=('written designs' if full['reason'].size else 'the least-violating designs')
            + ' (designs/NN.yaml)')
    for r in front:
        ax.annotate(r['design'], (r[cx], r[cy]), textcoords='offset points', xytext=(4, 3),
                    fontsize=7, color='tab:blue')
    beam_cols = data['beam_columns']
    if cx in beam_cols or cy in beam_cols:
        first = True
        for r in front:
            bx, by = r.get(f'beam_{cx}', r[cx]), r.get(f'beam_{cy}', r[cy])
            if r.get('beam_reason') == '' and np.isfinite(bx) and np.isfinite(by):
                ax.plot([r[cx], bx], [r[cy], by], '-', color='tab:orange', lw=0.8)
                ax.plot(bx, by, 's', mfc='none', mec='tab:orange', ms=6,
                        label='beam model (confirmed)' if first else None)
                first = False
    base = data['base']
    if base is not None and math.isfinite(base[cx]) and math.isfinite(base[cy]):
        ax.plot(base[cx], base[cy], '*', color='tab:red', ms=13, mec='k', mew=0.6,
                label="base design (the paper's by default)")
    _limits(ax, cx, cy, data['constraints'])
    ax.set_xlabel(_label(objectives[j]))
    ax.set_ylabel(_label(objectives[i]))
    ax.grid(alpha=0.3)


def _limits(ax, cx, cy, constraints):
    """The constraints on the panel's axes as dashed lines."""
    first = True
    for c in constraints:
        if c.column not in (cx, cy):
            continue
        line = ax.axvline if c.column == cx else ax.axhline
        line(c.value, color='tab:green', ls='--', lw=0.9,
             label='constraint' if first else None)
        first = False


def _single(ax, objectives, data):
    o = objectives[0]
    rows, feas = data['archive_rows'], data['feasible']
    y = rows[o.column]
    n = np.arange(1, y.size + 1)
    ax.plot(n[~feas], y[~feas], 'o', ms=2.5, mfc='none', mec='0.75', mew=0.5,
            label='infeasible')
    ax.plot(n[feas], y[feas], 'o', ms=2.5, color='0.6', mew=0, label='feasible')
    best = np.where(feas, o.minimised(y), np.inf)
    running = np.minimum.accumulate(best)
    ok = np.isfinite(running)
    ax.plot(n[ok], -o.sense * running[ok], '-', color='tab:blue', lw=1.5, label='best so far')
    base = data['base']
    if base is not None and math.isfinite(base[o.column]):
        ax.axhline(base[o.column], color='tab:red', ls='--', lw=1.0,
                   label="base design (the paper's by default)")
    ax.set_xlabel('evaluation')
    ax.set_ylabel(_label(o))
    ax.grid(alpha=0.3)


def front_png(path, objectives, data, title: str) -> str:
    """``data``: archive_rows (dict of arrays), feasible (bool array), full_front (dict of
    arrays), front_rows (list of row dicts with 'design'), beam_columns, base (row dict or
    None), constraints."""
    n = len(objectives)
    pairs = list(itertools.combinations(range(n), 2))
    if n == 1:
        fig, ax = plt.subplots(figsize=(7.2, 5.0))
        _single(ax, objectives, data)
        axes = [ax]
    elif n == 2:
        fig, ax = plt.subplots(figsize=(7.6, 5.6))
        _panel(ax, 0, 1, objectives, data)
        axes = [ax]
    else:
        cols = min(3, len(pairs))
        nrow = math.ceil(len(pairs) / cols)
        fig, grid = plt.subplots(nrow, cols, figsize=(4.6 * cols, 4.0 * nrow), squeeze=False)
        axes = list(grid.ravel())
        for ax, (i, j) in zip(axes, pairs):
            _panel(ax, i, j, objectives, data)
        for ax in axes[len(pairs):]:
            ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    axes[0].legend(handles, labels, fontsize=7, loc='best')
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


__all__ = ['front_png']
