"""The full actuation cycle of the pseudo-rigid-body (PRB) model and its built-in schedule.

:class:`PrbCycle` is the model-neutral :class:`jumper_sim_node.cycle_engine.CycleEngine`
running :class:`jumper_sim_node.prb_model.PrbModel` (phases, events, ledger: see
cycle_engine; equations, damping and impact law: see prb_model). :func:`run_full_cycle`
runs the whole cycle with a built-in actuation schedule.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from jumper_actuation import niti
from jumper_description.description import Description

from .cycle_engine import GRID_EPS, PHASES, RTOL, CycleEngine, CycleError
from .cycle_samples import CycleSample, history_trajectory, sample_arrays, samples_to_trajectory
from .prb_equilibria import equilibrium_angle
from .prb_model import PrbModel
from .trajectory import Trajectory, com_ballistic_height, eq17_height

__all__ = ['PHASES', 'CycleError', 'CycleSample', 'PrbCycle', 'CycleResult', 'run_full_cycle',
           'samples_to_trajectory']


class PrbCycle(CycleEngine):
    """The cycle engine on the PRB model of ``desc`` (``case`` 'with' | 'without')."""

    def __init__(self, desc: Description, *, start: str = 's1', case: str = 'with',
                 sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                 rtol: float = RTOL):
        """``rtol``: DOP853 relative tolerance. In 1 ms calls the call, not the tolerance,
        bounds most steps (1.20 steps/ms at 1e-10, 1.07 at 1e-8 over snap, flight and 1 s of
        landing), so the default costs little."""
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        super().__init__(PrbModel(desc, case), desc, start=start,
                         sample_rate_hz=sample_rate_hz,
                         quasistatic_rate_hz=quasistatic_rate_hz, rtol=rtol)


@dataclass
class CycleResult:
    """The whole cycle: time history (arrays of every CycleSample field), phases, jump,
    ledger, and whether it completed."""

    desc: Description
    case: str
    history: dict
    phases: list                 # [(phase, t_enter)]
    events: list
    jump: dict
    ledger: dict
    ledger_history: dict         # arrays at the chunk ends: t, residual, relative_residual
    schedule: dict               # times of the stages of the built-in actuation
    equilibria: dict             # rad
    completed: bool
    failure: str | None = None
    wall_time_s: float = float('nan')
    extra: dict = field(default_factory=dict)

    @property
    def phase_sequence(self) -> list:
        return [p for p, _ in self.phases]

    def trajectory(self) -> Trajectory:
        return history_trajectory(self.history, self.desc, 'prb', self.case,
                           self.jump.get('snap_onset_time', 0.0),
                           self.jump.get('liftoff_time', float('nan')))


def run_full_cycle(desc: Description, *, case: str = 'with', heat_f1_at: float = 0.1,
                   f2_heat_below: float = 0.05, f2_cool_to: float = 0.01,
                   max_time: float = 80.0, stage_timeout_tau: float = 8.0,
                   sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                   dynamic_chunk_s: float = 5e-3) -> CycleResult:
    """The whole cycle with a built-in actuation schedule.

    Heat F1 from ``heat_f1_at`` until S2 is reached; cool F1; once xi1 < ``f2_heat_below``
    heat F2 until the structure is back in S1; cool F2 until xi2 < ``f2_cool_to`` with the
    structure settled. Fractions follow jumper_actuation.niti.advance_fraction with the
    description's time constants; each ``advance`` chunk (``dynamic_chunk_s`` while the
    motion is integrated, 1 / quasistatic_rate_hz while quasistatic) holds the fraction of
    the chunk's midpoint. A stage that does not finish within ``stage_timeout_tau`` heating
    time constants (or the whole run past ``max_time``) ends the run with
    ``completed=False`` and a one-line ``failure``."""
    import time as _time
    wall0 = _time.perf_counter()
    cyc = PrbCycle(desc, start='s1', case=case, sample_rate_hz=sample_rate_hz,
                   quasistatic_rate_hz=quasistatic_rate_hz)
    spring = desc.actuation.niti
    rate = cyc.sample_rate_hz
    n_dyn = max(1, int(round(dynamic_chunk_s * rate)))
    n_qs = cyc.quasistatic_ratio
    j = 0
    xi1 = xi2 = 0.0
    stage = 'wait'
    stage_t = 0.0
    schedule = {}
    failure = None
    samples = [cyc.state]
    lh = {'t': [], 'residual': [], 'relative_residual': [], 'mechanical': [],
          'actuator_work': [], 'damping_dissipated': [], 'impact_loss': []}
    timeout = stage_timeout_tau * spring.heating_time_constant
    j_heat = int(math.ceil(heat_f1_at * rate - GRID_EPS))
    while True:
        n = n_qs if cyc.quasistatic else n_dyn
        if stage == 'wait':
            if j >= j_heat:
                stage, stage_t = 'heat_f1', cyc.t
                schedule['heat_f1'] = cyc.t
            else:
                n = min(n, j_heat - j)
        heat1 = stage == 'heat_f1'
        heat2 = stage == 'heat_f2'
        t_next = (j + n) / rate
        dt = t_next - cyc.t
        mid1 = niti.advance_fraction(xi1, heat1, 0.5 * dt, spring)
        mid2 = niti.advance_fraction(xi2, heat2, 0.5 * dt, spring)
        samples.extend(cyc.advance(t_next, mid1, mid2))
        xi1 = niti.advance_fraction(xi1, heat1, dt, spring)
        xi2 = niti.advance_fraction(xi2, heat2, dt, spring)
        j += n
        led = cyc.ledger
        for key in lh:
            lh[key].append(cyc.t if key == 't' else led[key])
        ph = cyc.phase
        if stage == 'heat_f1':
            if ph == 'S2':
                stage, stage_t = 'cool_f1', cyc.t
                schedule['cool_f1'] = cyc.t
            elif ph == 'S1' and cyc.t - stage_t > timeout:
                th = math.degrees(cyc.state.theta)
                failure = (f'F1 heating did not snap the structure: after {cyc.t - stage_t:.2f}'
                           f' s of heating (xi1 = {xi1:.4f}) theta stays at {th:.3f} deg, '
                           f'below the tape peak {math.degrees(cyc.lock_rotation):.3f} deg')
        elif stage == 'cool_f1':
            if xi1 < f2_heat_below:
                stage, stage_t = 'heat_f2', cyc.t
                schedule['heat_f2'] = cyc.t
        elif stage == 'heat_f2':
            if ph == 'S1':
                stage, stage_t = 'cool_f2', cyc.t
                schedule['cool_f2'] = cyc.t
            elif cyc.t - stage_t > timeout:
                th = math.degrees(cyc.state.theta)
                failure = (f'F2 heating did not reset the structure: after {cyc.t - stage_t:.2f}'
                           f' s of heating (xi2 = {xi2:.4f}) theta is {th:.3f} deg in phase '
                           f'{ph}')
        elif stage == 'cool_f2':
            if xi2 < f2_cool_to and cyc.quasistatic and ph == 'S1':
                schedule['end'] = cyc.t
                break
        if failure is None and cyc.t > max_time:
            failure = f'the cycle did not finish within max_time = {max_time} s (stage {stage})'
        if failure is not None:
            schedule['end'] = cyc.t
            break
    h = sample_arrays(samples)
    jump = _jump_metrics(cyc, h, desc)
    p0 = cyc.model.params
    final = cyc.state
    eq_end = equilibrium_angle(p0, 's1', final.xi1, final.xi2)
    s2_entry = [t for p, t in cyc.phase_log if p == 'S2']
    eqs = {'theta_s1': cyc.theta_s1, 'theta_s2': cyc.theta_s2, 'theta_end': final.theta,
           'theta_eq_end': eq_end}
    if s2_entry:
        i = int(np.searchsorted(h['t'], s2_entry[0]))
        i = min(i, len(h['t']) - 1)
        eqs['theta_at_s2_entry'] = float(h['theta'][i])
        eqs['theta_eq_at_s2_entry'] = equilibrium_angle(p0, 's2', float(h['xi1'][i]),
                                                        float(h['xi2'][i]))
    if 'heat_f2' in schedule:
        i = min(int(np.searchsorted(h['t'], schedule['heat_f2'])), len(h['t']) - 1)
        eqs['theta_before_reset'] = float(h['theta'][i])
        eqs['theta_eq_before_reset'] = equilibrium_angle(p0, 's2', float(h['xi1'][i]), 0.0)
    return CycleResult(desc=desc, case=case, history=h, phases=list(cyc.phase_log),
                       events=list(cyc.events), jump=jump, ledger=cyc.ledger,
                       ledger_history={k: np.asarray(v) for k, v in lh.items()},
                       schedule=schedule, equilibria=eqs, completed=failure is None,
                       failure=failure, wall_time_s=_time.perf_counter() - wall0,
                       extra={'damping': cyc.damping,
                              'snapped': math.isfinite(cyc.snap_onset_time)})


def _jump_metrics(cyc: PrbCycle, h: dict, desc: Description) -> dict:
    g = desc.environment.gravity
    m4 = 4.0 * desc.masses.lumped
    out = {'snap_onset_time': cyc.snap_onset_time, 'jumped': cyc.liftoff is not None}
    if cyc.liftoff is None:
        return out
    lo = cyc.liftoff
    out.update({
        'liftoff_time': lo.t, 'transition_time': lo.t - cyc.snap_onset_time,
        'ke_vertical': lo.ke_vertical, 'eq17_height': eq17_height(lo.ke_vertical, m4, g),
        'v_com': lo.v_com, 'com_ballistic_height': com_ballistic_height(lo.v_com, g),
        'theta_liftoff': lo.theta,
    })
    air = h['phase'] == 'AIRBORNE'
    if np.any(air):
        out['apex_foot_height'] = float(np.max(h['z'][air]))
        out['com_rise'] = float(np.max(h['z_com'][air]) - lo.z_com)
    if cyc.touchdown is not None:
        out['touchdown_time'] = cyc.touchdown.t
        out['flight_time'] = cyc.touchdown.t - lo.t
        td = [e for e in cyc.events if e['name'] == 'touchdown']
        out['impact_loss'] = td[0]['impact_loss'] if td else float('nan')
    return out
