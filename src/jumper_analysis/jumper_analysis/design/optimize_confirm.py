"""Second opinions on ``optimize``'s front designs (no rclpy), on the executor of ``sweep
--model beam`` (jumper_analysis.design.parallel: local processes or a Dask cluster).

* **beam**: :func:`jumper_analysis.design.beam_sweep.beam_point`, the beam model's
  paper-mode snap of the design (what ``sweep --model beam`` runs), for the ``--confirm K``
  designs spread along the front; their rank by the beam beside the PRB's.
* **twin**: :func:`twin_point`, the jump the live graph reports for the design in paper
  mode (``sim_node -p start:=paper``, the PRB): the simulator node's cycle engine run as the
  node runs it (``cycle.runner.run_paper_snap``: released at rest at the start angle, the
  description's gravity, 5 ms chunks, 20 kHz samples) and read by the analysis node's
  function (``metrics.jump.snap_jump``). It is the figure a run of the graph on the design's
  YAML is compared with; the batch's row differs from it by the gravity in the dynamics
  (``--gravity``, default 0 as in the paper's Eq. 4) and by its fixed-step RK4.
"""
from __future__ import annotations

import math
import time

import numpy as np

from jumper_analysis.design import parallel
from jumper_analysis.design.beam_sweep import METRICS, beam_point
from jumper_description.design.description import DescriptionError, load_description

#: the twin's figures (the keys of /jumper/jump that front.csv carries as twin_<key>)
TWIN_KEYS = ('transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m',
             'peak_contact_force_n')
#: the simulator node's sample rate in the dynamic phases (its default)
TWIN_RATE_HZ = 20000.0


def twin_point(description_file, overrides: tuple, case: str) -> dict:
    """TWIN_KEYS of the design's paper-mode jump as the live graph computes it, and a
    ``reason`` ('' when it landed)."""
    from jumper_analysis.metrics.jump import snap_jump
    from jumper_sim_node.cycle.engine import CycleError
    from jumper_sim_node.cycle.runner import run_paper_snap
    from jumper_sim_node.integrators.explicit import IntegrationError
    nan = dict.fromkeys(TWIN_KEYS, math.nan)
    try:
        desc = load_description(description_file, list(overrides) or None)
        res = run_paper_snap(desc, model='prb', case=case, sample_rate_hz=TWIN_RATE_HZ)
    except (DescriptionError, CycleError, IntegrationError) as exc:   # the design failed
        return {**nan, 'reason': f'{type(exc).__name__}: {exc}'.splitlines()[0]}
    if not res.completed:
        return {**nan, 'reason': res.failure or 'no landing'}
    jump = snap_jump(res.trajectory(), g=desc.environment.gravity)
    if jump is None:
        return {**nan, 'reason': 'no landing'}
    values = jump.as_dict()
    return {k: float(values[k]) for k in TWIN_KEYS} | {'reason': ''}


def beam_rank_column(objectives) -> tuple:
    """(column, sense) the beam ranks the confirmed designs by: the first objective the
    beam computes (its METRICS), else the Eq. 17 height, maximised."""
    for o in objectives:
        if o.column in METRICS:
            return o.column, o.sense
    return 'jump_height_eq17_m', 1


def confirm(description_file, base_overrides, design_overrides: list, *, beam_rows,  # noqa: PLR0913
            twin_rows, case: str, gravity: float, workers=None, scheduler=None,
            progress=None) -> dict:
    """Run the beam on ``beam_rows`` and the twin on ``twin_rows`` (indices into
    ``design_overrides``, one override tuple per front design), all on one executor.
    Returns {'beam': {row: beam_point dict}, 'twin': {row: twin_point dict},
    'wall_time_s'}."""
    base = tuple(base_overrides or ())
    calls = [(beam_point, (description_file, base + design_overrides[i], case, gravity))
             for i in beam_rows]
    calls += [(twin_point, (description_file, base + design_overrides[i], case))
              for i in twin_rows]
    t0 = time.perf_counter()
    if not calls:
        return {'beam': {}, 'twin': {}, 'wall_time_s': 0.0}
    serial = len(calls) == 1 and scheduler is None     # one design: no worker start-up
    with parallel.executor(1 if serial else workers, scheduler) as ex:
        results = parallel.run_points(ex, _call, calls, progress)
    nb = len(beam_rows)
    return {'beam': dict(zip(beam_rows, results[:nb])),
            'twin': dict(zip(twin_rows, results[nb:])),
            'wall_time_s': time.perf_counter() - t0}


def _call(fn, args):
    return fn(*args)


def beam_ranks(beam: dict, column: str, sense: int) -> dict:
    """{row: rank by the beam's ``column``} (1 = best; designs without a beam figure get
    none)."""
    rows = [r for r, res in beam.items() if np.isfinite(res[column])]
    order = sorted(rows, key=lambda r: -sense * beam[r][column])
    return {r: k + 1 for k, r in enumerate(order)}


__all__ = ['TWIN_KEYS', 'TWIN_RATE_HZ', 'beam_rank_column', 'beam_ranks', 'confirm',
           'twin_point']
