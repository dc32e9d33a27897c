"""The model-neutral cycle engine: phases, events, quasistatic projection, energy ledger and
sampling of the whole actuation cycle, for any StructureModel (structure_model).

Beyond the paper (Santer 2010 analyses the snap S1 -> S2 and the quasistatic reset
separately): one continuous simulation, gravity on, with the actuator fractions xi1 (F1) and
xi2 (F2) as inputs held constant over each :meth:`CycleEngine.advance` call.

Cycle and phases (``CycleEngine.phase``): S1 -> SNAPPING -> AIRBORNE -> LANDED -> S2 ->
RESETTING -> S1, the phase machine and its settle test in :mod:`jumper_sim_node.cycle.phases`.

Quasistatic: while settled in S1, S2 or RESETTING, the structure is projected onto the
equilibrium of the current fractions at each ``advance`` (the model's equilibrium_near):
no integration steps. A projection is used only if that equilibrium is within QS_MAX_SHIFT
of the current theta and at least KINK_MARGIN from a tape breakpoint; otherwise the motion
is integrated. The potential energy released by a projection (what damping would take from
the tiny oscillation a step in xi excites) is booked as ``quasistatic_relaxation``. Samples
are emitted at k / sample_rate_hz while integrated, thinned to k / quasistatic_rate_hz
while quasistatic (projected, or held in paper mode).

Integration: the model's adaptive steps in segments between events (tape breakpoints, the
actuators' slack points, liftoff, touchdown, F1 slack/taut), located by bisection on the
step's dense output. A contact event (liftoff, touchdown) also adds its own sample, off the
grid, so that the samples carry the exact liftoff and touchdown states.

Energy ledger (whole structure), closed up to integration error: strain + actuator elastic
+ kinetic + gravity = initial + actuator_work + f1_slack_exchange - dissipated -
quasistatic_relaxation - impact_loss, where dissipated sums the model's losses
(StructureModel.dissipation: damping, friction and any model-specific key), each also
booked as its own line ``<loss>_dissipated``. actuator_work is the non-conservative work of
changing fractions: at each change of (xi1, xi2) at fixed configuration, V(new) - V(old) (exact for
fractions that are piecewise constant in time, as this API holds them). f1_slack_exchange
books the F1 elastic energy that leaves with the actuator when it goes slack and comes back
when it is taut.
"""
from __future__ import annotations

import math

from jumper_description.design.description import Description
from jumper_sim_node.cycle.events import first_event
from jumper_sim_node.cycle.flights import FlightLog
from jumper_sim_node.cycle.phases import BREAKPOINTS, SETTLE_WINDOW_S, TIME_EPS, CyclePhases
from jumper_sim_node.cycle.samples import SAMPLE_FIELDS, CycleSample, new_sample
from jumper_sim_node.integrators.explicit import IntegrationError
from jumper_sim_node.models.structure import (
    ENERGY_PARTS,
    KINK_MARGIN,
    LOSS_PARTS,
    Mode,
    StructureModel,
)

PHASES = ('S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING')
MODELS = ('prb', 'beam')

RTOL = 1e-10                       # default relative tolerance of the model's integrator
QS_MAX_SHIFT = 1e-2                # rad: a projection follows a moving fraction chunk by chunk
#                                    (the reset moves theta ~3e-3 rad per 5 ms chunk)
GRID_EPS = 1e-6                    # fraction of a grid spacing that snaps a time to it
MAX_EVENTS_PER_CALL = 10000

__all__ = ['CycleEngine', 'CycleError', 'CycleSample', 'SAMPLE_FIELDS', 'PHASES', 'MODELS',
           'make_cycle']


class CycleError(RuntimeError):
    """A request the cycle cannot honour (one-line message)."""


def make_cycle(desc: Description, *, model: str = 'prb', start: str = 's1',
               case: str = 'with', sample_rate_hz: float = 20000.0,
               quasistatic_rate_hz: float = 200.0, rtol: float = RTOL) -> 'CycleEngine':
    """The cycle of ``desc`` with the structure model ``model`` ('prb' | 'beam')."""
    if case not in ('with', 'without'):
        raise ValueError(f"case must be 'with' or 'without', got {case!r}")
    if model == 'prb':
        from jumper_sim_node.models.prb.model import PrbModel
        structure = PrbModel(desc, case)
    elif model == 'beam':
        from jumper_sim_node.models.beam.model import BeamModel
        structure = BeamModel(desc, case)
    else:
        raise ValueError(f'model must be one of {MODELS}, got {model!r}')
    return CycleEngine(structure, desc, start=start, sample_rate_hz=sample_rate_hz,
                       quasistatic_rate_hz=quasistatic_rate_hz, rtol=rtol)


def _positive(name, val):
    if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0.0):
        raise ValueError(f'{name} must be a positive number, got {val!r}')
    return float(val)


class CycleEngine(CyclePhases):
    """Event-driven simulation of the whole actuation cycle of ``model``, advanced in chunks.

    ``advance(t_target, xi_f1, xi_f2)`` integrates from ``.t`` to ``t_target`` with the
    fractions held constant over the call and returns the samples on the grid (see the
    module docstring) in (t, t_target]."""

    def __init__(self, model: StructureModel, desc: Description, *, start: str = 's1',
                 sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                 rtol: float = RTOL):
        if start not in ('s1', 'paper'):
            raise ValueError(f"start must be 's1' or 'paper', got {start!r}")
        self.sample_rate_hz = _positive('sample_rate_hz', sample_rate_hz)
        self.quasistatic_rate_hz = _positive('quasistatic_rate_hz', quasistatic_rate_hz)
        ratio = self.sample_rate_hz / self.quasistatic_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError('sample_rate_hz must be an integer multiple of quasistatic_rate_hz'
                             f' (got {sample_rate_hz} and {quasistatic_rate_hz})')
        if not (isinstance(rtol, (int, float)) and 1e-13 <= rtol <= 1e-4):
            raise ValueError(f'rtol must lie in [1e-13, 1e-4], got {rtol!r}')
        self.quasistatic_ratio = int(round(ratio))
        self.rtol = float(rtol)
        self.shape_ratio = 0        # > 0: the model's outline on every shape_ratio-th sample
        self.model = model
        self.desc = desc
        self.case = model.case
        self.start = start
        s1, s2 = model.equilibrium('s1'), model.equilibrium('s2')
        if s1 is None:
            raise CycleError('no cold S1 equilibrium on the tape rising branch: the design is '
                             'not bistable')
        if s2 is None:
            raise CycleError('no cold S2 equilibrium on the post-buckled branch: the design is '
                             'not bistable')
        self._s1_state = s1
        self.theta_s1, self.theta_s2 = model.theta(s1), model.theta(s2)
        self.damping, self.damping_s1 = model.damping, model.damping_s1
        self.kinks = model.kinks
        self.lock_rotation = model.lock_rotation
        self.buckled_rotation = model.buckled_rotation
        self.restitution = desc.full_cycle.touchdown_restitution
        self.gravity = float(desc.environment.gravity)
        if not self.gravity > 0.0:
            raise CycleError(f'the cycle needs gravity > 0 (got {self.gravity:g} m/s^2): '
                             'without it a jump never comes down')
        self._m_ref = model.reference_moment
        self._strain_ref = model.energies(s1, Mode(True, False, 0.0, 0.0))['strain']
        self.reset()

    # -- state --------------------------------------------------------------------------
    def reset(self, start: str | None = None) -> None:
        """Back to the initial state (``start`` None: the constructor's)."""
        if start is not None:
            if start not in ('s1', 'paper'):
                raise ValueError(f"start must be 's1' or 'paper', got {start!r}")
            self.start = start
        self._t = 0.0
        self._y = (self._s1_state if self.start == 's1'
                   else self.model.rest_state(float(self.desc.snap.start_angle)))
        self._contact = True
        self._f1_slack = False
        self._held = self.start == 'paper'
        self._released = False
        self._qs = self.start == 's1'          # at rest on the equilibrium
        self._phase = 'S1'
        self._xi = (0.0, 0.0)
        self._h = 1e-5
        self._calm_since = 0.0 if self.start == 's1' else None
        self._buckled = False
        self._w = {'actuator_work': 0.0, 'f1_slack_exchange': 0.0,
                   'quasistatic_relaxation': 0.0, 'impact_loss': 0.0}
        self.events: list = []
        self._rows: list = []                      # samples at contact events (off the grid)
        self.phase_log: list = [('S1', 0.0)]
        self.liftoff: CycleSample | None = None     # the jump's liftoff (flights.FlightLog)
        self.touchdown: CycleSample | None = None   # the landing (after the impulse)
        self.flights: FlightLog | None = None       # the snap's flights, from its onset
        self.snap_onset_time = float('nan')
        self.buckled_time = float('nan')            # the tapes buckled (paper mode: release)
        self._e0 = self._mechanical(self._y)

    @property
    def t(self) -> float:
        return self._t

    @property
    def phase(self) -> str:
        return self._phase

    @property
    def quasistatic(self) -> bool:
        """True while held (paper mode) or projected on the equilibrium."""
        return self._held or self._qs

    @property
    def mode(self) -> Mode:
        return Mode(self._contact, self._f1_slack, self._xi[0], self._xi[1])

    @property
    def state(self) -> CycleSample:
        x = self._t * self.sample_rate_hz
        j = round(x)                       # an outline only on the grid (not at events)
        shape = self._shape_at(j, self._y) if abs(x - j) < GRID_EPS else None
        return self._sample_of(self._point(self._y), self._t, self._phase, shape)

    def release(self) -> None:
        """Paper mode: let go of the structure held at desc.snap.start_angle."""
        if self.start != 'paper':
            raise CycleError("release() applies only to start='paper' (this cycle starts "
                             f"{self.start!r}: the F1 actuator drives its snap)")
        if self._released:
            raise CycleError(f'already released at t = {self.snap_onset_time:.6f} s')
        self._held = False
        self._released = True
        self._set_slack(True)
        self._set_phase('SNAPPING')
        self.snap_onset_time = self.buckled_time = self._t
        self.flights = FlightLog(self._t, self.gravity)
        self._buckled = True
        self._calm_since = None
        self._event('release')

    # -- energies ------------------------------------------------------------------------
    def _mechanical(self, y, mode: Mode | None = None) -> float:
        e = self.model.energies(y, self.mode if mode is None else mode)
        return sum(e[k] for k in ENERGY_PARTS)

    @property
    def ledger(self) -> dict:
        """Energies of the whole structure (J) and the closure residual."""
        out = dict(self.model.energies(self._y, self.mode))
        out['mechanical'] = sum(out[k] for k in ENERGY_PARTS)
        lost = dict(self.model.dissipation(self._y))
        for key in LOSS_PARTS:
            lost.setdefault(key, 0.0)
        for key, work in lost.items():        # one line per loss, the model's keys included
            out[f'{key}_dissipated'] = float(work)
        out['dissipated'] = float(sum(lost.values()))
        out['initial_mechanical'] = self._e0
        out.update(self._w)
        w = self._w
        res = (out['mechanical'] - self._e0 - w['actuator_work'] - w['f1_slack_exchange']
               + out['dissipated'] + w['quasistatic_relaxation'] + w['impact_loss'])
        out['residual'] = res
        out['scale'] = self._strain_ref
        out['relative_residual'] = abs(res) / self._strain_ref
        return out

    # -- bookkeeping ---------------------------------------------------------------------
    def _event(self, name, **info):
        self.events.append({'name': name, 't': float(self._t), 'phase': self._phase,
                            'theta': float(self.model.theta(self._y)), **info})

    def _set_phase(self, phase, t=None):
        if phase != self._phase:
            if phase == 'S1':              # back in S1: the next snap buckles and jumps anew
                self._buckled = False
            self._phase = phase
            self.phase_log.append((phase, float(self._t if t is None else t)))

    def _set_fractions(self, xi1, xi2):
        if (xi1, xi2) == self._xi:
            return
        before = self.model.energies(self._y, self.mode)['actuator_elastic']
        self._xi = (xi1, xi2)
        after = self.model.energies(self._y, self.mode)['actuator_elastic']
        self._w['actuator_work'] += after - before

    # -- evaluation ----------------------------------------------------------------------
    def _point(self, y):
        """(sample values, inertial force, kinetic energy) of y in the current mode."""
        at_rest = self._held or (self._qs and self._contact)
        return self.model.sample_values(y, self.mode, at_rest)

    def _sample_of(self, point, t, phase, shape=None) -> CycleSample:
        vals, _, ke = point
        return new_sample((float(t), phase, bool(self._contact)) + tuple(vals)
                          + (float(self._xi[0]), float(self._xi[1]), self._f1_slack,
                             self.quasistatic, ke), shape)

    def _on_shape_grid(self, j: int) -> bool:
        """Outlines are asked for on grid index j: every ``shape_ratio``-th (0: never)."""
        return bool(self.shape_ratio) and j % self.shape_ratio == 0

    def _shape_at(self, j: int, y):
        """The model's outline of y (StructureModel.shape) on grid index j, or None."""
        return self.model.shape(y) if self._on_shape_grid(j) else None

    def _grid(self, ta, tb):
        """Integer grid indices j with ta < j / rate <= tb (a range)."""
        r = self.sample_rate_hz
        lo = math.floor(ta * r + GRID_EPS) + 1
        hi = math.floor(tb * r + GRID_EPS)
        return range(lo, max(hi + 1, lo))

    # -- the stepping API ----------------------------------------------------------------
    def advance(self, t_target: float, xi_f1: float, xi_f2: float) -> list:
        """Integrate to ``t_target`` with the fractions held; the new grid samples."""
        try:
            t_target = float(t_target)
            xi1, xi2 = float(xi_f1), float(xi_f2)
        except (TypeError, ValueError):
            raise ValueError('advance(t_target, xi_f1, xi_f2) takes numbers') from None
        if not math.isfinite(t_target):
            raise ValueError(f't_target must be finite, got {t_target}')
        if t_target < self._t - TIME_EPS:
            raise ValueError(f't_target = {t_target} s lies before the current time '
                             f'{self._t} s')
        for name, xi in (('xi_f1', xi1), ('xi_f2', xi2)):
            if not (math.isfinite(xi) and 0.0 <= xi <= 1.0):
                raise ValueError(f'{name} must lie in [0, 1], got {xi}')
        out: list = []
        self._set_fractions(xi1, xi2)
        if t_target <= self._t:
            return out
        if self._held:
            self._static(self._t, t_target, out)
            return out
        if self._qs:
            if self._project():
                self._static(self._t, t_target, out)
                return out
            self._qs = False
            self._calm_since = None
        try:
            self._integrate(t_target, out)
        except IntegrationError as exc:
            raise CycleError(str(exc)) from None
        return out

    # -- quasistatic projection ----------------------------------------------------------
    def _project(self, y=None) -> bool:
        """Project (y or the current state) on the equilibrium; book the released energy."""
        if not self._contact or self._phase not in ('S1', 'S2', 'RESETTING'):
            return False
        y = self._y if y is None else y
        new = self.model.equilibrium_near(y, self.mode, QS_MAX_SHIFT)
        if new is None:
            return False
        th = self.model.theta(new)
        if min(abs(th - r) for r in self.kinks) < KINK_MARGIN:
            return False
        if new is not y:
            self._w['quasistatic_relaxation'] += self._mechanical(y) - self._mechanical(new)
        self._y = new
        return True

    def _static(self, ta, tb, out):
        """Samples of the unchanging (held or projected) state on (ta, tb]: calm all along,
        so the classification is solved in closed form instead of point by point."""
        js = self._grid(ta, tb)
        if len(js):
            r = self.sample_rate_hz
            th = float(self.model.theta(self._y))
            self._classify(js[0] / r, th, True, 0.0, 0.0)      # starts the calm window
            t_s1 = None
            if self._phase == 'RESETTING' and th < self.lock_rotation:
                j_s1 = math.ceil((self._calm_since + SETTLE_WINDOW_S) * r - GRID_EPS)
                if j_s1 <= js[-1]:
                    t_s1 = max(j_s1, js[0]) / r
            ratio = self.quasistatic_ratio
            emit = range(-(-js[0] // ratio) * ratio, js[-1] + 1, ratio)
            if len(emit):
                point = self._point(self._y)
                phase = self._phase
                outline = None                  # the same for every sample: computed once
                for j in emit:
                    t = j / r
                    shape = None
                    if self._on_shape_grid(j):
                        outline = shape = outline or self.model.shape(self._y)
                    out.append(self._sample_of(
                        point, t, 'S1' if t_s1 is not None and t >= t_s1 - TIME_EPS else phase,
                        shape))
            if t_s1 is not None:
                self._set_phase('S1', t_s1)
        self._t = float(tb)

    # -- integration ---------------------------------------------------------------------
    def _event_values(self, y) -> dict:
        turnaround = self._phase == 'SNAPPING' and self._f1_slack
        return self.model.event_values(y, self.mode, turnaround)

    def _integrate(self, t_target, out):
        """Steps of the model between events up to t_target (samples into ``out``)."""
        n_events = 0
        model = self.model
        while self._t < t_target - TIME_EPS:
            mode = self.mode
            t, y = self._t, self._y
            h_abs = min(self._h, t_target - t)
            g_prev = self._event_values(y)
            while True:
                step = model.step(t, y, h_abs, t_target, mode, self.rtol)
                g_new = self._event_values(step.y)
                hit = first_event(step, g_prev, g_new, self._event_values, BREAKPOINTS)
                t_end = hit[1] if hit else step.t
                y_end = step(t_end) if hit else step.y
                t_qs = self._process(step, step.t_old, t_end, out)
                if t_qs is not None:
                    self._static(t_qs, t_target, out)
                    return
                if step.h_next:
                    self._h = step.h_next
                self._t, self._y = float(t_end), y_end
                if hit:
                    n_events += 1
                    if n_events > MAX_EVENTS_PER_CALL:
                        raise CycleError(f'more than {MAX_EVENTS_PER_CALL} events in one '
                                         f'advance near t = {self._t:.6f} s (chattering)')
                    self._apply(hit[0], hit[2])
                    rows, self._rows = self._rows, []
                    out.extend(r for r in rows if not out or r.t > out[-1].t)
                    break
                g_prev = g_new
                if step.t >= t_target:
                    self._t = t_target
                    return
                t, y, h_abs = step.t, step.y, step.h_next
        self._t = max(self._t, t_target)

    def _process(self, step, ta, tb, out):
        """Samples and settle checks on the grid in (ta, tb]; the time of a quasistatic
        entry (the state is then projected) or None."""
        r = self.sample_rate_hz
        contact = self._contact
        for j in self._grid(ta, tb):
            t = j / r
            y = step(t)
            point = self._point(y)
            vals = point[0]
            settled = self._classify(t, vals[0], contact, point[1], vals[1])
            out.append(self._sample_of(point, t, self._phase, self._shape_at(j, y)))
            if settled and self._phase in ('S1', 'S2', 'RESETTING') and self._project(y):
                self._qs = True
                self._t = t
                return t
        return None
