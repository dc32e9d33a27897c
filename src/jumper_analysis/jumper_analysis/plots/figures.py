"""PNG figures of the report and the sweep (matplotlib, Agg backend).

Each function takes already computed data (no physics here) and writes one PNG, returning its
path: Fig. 1a (moment-rotation with equilibria), Fig. 5a (Eq. 15 contact force vs time),
Fig. 8 (required vs available reset force), a full-cycle time history, and the sweep's
heat map / line plot.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def subplots(nrows: int = 1, ncols: int = 1, *, figsize, **kw):
    """(figure, axes) as ``pyplot.subplots`` gives them, without pyplot: a bare Figure that
    savefig renders with Agg (no figure manager, no backend to choose; pyplot's import and
    its bookkeeping are a good part of a report's few seconds)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kw)


def _save(fig, path) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return str(path)


def fig1a(path, theta, m_tape, m_leaf, stable_tape, equilibria, lock_point) -> str:
    """Moment vs rotation: tape thin, leaf thick, unstable tape branch dotted, equilibria as
    black dots, the onset of buckling as a white dot. Angles in rad, moments in N m."""
    deg, nmm = np.degrees(theta), np.asarray(m_tape) * 1e3
    fig, ax = subplots(figsize=(6.4, 4.4))
    stable_tape = np.asarray(stable_tape, bool)
    ax.plot(deg, np.where(stable_tape, nmm, np.nan), 'k-', lw=1.0, label='tape spring')
    ax.plot(deg, np.where(~stable_tape, nmm, np.nan), 'k:', lw=1.0, label='tape (unstable)')
    ax.plot(deg, np.asarray(m_leaf) * 1e3, 'k-', lw=3.0, label='leaf spring EI phi / a')
    for name, th, m in equilibria:
        ax.plot(math.degrees(th), m * 1e3, 'ko', ms=7)
        ax.annotate(name, (math.degrees(th), m * 1e3), textcoords='offset points',
                    xytext=(6, 6))
    ax.plot(math.degrees(lock_point[0]), lock_point[1] * 1e3, 'o', mfc='white', mec='k', ms=8,
            label='onset of buckling')
    ax.set_xlabel('corner rotation theta (deg)')
    ax.set_ylabel('moment per corner (N mm)')
    ax.set_title('Fig. 1a: tape and leaf moment-rotation')
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig5a(path, series) -> str:
    """Eq. 15 contact force R vs time; ``series`` = [(label, t s, R N), ...]."""
    fig, ax = subplots(figsize=(6.4, 4.4))
    for label, t, r in series:
        ax.plot(np.asarray(t) * 1e3, r, label=label)
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_xlabel('time from release (ms)')
    ax.set_ylabel('R (N), Eq. 15')
    ax.set_title('Fig. 5a: contact force, analytic model (g = 0)')
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig8(path, readings) -> str:
    """Required vs available F2 over the reset; ``readings`` = [(label, theta rad, required
    N, available N), ...]; the x axis runs from S2 to S1 like the reset."""
    fig, ax = subplots(figsize=(6.4, 4.4))
    avail_done = False
    for label, theta, req, avail in readings:
        ax.plot(np.degrees(theta), req, label=f'required F2 ({label})')
        if not avail_done:
            ax.plot(np.degrees(theta), avail, 'k-', lw=2, label='available F_hot(x2), Eq. 1')
            avail_done = True
    ax.invert_xaxis()
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_xlabel('corner rotation theta (deg), reset runs S2 -> S1')
    ax.set_ylabel('force per F2 spring (N)')
    ax.set_title('Fig. 8: reset actuation requirement')
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def full_cycle(path, traj) -> str:
    """Heights of the bottom corner, top corner and centre of mass, and the contact flag."""
    fig, (ax, ax2) = subplots(2, 1, figsize=(7.0, 5.0), sharex=True,
                                  gridspec_kw={'height_ratios': [3, 1]})
    t = np.asarray(traj.t)
    for name in ('z_bottom', 'z_top', 'z_com'):
        ax.plot(t, np.asarray(getattr(traj, name)) * 1e3, label=name)
    ax.set_ylabel('height (mm)')
    ax.set_title(f'full cycle ({traj.model}, {traj.case})')
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.plot(t, np.asarray(traj.contact, float), 'k-')
    ax2.set_ylabel('contact')
    ax2.set_xlabel('time (s)')
    return _save(fig, path)


def sweep_map(path, axes, values, label, title) -> str:
    """1-D: line plot; 2-D: heat map. ``axes`` = [(name, grid values), ...]; ``values`` has
    the grid's shape (NaN shown blank)."""
    values = np.asarray(values, float)
    fig, ax = subplots(figsize=(6.4, 4.8))
    if len(axes) == 1:
        ax.plot(axes[0][1], values, 'o-')
        ax.set_xlabel(axes[0][0])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    else:
        (nx, gx), (ny, gy) = axes[0], axes[1]
        im = ax.pcolormesh(gx, gy, values.T, shading='nearest')
        fig.colorbar(im, ax=ax, label=label)
        ax.set_xlabel(nx)
        ax.set_ylabel(ny)
    ax.set_title(title)
    return _save(fig, path)


__all__ = ['fig1a', 'fig5a', 'fig8', 'full_cycle', 'sweep_map']


#: the parts of a snap's energy ledger, bottom to top of a bar (calibration.snap_ledger)
LEDGER_BARS = (('vertical_ke', 'vertical KE (the jump)'), ('internal_ke', 'internal KE'),
               ('friction', 'friction'), ('damping', 'damping'),
               ('actuator', 'taken by the F2 actuators'), ('gravity', 'gravity (raised com)'))


def calibration_heights(path, panels, physical: dict) -> str:
    """Jump height against each loss parameter alone, both cases; ``panels`` =
    [(title, x label, values, {case: heights m}, fitted value or None), ...]; the physical
    row's heights (``physical``: case -> m) as horizontal lines."""
    fig, axes = subplots(1, len(panels), figsize=(4.2 * len(panels), 3.9), sharey=True)
    colours = {'without': 'tab:blue', 'with': 'tab:orange'}
    for ax, (title, xlabel, values, heights, fitted) in zip(np.atleast_1d(axes), panels):
        for case, h in heights.items():
            ax.plot(values, 1e3 * np.asarray(h), color=colours[case], label=f'model, {case}')
            ax.axhline(1e3 * physical[case], color=colours[case], ls='--', lw=1,
                       label=f'physical, {case} ({1e3 * physical[case]:.0f} mm)')
        if fitted is not None:
            ax.axvline(fitted, color='k', lw=0.8, ls=':', label=f'fitted {fitted:.3g}')
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    first = np.atleast_1d(axes)[0]
    first.set_ylabel('jump height, Eq. 17 (mm)')
    first.legend(fontsize=7)
    fig.suptitle('Each loss alone, fitted on the physical "without" row (PRB snap, gravity on)')
    return _save(fig, path)


def snap_ledger_bars(path, ledgers) -> str:
    """Stacked bars of where the strain energy released in the snap went; ``ledgers`` =
    [(label, calibration.snap_ledger dict), ...]; a tick marks the strain released."""
    fig, ax = subplots(figsize=(1.5 * len(ledgers) + 4.0, 5.0))
    x = np.arange(len(ledgers))
    bottom = np.zeros(len(ledgers))
    for key, label in LEDGER_BARS:
        v = np.array([1e3 * led[key] for _, led in ledgers])
        ax.bar(x, v, 0.6, bottom=bottom, label=label)
        bottom += v
    released = [1e3 * led['strain_released'] for _, led in ledgers]
    ax.plot(x, released, 'k_', ms=30, mew=2, label='strain released')
    ax.set_xticks(x, [lab for lab, _ in ledgers], fontsize=8, rotation=20, ha='right')
    ax.set_ylabel('energy from release to liftoff (mJ)')
    ax.set_title('Energy ledger of the snap, each loss at its fitted value')
    ax.legend(fontsize=7, loc='upper left', bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3, axis='y')
    fig.subplots_adjust(left=0.08, right=0.76, bottom=0.24, top=0.92)
    return _save(fig, path)
