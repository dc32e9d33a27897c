"""The report's figures (PNG, matplotlib through :mod:`jumper_analysis.plots.figures`): the
moment-rotation law with the equilibria (Fig. 1a), the contact force of the snap (Fig. 5a),
the reset margin (Fig. 8), the full cycle, and the loss calibrations."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.laws.tape import tape_spring


def figures(desc: Description, out_dir, snaps: dict, reset_list, eq,
            full_cycle: bool = False) -> list:
    """Fig. 1a (the tape law, the leaf's moment, the equilibria), Fig. 5a (the contact
    force of the ``snaps``, one per case), Fig. 8 (the reset margins of ``reset_list``) and,
    with ``full_cycle`` (report --cycle), the full cycle; the paths written."""
    from jumper_analysis.design import equilibria as eqm
    from jumper_analysis.metrics.jump import contact_force_eq15
    from jumper_analysis.plots import figures as plots
    out = Path(out_dir)
    law = desc.tape_law
    theta = np.unique(np.concatenate([np.linspace(-0.5 * eq.s1.theta, desc.straight_leaf_angle,
                                                  3000), np.asarray(law.rotation)]))
    theta = theta[theta <= desc.straight_leaf_angle]
    m_t = np.asarray(tape_spring(law).moment(theta))
    unstable = np.asarray(tape_spring(law).stiffness(theta)) < 0.0
    paths = [plots.fig1a(out / 'fig1a_moment_rotation.png', theta, m_t,
                         eqm.leaf_moment(desc, theta), ~unstable,
                         [('S1', eq.s1.theta, eq.s1.moment), ('U', eq.u.theta, eq.u.moment),
                          ('S2', eq.s2.theta, eq.s2.moment)],
                         (law.lock_rotation, law.lock_moment))]
    series = []
    for case, snap in snaps.items():          # in the report's order of the cases
        tr = snap.trajectory
        series.append((f'{case} reset actuation', tr.t - tr.release_time,
                       contact_force_eq15(tr)))
    paths.append(plots.fig5a(out / 'fig5a_contact_force.png', series))
    paths.append(plots.fig8(out / 'fig8_reset.png',
                            [(r.reading, r.theta, r.required, r.available) for r in reset_list]))
    if not full_cycle:
        return paths
    from jumper_sim_node.cycle.runner import run_full_cycle
    res = run_full_cycle(desc)
    paths.append(plots.full_cycle(out / 'full_cycle.png', res.trajectory()))
    return paths


def calibration_figures(desc: Description, out_dir, calibrations: list, cases: tuple) -> list:
    """The heights against each fittable loss alone (both cases, the physical row as
    lines) and the snap ledgers at the fitted values (issue 12)."""
    from jumper_analysis.design import calibration as cal
    from jumper_analysis.plots import figures as plots
    out = Path(out_dir)
    calibrations = [c for c in calibrations if c['model'] == 'prb']   # the PRB's curves
    fitted = [c for c in calibrations if c['value'] is not None]
    panels, ledgers = [], []
    for c in calibrations:
        spec = cal.LOSSES[c['loss']]
        top = 2.0 * c['value'] if c['value'] is not None else spec.upper
        values = np.linspace(0.0, min(top, spec.upper), 17)
        panels.append((c['key'].split('.')[-1], spec.unit or 'coefficient (-)',
                       values, cal.height_curves(desc, c['loss'], values), c['value']))
    for c in fitted:
        d = cal.with_loss(desc, c['loss'], c['value'])
        ledgers.extend((f'{c["loss"]} ({case})', cal.snap_ledger(d, case)) for case in cases)
    return [plots.calibration_heights(out / 'calibration_heights.png', panels,
                                      cal.PHYSICAL_HEIGHT_M),
            plots.snap_ledger_bars(out / 'calibration_ledger.png', ledgers)]
