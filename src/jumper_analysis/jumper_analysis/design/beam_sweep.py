"""``sweep --model beam``: the beam model's paper-mode snap over a grid of designs, one design
point per task on a parallel executor (jumper_analysis.design.parallel: local processes by default,
a Dask cluster with ``--scheduler``; no rclpy).

Each design point is the base description (``--description`` file and ``--set`` overrides)
with the sweep axes' description keys set to the point's values (the short names of
:data:`jumper_analysis.design.sweep.KEYS`, in their YAML units), so a worker rebuilds exactly
the design the user named (:func:`design_overrides`, which optimize uses too). The metrics
are jump_metrics' on the beam model's Trajectory (the report's beam rows). A design that
cannot be built or does not lift off gets NaN and a ``reason``; it never stops the sweep.
The static columns of the PRB sweep (S1, S2, reset margin, the actuator strokes) are left
NaN here: they are the PRB model's and ``sweep --model prb`` gives them.
"""
from __future__ import annotations

import math

import numpy as np

from jumper_analysis.design import parallel
from jumper_description.design.description import DescriptionError, load_description

METRICS = ('jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s', 'vertical_ke_j')


def beam_point(description_file, overrides: tuple, case: str, gravity: float,
               mass_model: str = 'simplified') -> dict:
    """The beam snap of one design: the METRICS (NaN on failure) and a ``reason``."""
    from jumper_analysis.metrics.jump import jump_metrics
    from jumper_sim_node.models.beam.parts import BeamError
    from jumper_sim_node.models.beam.snap import simulate_beam_snap
    nan = {k: math.nan for k in METRICS}
    try:
        desc = load_description(description_file, list(overrides) or None)
        res = simulate_beam_snap(desc, case, mass_model=mass_model, gravity=gravity)
    except (DescriptionError, BeamError) as exc:    # the design, not our code, failed
        return {**nan, 'reason': f'{type(exc).__name__}: {exc}'.splitlines()[0]}
    j = jump_metrics(res.trajectory, model=f'beam-{mass_model}', case=case)
    if j is None:
        return {**nan, 'reason': 'no liftoff'}
    return {k: float(getattr(j, k)) for k in METRICS} | {'reason': ''}


def design_overrides(values: dict, i: int, keys: dict) -> tuple:
    """The description overrides (``key.path=value``, YAML units, full precision) that make
    design ``i`` of ``values`` ({short name: array}) out of the base description: what a
    worker, a YAML file or a node needs to rebuild exactly the design the batch evaluated.
    ``keys``: sweep.KEYS. The F2 count is written as the integer it is; ``ei_nmm2`` is the
    EI in use, so it also makes the printed EI the one the models use (with
    ``bending_stiffness_source: derived`` the printed value would be ignored)."""
    out = tuple(f'{keys[name][0]}='
                + (str(int(round(float(vals[i])))) if keys[name][1] == 'f2'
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


def run_beam_sweep(description_file, base_overrides, axes, keys: dict, columns, *,
                   case: str = 'with', gravity: float = 0.0, workers=None, scheduler=None,
                   progress=None) -> dict:
    """The grid on the executor; the same dict layout as sweep.run_sweep."""
    flat, points = design_points(axes, keys)
    base = tuple(base_overrides or ())
    calls = [(description_file, base + p, case, gravity) for p in points]
    with parallel.executor(workers, scheduler) as ex:
        results = parallel.run_points(ex, beam_point, calls, progress)
    out = {k: np.full(len(points), np.nan) for k in columns if k != 'reason'}
    for k in METRICS:
        out[k] = np.array([r[k] for r in results], dtype=float)
    out['reason'] = np.array([r['reason'] for r in results], dtype=object)
    out.update(flat)
    out['shape'] = tuple(len(a[1]) for a in axes)
    return out
