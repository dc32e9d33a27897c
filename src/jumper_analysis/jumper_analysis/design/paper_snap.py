"""The paper's snap with gravity on the cycle engine, to its landing, analysed as the live
graph analyses it (no rclpy): the main flight beside the paper's first liftoff.

``main_flight(desc, model, case)`` runs ``jumper_sim_node.cycle.runner.run_paper_snap``
(held at the snap start angle, released, F1 slack, gravity on) and reads its samples with
``snap_jump`` (the jump of jumper_sim_node.cycle.flights: the snap's flight with the
highest centre-of-mass apex) and ``jump_metrics`` (the paper's: the first vanishing of the
foot reaction). The report's twin rows carry both; where they differ, a precursor hop came
first.
"""
from __future__ import annotations

from jumper_description.design.description import Description

DEFAULT_RATE_HZ = 20000.0
KEYS = ('vertical_ke_j', 'jump_height_eq17_m', 'jump_height_com_m', 'transition_time_s')
FLIGHT_KEYS = ('com_rise_m', 'precursor_flights', 'precursor_largest_rise_m', 'warning')


class PaperSnapError(ValueError):
    """The paper-mode snap did not land (one line)."""


def main_flight(desc: Description, model: str, case: str,
                sample_rate_hz: float = DEFAULT_RATE_HZ) -> dict:
    """{the jump's KEYS and FLIGHT_KEYS, 'paper_liftoff': {KEYS}, 'differs': bool}."""
    from jumper_analysis.metrics.jump import jump_metrics, snap_jump
    from jumper_sim_node.cycle.runner import run_paper_snap
    g = desc.environment.gravity
    res = run_paper_snap(desc, model=model, case=case, sample_rate_hz=sample_rate_hz)
    if not res.completed:
        raise PaperSnapError(f'{model} paper-mode snap, {case} reset actuation: '
                             f'{res.failure or "no landing"}')
    traj = res.trajectory()
    j, p = snap_jump(traj, g=g), jump_metrics(traj, g=g)
    out = {k: getattr(j, k) for k in KEYS + FLIGHT_KEYS}
    out['paper_liftoff'] = {k: getattr(p, k) for k in KEYS}
    out['differs'] = bool(j.liftoff_time_s != p.liftoff_time_s)
    return out
