"""Rows and figures of the beam model (Santer Sec. 3.5, Table 1's FE rows, Figs. 5b and 6).

Every metric comes from :func:`jumper_analysis.metrics.jump.jump_metrics` on the beam model's
Trajectory, the same function the PRB rows use. ``rows(desc)`` gives "simplified FEA"
(mass lumped at the corners) and "distributed mass" (steel leaves, corner pieces, tape links)
for both cases, beside the paper's simplified-FEA and full-FEA values; ``figures(desc,
out_dir)`` writes Fig. 5b (contact force vs time) and a Fig. 6-like plot of the deformed
shapes at liftoff. The report (report.py) calls both when this module imports.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jumper_analysis.metrics.jump import contact_force_eq15, contact_force_momentum, jump_metrics
from jumper_description.design.description import Description
from jumper_sim_node.models.beam.snap import simulate_beam_snap

#: Table 1 of the paper: (vertical KE J, jump height m, transition time s).
PAPER = {
    ('simplified FEA', 'without'): (0.132, 0.193, 0.0064),
    ('simplified FEA', 'with'): (0.074, 0.107, 0.0074),
    ('full FEA', 'without'): (0.237, 0.345, 0.0068),
    ('full FEA', 'with'): (0.153, 0.222, 0.0078),
}
MODELS = (('simplified FEA', 'simplified', 'simplified FEA'),
          ('distributed mass', 'distributed', 'full FEA'))     # (row, mass_model, paper row)
CASES = ('without', 'with')

_CACHE: dict = {}


class BeamRowError(ValueError):
    """A design the beam model's snap cannot run (no liftoff, feet off the ground, a
    Newton failure or an overflow): one line, which the report prints as its refusal."""


def _run(desc: Description, case: str, mass_model: str, sample_rate_hz=None):
    from jumper_analysis.design.beam_sweep import warnings_as_errors
    from jumper_sim_node.models.beam.parts import BeamError
    key = (repr(desc.raw), case, mass_model, sample_rate_hz)
    if key not in _CACHE:
        try:
            with warnings_as_errors():         # an overflow is the design's failure
                _CACHE[key] = simulate_beam_snap(desc, case, mass_model=mass_model,
                                                 sample_rate_hz=sample_rate_hz)
        except (BeamError, RuntimeWarning) as exc:
            raise BeamRowError(f'beam model ({mass_model} mass), {case} reset actuation: '
                               + str(exc).splitlines()[0]) from None
    return _CACHE[key]


def _paper(name, case):
    ke, s, t = PAPER[(name, case)]
    return {'vertical_ke_j': ke, 'jump_height_m': s, 'transition_time_s': t}


def rows(desc: Description, sample_rate_hz=None) -> list[dict]:
    """One dict per (model, case); metrics from jump_metrics, paper values beside them."""
    out = []
    for name, mass_model, paper_row in MODELS:
        for case in CASES:
            res = _run(desc, case, mass_model, sample_rate_hz)
            tr = res.trajectory
            j = jump_metrics(tr, model=f'beam-{mass_model}', case=case,
                             g=desc.environment.gravity)
            if j is None:
                # a design of the PRB's domain the beam cannot lift off (a heavier leaf in
                # the distributed-mass model): the design's failure, not the model's
                raise BeamRowError(f'beam model ({mass_model} mass), {case} reset actuation: '
                                   'no liftoff')
            ex = tr.extras
            t = np.asarray(tr.t)
            ke_top = float(np.interp(j.liftoff_time_s, t, ex['ke_vertical_top']))
            ke_bot = float(np.interp(j.liftoff_time_s, t, ex['ke_vertical_bottom']))
            p = _paper(paper_row, case)
            out.append({
                'name': name, 'case': case, 'model': f'beam-{mass_model}',
                'vertical_ke_j': j.vertical_ke_j,
                'jump_height_eq17_m': j.jump_height_eq17_m,
                'jump_height_com_m': j.jump_height_com_m,
                'transition_time_s': j.transition_time_s,
                'paper_row': paper_row,
                'paper_vertical_ke_j': p['vertical_ke_j'],
                'paper_jump_height_m': p['jump_height_m'],
                'paper_transition_time_s': p['transition_time_s'],
                'paper_simplified_fea': _paper('simplified FEA', case),
                'paper_full_fea': _paper('full FEA', case),
                'ke_vertical_top_j': ke_top, 'ke_vertical_bottom_j': ke_bot,
                'peak_contact_force_n': j.peak_contact_force_n,
                'steps': res.steps, 'n_elements': res.n_elements, 'hht_alpha': res.hht_alpha,
            })
    return out


TWIN_ROW = 'beam + gravity (the twin), paper mode'


def twin_row(desc: Description, sample_rate_hz=None) -> dict:
    """The beam's paper-mode snap with the description's gravity on the cycle engine, to
    its landing (simplified mass): what the live graph publishes for ``model:=beam
    start:=paper``. The row's figures are the paper's liftoff (Table 1's definition, on the
    same samples); ``main_flight`` is the jump (jumper_sim_node.cycle.flights)."""
    from jumper_analysis.design.paper_snap import DEFAULT_RATE_HZ, main_flight
    rate = DEFAULT_RATE_HZ if sample_rate_hz is None else sample_rate_hz
    cases = {}
    for case in CASES:
        mf = main_flight(desc, 'beam', case, rate)
        cases[case] = dict(mf['paper_liftoff'], main_flight=mf)
    return {'row': TWIN_ROW, 'cases': cases,
            'source': f'cycle_runner.run_paper_snap (beam, simplified mass, g = '
                      f'{desc.environment.gravity:g} m/s^2, {rate:g} Hz), jump_metrics and '
                      'snap_jump'}


def figures(desc: Description, out_dir, sample_rate_hz=None) -> list[Path]:
    """Fig. 5b (R vs t, both cases, Eq. 15 and momentum balance) and the deformed shapes at
    liftoff (Fig. 6-like); PNG paths. ``sample_rate_hz``: that of the rows' runs (the same
    runs are drawn, none is repeated)."""
    from jumper_analysis.plots.figures import subplots
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, ax = subplots(figsize=(7, 4.5))
    colors = {'without': 'tab:blue', 'with': 'tab:red'}
    for case in CASES:
        for mass_model, ls in (('simplified', '-'), ('distributed', ':')):
            tr = _run(desc, case, mass_model, sample_rate_hz).trajectory
            t_ms = np.asarray(tr.t) * 1e3
            ax.plot(t_ms, contact_force_eq15(tr), ls, color=colors[case],
                    label=f'{case}, {mass_model}: Eq. 15 R')
            if mass_model == 'simplified':
                ax.plot(t_ms, -contact_force_momentum(tr), '--', color=colors[case], alpha=0.6,
                        label=f'{case}, {mass_model}: -(momentum force per foot)')
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_xlabel('time after release (ms)')
    ax.set_ylabel('contact force R (N)')
    ax.set_title('Beam model: contact force to liftoff (cf. Santer Fig. 5b)')
    ax.legend(fontsize=7)
    # fixed margins: tight_layout draws the figure once more to measure it (a third of the
    # report's figure time)
    fig.subplots_adjust(left=0.10, right=0.97, bottom=0.12, top=0.92)
    p = out_dir / 'beam_fig5b_contact_force.png'
    fig.savefig(p, dpi=120)
    paths.append(p)

    fig, axes = subplots(1, 2, figsize=(9, 4.5), sharey=True)
    for ax, case in zip(axes, CASES):
        for mass_model, color in (('simplified', 'tab:blue'), ('distributed', 'tab:green')):
            res = _run(desc, case, mass_model, sample_rate_hz)
            _draw(ax, res.liftoff_shape, color, f'{mass_model} at liftoff')
        _draw(ax, _run(desc, case, 'simplified', sample_rate_hz).release_shape, '0.6',
              'release', ls='--')
        ax.set_aspect('equal')
        ax.set_title(f'{case} reset actuation')
        ax.set_xlabel('x (m)')
        ax.grid(alpha=0.3)
    axes[0].set_ylabel('z (m)')
    axes[0].legend(fontsize=7)
    fig.suptitle('Beam model: deformed shape at liftoff (cf. Santer Fig. 6)')
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.12, top=0.88, wspace=0.08)
    p = out_dir / 'beam_fig6_liftoff_shapes.png'
    fig.savefig(p, dpi=120)
    paths.append(p)
    return paths


def _draw(ax, shape, color, label, ls='-'):
    """Whole structure: the half model mirrored about the axis."""
    nodes, pts = shape['nodes'], shape['points']
    signs = (1.0,) if shape['full'] else (1.0, -1.0)
    first = True
    for sx in signs:
        for leaf in shape['leaves']:
            xy = nodes[leaf]
            ax.plot(sx * xy[:, 0], xy[:, 1], ls, color=color, label=label if first else None)
            first = False
        for tag in ([''] if not shape['full'] else ['', '_left']):
            for chain in (('mid_bottom', 'corner_bottom', 'foot'),
                          ('mid_top', 'corner_top', 'attach_top')):
                xy = np.array([pts[c + tag] for c in chain])
                ax.plot(sx * xy[:, 0], xy[:, 1], ls, color=color, lw=2)
            a, b = pts['attach_bottom' + tag], pts['attach_top' + tag]
            ax.plot([sx * a[0], sx * b[0]], [a[1], b[1]], ':', color=color, lw=0.8)


__all__ = ['PAPER', 'BeamRowError', 'figures', 'rows']
