"""The deterministic coupling of the structure model and the SMA heaters (pure: no rclpy).

One :class:`CycleRunner` advances a cycle model (``cycle.engine.make_cycle``: the PRB or
the beam structure on the model-neutral engine) in **chunks** whose ends are a pure
function of the model's state and the heaters' thermal states, never of wall time, message
latency or CPU load:

* all chunk ends lie on the sample grid k / sample_rate_hz (integer k), counted on the
  node's time axis (``reset`` keeps it: the model restarts at 0, the axis goes on);
* dynamic phases (model not quasistatic): ``dynamic_chunk_s`` (5 ms);
* quasistatic phases: as long as every heater's fraction moves by at most
  ``max_fraction_step`` over the chunk (its rate at the chunk start is the largest, the law
  is monotonic), in multiples of 1 / quasistatic_rate_hz (one 200 Hz step at least), at most
  ``max_quasistatic_chunk_s``. The default step (1e-9) keeps every chunk of a moving
  fraction at 5 ms, the schedule the full-cycle figures were pinned with; a structure at
  rest with every heater off and cold takes the big 0.25 s steps;
* optionally a chunk also ends where a cooling fraction crosses one of ``watch_fractions``
  (located by the law's inverse, rounded up to the grid); and at a ``limit`` the caller
  gives (a hold point).

Over a chunk [a, b] the model sees each fraction held at its value at the midpoint
(a + b) / 2 by the exact law (``heater.ThermalState.at``); the half model's one F2 is the
mean of F2 left and right. Heating commands take effect at a chunk end: ``command`` (the
runner switches the state itself, as ``run_full_cycle`` does) or ``set_thermal`` (a
driver's published state, as the simulator node does); both give the same floats.

:func:`run_full_cycle` drives the same runner with the real state machine
``jumper_actuation.sequencing.sequencer.Sequencer`` (snap, cooling, reset, cooling),
deciding at every chunk end, which is what the node graph does through the simulator's sync points
(docs/coupling.md). So the graph's result equals run_full_cycle's for the same command
times.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from jumper_actuation.laws.heater import ThermalState, TimeConstants
from jumper_actuation.sequencing.sequencer import (
    COOLING_F2,
    DRIVERS,
    F2,
    FAULT,
    READY_S1,
    READY_S2,
    Sequencer,
    SequencerConfig,
)
from jumper_description.design.description import Description
from jumper_sim_node.cycle.engine import make_cycle
from jumper_sim_node.cycle.samples import history_trajectory, sample_arrays
from jumper_sim_node.models.trajectory import Trajectory, com_ballistic_height, eq17_height

DYNAMIC_CHUNK_S = 5e-3
MAX_QUASISTATIC_CHUNK_S = 0.25
MAX_FRACTION_STEP = 1e-9
WATCH_FRACTIONS = ()
GRID_EPS = 1e-6


class CycleRunner:
    """A cycle model, the three heaters' thermal states and the deterministic chunking."""

    def __init__(self, cycle, time_constants: TimeConstants, *,
                 dynamic_chunk_s: float = DYNAMIC_CHUNK_S,
                 max_quasistatic_chunk_s: float = MAX_QUASISTATIC_CHUNK_S,
                 max_fraction_step: float = MAX_FRACTION_STEP,
                 watch_fractions=WATCH_FRACTIONS):
        self.cycle = cycle
        self.tc = time_constants
        self.rate = float(cycle.sample_rate_hz)
        self.n_qs = round(self.rate / cycle.quasistatic_rate_hz)
        self.n_dyn = max(1, round(dynamic_chunk_s * self.rate))
        self.n_max = max(self.n_qs, round(max_quasistatic_chunk_s * self.rate)
                         // self.n_qs * self.n_qs)
        self.max_step = float(max_fraction_step)
        self.watch = tuple(float(x) for x in watch_fractions)
        self.thermal = {d: ThermalState() for d in DRIVERS}
        self.j0 = 0                       # grid index of the model's t = 0 on the node axis
        self.j = 0                        # grid index of the model's time
        self._log_seen = len(cycle.phase_log)

    # -- time ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Node time of the model's state (s)."""
        return (self.j0 + self.j) / self.rate

    def time_of(self, j_abs: int) -> float:
        return j_abs / self.rate

    @property
    def j_abs(self) -> int:
        return self.j0 + self.j

    def grid_index(self, t: float) -> int:
        """The first grid index at or after node time t."""
        return math.ceil(t * self.rate - GRID_EPS)

    def reset(self, start: str | None = None) -> None:
        """Restart the model at the current node time (the time axis never goes back)."""
        self.j0 += self.j
        self.j = 0
        self.cycle.reset(start)
        self._log_seen = len(self.cycle.phase_log)

    # -- heaters ---------------------------------------------------------------------------
    def fraction(self, driver: str, t: float) -> float:
        return self.thermal[driver].at(t, self.tc)

    def fractions(self, t: float) -> tuple:
        """(xi_f1, xi_f2) the model sees at node time t: F2 = mean of left and right."""
        return (self.fraction('f1', t),
                0.5 * (self.fraction('f2_left', t) + self.fraction('f2_right', t)))

    def command(self, driver: str, heating: bool) -> ThermalState:
        """Switch a heater at the current time (what a driver does on a command)."""
        state = self.thermal[driver].switched(self.t, heating, self.tc)
        self.thermal[driver] = state
        return state

    def set_thermal(self, driver: str, state: ThermalState) -> None:
        """A driver's published state; it must not lie in the future of the model."""
        if state.t0 > self.t + 0.5 / self.rate:
            raise ValueError(f'{driver} state at t = {state.t0:.9f} s lies in the future '
                             f'of the simulation ({self.t:.9f} s)')
        self.thermal[driver] = state

    def heating(self) -> dict:
        return {d: s.heating for d, s in self.thermal.items()}

    def _crossings(self):
        """The sim times after now at which a cooling fraction crosses a watched threshold
        (the thresholds are cooling thresholds: a heating fraction has none)."""
        t = self.t
        for s in self.thermal.values():
            if not s.heating:
                for x in self.watch:
                    tx = s.time_to_reach(x, self.tc)
                    if t < tx < math.inf:
                        yield tx

    def crossing_ahead(self) -> bool:
        """Whether a cooling fraction will still cross one of the watched thresholds (a chunk
        end the sequencer decides at): the cooling is not over, however slowly it moves."""
        return any(True for _ in self._crossings())

    # -- chunking --------------------------------------------------------------------------
    def next_chunk_end(self, limit: int | None = None) -> int:
        """Grid index of the end of the next chunk (> j_abs)."""
        j = self.j_abs
        t = self.t
        if self.cycle.quasistatic:
            rate = max(abs(s.rate(t, self.tc)) if s.t0 <= t else 0.0
                       for s in self.thermal.values())
            n = self.n_max
            # a fraction that has all but settled (rate ~1e-323 long after a switch) makes the
            # quotient infinite: then the longest chunk is the answer
            chunks = self.max_step / rate * self.rate / self.n_qs if rate > 0.0 else math.inf
            if chunks < self.n_max / self.n_qs:
                n = min(self.n_max, max(1, math.floor(chunks)) * self.n_qs)
        else:
            n = self.n_dyn
        end = j + n
        t_end = end / self.rate
        for tx in self._crossings():
            if tx < t_end:
                end = min(end, max(j + 1, self.grid_index(tx)))
        if limit is not None and j < limit < end:
            end = limit
        return end

    def step(self, end: int | None = None) -> tuple:
        """Advance one chunk (to grid index ``end``, default :meth:`next_chunk_end`).
        Returns (samples, phases): the model's samples and the phases entered in it."""
        if end is None:
            end = self.next_chunk_end()
        if end <= self.j_abs:
            raise ValueError(f'chunk end {end} is not after the current index {self.j_abs}')
        ta, tb = self.t, end / self.rate
        xi1, xi2 = self.fractions(0.5 * (ta + tb))
        samples = self.cycle.advance((end - self.j0) / self.rate, xi1, xi2)
        self.j = end - self.j0
        log = self.cycle.phase_log
        phases = [p for p, _ in log[self._log_seen:]]
        self._log_seen = len(log)
        return samples, phases


# ------------------------------------------------------------------------------------------
# The whole run
# ------------------------------------------------------------------------------------------
@dataclass
class CycleResult:
    """The whole cycle: time history (arrays of every sample field), phases, jump,
    ledger, and whether it completed."""

    desc: Description
    case: str
    history: dict
    phases: list                 # [(phase, t_enter)]
    events: list
    jump: dict
    ledger: dict
    ledger_history: dict         # arrays at the chunk ends: t, residual, relative_residual
    schedule: dict               # times of the stages of the actuation
    equilibria: dict             # rad
    completed: bool
    failure: str | None = None
    wall_time_s: float = float('nan')
    extra: dict = field(default_factory=dict)
    model: str = 'prb'

    @property
    def phase_sequence(self) -> list:
        return [p for p, _ in self.phases]

    def trajectory(self) -> Trajectory:
        return history_trajectory(self.history, self.desc, self.model, self.case,
                                  self.jump.get('snap_onset_time', 0.0),
                                  self.jump.get('liftoff_time', float('nan')),
                                  self.jump.get('buckled_time', float('nan')))


LEDGER_KEYS = ('residual', 'relative_residual', 'mechanical', 'actuator_work',
               'damping_dissipated', 'impact_loss')


class _Schedule:
    """run_full_cycle's operator: the real Sequencer, asked at every chunk end."""

    def __init__(self, runner: CycleRunner, *, heat_at: int, cool_fraction: float,
                 cool_to: float, timeout: float, max_time: float):
        self.runner = runner
        self.seq = Sequencer(SequencerConfig(
            mode='s1', snap_timeout_s=max_time, reset_timeout_s=timeout,
            cool_timeout_s=max_time, cool_fraction=cool_fraction, driver_timeout_s=math.inf))
        for d in DRIVERS:
            self.seq.heartbeat(d, 0.0, 0.0)
        self.seq.set_phase(runner.cycle.phase)
        self.seq.tick(0.0, 0.0)
        self.heat_at = heat_at
        self.cool_to = cool_to
        self.timeout = timeout
        self.max_time = max_time
        self.schedule = {}
        self.failure = None
        self.done = False

    def _apply(self, commands) -> None:
        r = self.runner
        for c in commands:
            if c.kind != 'set_heating':
                raise ValueError(f'run_full_cycle cannot execute {c.kind!r}')
            if r.thermal[c.target].heating != c.value:
                r.command(c.target, c.value)
                key = {('f1', True): 'heat_f1', ('f1', False): 'cool_f1',
                       ('f2_left', True): 'heat_f2', ('f2_left', False): 'cool_f2'}.get(
                           (c.target, c.value))
                if key is not None:
                    self.schedule.setdefault(key, r.t)

    def limit(self):
        return self.heat_at if self.seq.state == READY_S1 and 'heat_f1' not in \
            self.schedule else None

    def after_chunk(self, phases) -> None:
        r, seq = self.runner, self.seq
        t = r.t
        for ph in phases:
            self._apply(seq.set_phase(ph))
        for d in DRIVERS:
            self._apply(seq.fraction(d, r.fraction(d, t)))
        self._apply(seq.tick(t, t))
        if seq.state == READY_S1 and 'heat_f1' not in self.schedule and r.j_abs >= \
                self.heat_at:
            self._apply(seq.request_snap().commands)
        elif seq.state == READY_S2 and 'heat_f2' not in self.schedule:
            self._apply(seq.request_reset().commands)
        self._check(t)

    def _check(self, t) -> None:
        r, seq = self.runner, self.seq
        cyc = r.cycle
        heat = self.schedule.get('heat_f1')
        if heat is not None and cyc.phase == 'S1' and 'cool_f1' not in self.schedule \
                and t - heat > self.timeout:
            th = math.degrees(cyc.state.theta)
            self.failure = (f'F1 heating did not snap the structure: after {t - heat:.2f} s of '
                            f'heating (xi1 = {r.fraction("f1", t):.4f}) theta stays at '
                            f'{th:.3f} deg, below the tape peak '
                            f'{math.degrees(cyc.lock_rotation):.3f} deg')
        elif seq.state == FAULT:
            if seq.reason.startswith('reset timed out'):
                self.failure = (f'F2 heating did not reset the structure: after '
                                f'{self.timeout:.2f} s of heating (xi2 = '
                                f'{r.fraction("f2_left", t):.4f}) theta is '
                                f'{math.degrees(cyc.state.theta):.3f} deg in phase '
                                f'{cyc.phase}')
            else:
                self.failure = f'sequencer FAULT: {seq.reason}'
        elif seq.state in (COOLING_F2, READY_S1) and 'cool_f2' in self.schedule and \
                all(r.fraction(d, t) < self.cool_to for d in F2) and cyc.quasistatic \
                and cyc.phase == 'S1':
            self.done = True
        elif t > self.max_time:
            self.failure = (f'the cycle did not finish within max_time = {self.max_time} s '
                            f'(sequencer {seq.state})')
        if self.done or self.failure is not None:
            self.schedule['end'] = t


def run_full_cycle(desc: Description, *, case: str = 'with', heat_f1_at: float = 0.1,  # noqa: PLR0913  (the protocol's options, by keyword with defaults)
                   f2_heat_below: float = 0.05, f2_cool_to: float = 0.01,
                   max_time: float = 80.0, stage_timeout_tau: float = 20.0,
                   sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                   dynamic_chunk_s: float = DYNAMIC_CHUNK_S, model: str = 'prb',
                   max_quasistatic_chunk_s: float = MAX_QUASISTATIC_CHUNK_S,
                   max_fraction_step: float = MAX_FRACTION_STEP,
                   stop_at_phase: str | None = None,
                   watch_fractions=WATCH_FRACTIONS, cycle=None) -> CycleResult:
    """The whole cycle, operated by the real ``Sequencer`` at every chunk end.

    The snap is requested at ``heat_f1_at`` (rounded up to the sample grid: heat F1 until
    S2; F1 off); the reset is requested as soon as the sequencer is READY_S2 (F1 below
    ``f2_heat_below``, its cool_fraction: heat F2 until S1; F2 off); the run ends once both
    F2 are below ``f2_cool_to`` with the structure quasistatic in S1. A stage that does not
    finish (F1 heating that does not snap within ``stage_timeout_tau`` heating time
    constants, F2 heating that does not bring it back to S1 within as long: 10 s by default;
    any sequencer FAULT, or the run past ``max_time``) ends the run with ``completed=False``
    and a one-line ``failure``. ``stop_at_phase`` ends the run (``completed=False``, no
    failure) at the end of the chunk that enters that phase (e.g. 'LANDED': the jump is
    known). ``cycle``: a CycleEngine built by the caller (a model with
    its own options, e.g. BeamModel(circular=True)), started in S1; it replaces ``model``,
    ``case`` and the two rates."""
    wall0 = time.perf_counter()
    if cycle is None:
        cyc = make_cycle(desc, model=model, start='s1', case=case,
                         sample_rate_hz=sample_rate_hz, quasistatic_rate_hz=quasistatic_rate_hz)
    elif cycle.start != 's1' or cycle.t != 0.0:
        raise ValueError('run_full_cycle(cycle=...) needs a fresh engine started in S1')
    else:
        cyc, model, case = cycle, cycle.model.name, cycle.case
    runner = CycleRunner(cyc, TimeConstants.of(desc.actuation.niti),
                         dynamic_chunk_s=dynamic_chunk_s,
                         max_quasistatic_chunk_s=max_quasistatic_chunk_s,
                         max_fraction_step=max_fraction_step,
                         watch_fractions=watch_fractions)
    op = _Schedule(runner, heat_at=runner.grid_index(heat_f1_at), cool_fraction=f2_heat_below,
                   cool_to=f2_cool_to, timeout=stage_timeout_tau *
                   desc.actuation.niti.heating_time_constant, max_time=max_time)
    samples = [cyc.state]
    lh = {k: [] for k in ('t',) + LEDGER_KEYS}
    op.after_chunk([])                     # the decisions at t = 0
    while not op.done and op.failure is None:
        chunk, phases = runner.step(runner.next_chunk_end(op.limit()))
        samples.extend(chunk)
        led = cyc.ledger
        lh['t'].append(runner.t)
        for key in LEDGER_KEYS:
            lh[key].append(led[key])
        op.after_chunk(phases)
        if stop_at_phase in phases:
            op.schedule['end'] = runner.t
            break
    h = sample_arrays(samples)
    return CycleResult(desc=desc, case=case, history=h, phases=list(cyc.phase_log),
                       events=list(cyc.events), jump=jump_metrics_of(cyc, h, desc),
                       ledger=cyc.ledger,
                       ledger_history={k: np.asarray(v) for k, v in lh.items()},
                       schedule=op.schedule, equilibria=_equilibria(cyc, h, desc, case,
                                                                    op.schedule, model),
                       completed=op.done, failure=op.failure,
                       wall_time_s=time.perf_counter() - wall0,
                       extra={'damping': cyc.damping, 'damping_s1': cyc.damping_s1,
                              'snapped': math.isfinite(cyc.snap_onset_time),
                              'chunks': len(lh['t']), 'sequencer': op.seq.history},
                       model=model)


def run_paper_snap(desc: Description, *, model: str = 'prb', case: str = 'with',
                   sample_rate_hz: float = 20000.0, hold_s: float = 1e-3,
                   max_time: float = 5.0) -> CycleResult:
    """The paper's snap on the cycle engine, with the description's gravity, to its landing:
    held at ``desc.snap.start_angle`` for ``hold_s``, released (F1 slack, the fractions 0),
    run in the simulator's 5 ms chunks until LANDED (the jump is known; ``completed``) or
    S2 without a landing, at most ``max_time`` s (``failure``). What the simulator node
    does with ``start:=paper`` and /jumper/sim/release, without the graph."""
    wall0 = time.perf_counter()
    cyc = make_cycle(desc, model=model, start='paper', case=case,
                     sample_rate_hz=sample_rate_hz)
    samples = [cyc.state] + cyc.advance(hold_s, 0.0, 0.0)
    cyc.release()
    t, failure = hold_s, None
    while cyc.phase not in ('LANDED', 'S2'):
        if t > max_time:
            failure = f'no landing within {max_time:g} s of the release (phase {cyc.phase})'
            break
        t += DYNAMIC_CHUNK_S
        samples += cyc.advance(t, 0.0, 0.0)
    h = sample_arrays(samples)
    return CycleResult(desc=desc, case=case, history=h, phases=list(cyc.phase_log),
                       events=list(cyc.events), jump=jump_metrics_of(cyc, h, desc),
                       ledger=cyc.ledger, ledger_history={}, schedule={'release': hold_s},
                       equilibria={}, completed=cyc.phase == 'LANDED', failure=failure,
                       wall_time_s=time.perf_counter() - wall0, model=model)


def _equilibria(cyc, h: dict, desc: Description, case: str, schedule: dict,
                model: str) -> dict:
    eqs = {'theta_s1': cyc.theta_s1, 'theta_s2': cyc.theta_s2, 'theta_end': cyc.state.theta}
    if model != 'prb':
        return eqs
    from jumper_sim_node.models.prb.dynamics import PrbParameters
    from jumper_sim_node.models.prb.equilibria import equilibrium_angle
    p0 = PrbParameters.from_description(desc, case=case)
    final = cyc.state
    eqs['theta_eq_end'] = equilibrium_angle(p0, 's1', final.xi1, final.xi2)
    s2_entry = [t for p, t in cyc.phase_log if p == 'S2']
    last = len(h['t']) - 1
    if s2_entry:
        i = min(int(np.searchsorted(h['t'], s2_entry[0])), last)
        eqs['theta_at_s2_entry'] = float(h['theta'][i])
        eqs['theta_eq_at_s2_entry'] = equilibrium_angle(p0, 's2', float(h['xi1'][i]),
                                                        float(h['xi2'][i]))
    if 'heat_f2' in schedule:
        i = min(int(np.searchsorted(h['t'], schedule['heat_f2'])), last)
        eqs['theta_before_reset'] = float(h['theta'][i])
        eqs['theta_eq_before_reset'] = equilibrium_angle(p0, 's2', float(h['xi1'][i]), 0.0)
    return eqs


def jump_metrics_of(cyc, h: dict, desc: Description) -> dict:
    """The jump of a cycle (flights.FlightLog's, the definition the analysis shares) from
    its event-located liftoff and landing samples, with the snap's precursor flights and
    later bouts."""
    g = desc.environment.gravity
    m4 = 4.0 * desc.masses.lumped
    out = {'snap_onset_time': cyc.snap_onset_time, 'buckled_time': cyc.buckled_time,
           'jumped': cyc.liftoff is not None, 'landed': cyc.touchdown is not None}
    log = cyc.flights
    if log is not None:
        out.update(log.summary())
    if cyc.liftoff is None:
        return out
    lo = cyc.liftoff
    out.update({
        'liftoff_time': lo.t, 'transition_time': lo.t - cyc.snap_onset_time,
        'ke_vertical': lo.ke_vertical, 'eq17_height': eq17_height(lo.ke_vertical, m4, g),
        'v_com': lo.v_com, 'com_ballistic_height': com_ballistic_height(lo.v_com, g),
        'theta_liftoff': lo.theta,
    })
    td = cyc.touchdown
    air = (h['t'] >= lo.t) & (h['t'] <= (td.t if td is not None else math.inf))
    if np.any(air):
        out['apex_foot_height'] = float(np.max(h['z'][air]))
        out['com_rise'] = float(np.max(h['z_com'][air]) - lo.z_com)
    if td is not None:
        out['touchdown_time'] = td.t
        out['flight_time'] = td.t - lo.t
        out['impact_loss'] = next(e['impact_loss'] for e in cyc.events
                                  if e['name'] == 'touchdown' and e['landing'])
    return out
