"""``sweep --model beam``: the beam model's paper-mode snap over a grid of designs, one design
point per task on a parallel executor (jumper_analysis.design.parallel: local processes by default,
a Dask cluster with ``--scheduler``; no rclpy).

Each design point is the base description (``--description`` file and ``--set`` overrides)
with the sweep axes' description keys set to the point's values (the short names of
:data:`jumper_analysis.design.sweep.KEYS`, in their YAML units), so a worker rebuilds exactly
the design the user named (:func:`design_overrides`, which optimize uses too). The metrics
are jump_metrics' on the beam model's Trajectory (the report's beam rows). A design that
cannot be built or does not lift off gets NaN and a ``reason``; it never stops the sweep.
The checks of the PRB batch come first, on the whole grid (jumper_analysis.design.feasibility):
a design either model refuses, both refuse, with the same reason. Heights (Eq. 17, the centre
of mass) use the description's gravity, as the PRB's.
The static columns of the PRB sweep (S1, S2, reset margin, the actuator strokes) are left
NaN here: they are the PRB model's and ``sweep --model prb`` gives them.
"""
from __future__ import annotations

import contextlib
import math
import warnings

import numpy as np

from jumper_analysis.design import parallel
from jumper_description.design.description import (
    Description,
    DescriptionError,
    load_description,
)

METRICS = ('jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s', 'vertical_ke_j')
NAN = dict.fromkeys(METRICS, math.nan)


@contextlib.contextmanager
def warnings_as_errors():
    """numpy's RuntimeWarnings (overflow, invalid values) raised where they occur: a beam
    snap that overflows (an axially soft leaf, E = 1 MPa) is a design's failure with a
    reason, not a warning on the user's terminal before a Newton failure."""
    with warnings.catch_warnings():
        warnings.simplefilter('error', RuntimeWarning)
        yield


def beam_point(description_file, overrides: tuple, case: str, gravity: float,
               mass_model: str = 'simplified') -> dict:
    """The beam snap of one design: the METRICS (NaN on failure) and a ``reason``: the
    description's refusal, the checks every design of a batch gets first
    (jumper_analysis.design.feasibility: a design the PRB batch refuses is refused here with
    the same reason), or the beam model's. Heights with the description's gravity."""
    from jumper_analysis.design.feasibility import reason_of
    try:
        desc = load_description(description_file, list(overrides) or None)
    except DescriptionError as exc:                 # the design, not our code, failed
        return {**NAN, 'reason': str(exc)}
    why = reason_of(desc, case)
    if why:
        return {**NAN, 'reason': why}
    return snap_metrics(desc, case, gravity, mass_model)


def sweep_point(base: Description, overrides: tuple, case: str, gravity: float,
                mass_model: str = 'simplified') -> dict:
    """:func:`beam_point` of a design of the sweep's grid, whose checks the sweep ran on the
    whole grid first: ``base`` (the loaded base description) with the point's
    ``overrides``, without reading the YAML again (a tenth of a snap) nor the checks (whose
    scipy import costs a worker more than a snap)."""
    try:
        desc = base.with_overrides(list(overrides))
    except DescriptionError as exc:
        return {**NAN, 'reason': str(exc)}
    return snap_metrics(desc, case, gravity, mass_model)


def snap_metrics(desc: Description, case: str, gravity: float, mass_model: str) -> dict:
    """The METRICS of ``desc``'s beam snap and reason '', or NaN and the beam model's
    reason ('no liftoff', a BeamError's or an overflow's first line)."""
    from jumper_analysis.metrics.jump import jump_metrics
    from jumper_sim_node.models.beam.parts import BeamError
    from jumper_sim_node.models.beam.snap import simulate_beam_snap
    try:
        with warnings_as_errors():
            res = simulate_beam_snap(desc, case, mass_model=mass_model, gravity=gravity)
            j = jump_metrics(res.trajectory, g=desc.environment.gravity,
                             model=f'beam-{mass_model}', case=case)
    except (BeamError, RuntimeWarning) as exc:
        return {**NAN, 'reason': f'{type(exc).__name__}: {exc}'.splitlines()[0]}
    if j is None:
        return {**NAN, 'reason': 'no liftoff'}
    return {k: float(getattr(j, k)) for k in METRICS} | {'reason': ''}


def design_overrides(values: dict, i: int, keys: dict) -> tuple:
    """The description overrides (``key.path=value``, YAML units, full precision) that make
    design ``i`` of ``values`` ({short name: array}) out of the base description: what a
    worker, a YAML file or a node needs to rebuild exactly the design the batch evaluated.
    ``keys``: sweep.KEYS. The F2 count is written as the integer it is; ``ei_nmm2`` is the
    EI in use, so it also makes the printed EI the one the models use (with
    ``bending_stiffness_source: derived`` the printed value would be ignored)."""
    out = tuple(f'{keys[name][0]}='
                + (str(round(float(vals[i]))) if keys[name][1] == 'f2'
                   else repr(float(vals[i])))
                for name, vals in values.items())
    if any(keys[name][1] == 'ei' for name in values):
        out += ('leaf_spring.bending_stiffness_source=printed',)
    return out


def design_points(axes, keys: dict) -> tuple:
    """(per-axis value arrays over the flattened grid, one override tuple per point)."""
    mesh = np.meshgrid(*[a[1] for a in axes], indexing='ij')
    flat = {a[0]: m.ravel() for a, m in zip(axes, mesh)}
    n = mesh[0].size
    return flat, [design_overrides(flat, i, keys) for i in range(n)]


def run_beam_sweep(description_file, base_overrides, axes, keys: dict, columns, *,  # noqa: PLR0913  (sweep's options, by keyword)
                   case: str = 'with', gravity: float = 0.0, workers=None, scheduler=None,
                   progress=None, desc=None) -> dict:
    """The grid on the executor; the same dict layout as sweep.run_sweep. The designs the
    batch's checks refuse (jumper_analysis.design.feasibility, as ``sweep --model prb``)
    get its reason and no task; the others are :func:`sweep_point` calls on the base
    description (``description_file`` with ``base_overrides``; ``desc``: that description,
    if already loaded)."""
    from jumper_analysis.design.feasibility import reasons
    if desc is None:
        desc = load_description(description_file, list(base_overrides or ()) or None)
    flat, points = design_points(axes, keys)
    reason = reasons(desc, flat, keys, case).reason
    run = np.flatnonzero(reason == '')
    calls = [(desc, points[i], case, gravity) for i in run]
    with parallel.executor(workers, scheduler) as ex:
        results = parallel.run_points(ex, sweep_point, calls, progress)
    out = {k: np.full(len(points), np.nan) for k in columns if k != 'reason'}
    for k in METRICS:
        out[k][run] = np.array([r[k] for r in results], dtype=float)
    reason[run] = [r['reason'] for r in results]
    out['reason'] = reason
    out.update(flat)
    out['shape'] = tuple(len(a[1]) for a in axes)
    return out
