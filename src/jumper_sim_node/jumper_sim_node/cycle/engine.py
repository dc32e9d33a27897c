"""The model-neutral cycle engine: phases, events, quasistatic projection, energy ledger and
sampling of the whole actuation cycle, for any StructureModel (models.structure).

Beyond the paper (Santer 2010 analyses the snap S1 -> S2 and the quasistatic reset
separately): one continuous simulation, gravity on, with the actuator fractions xi1 (F1) and
xi2 (F2) as inputs held constant over each :meth:`CycleEngine.advance` call.

Cycle and phases (``CycleEngine.phase``): S1 -> SNAPPING -> AIRBORNE -> LANDED -> S2 ->
RESETTING -> S1, the phase machine and its settle test in :mod:`jumper_sim_node.cycle.phases`
(a :class:`~jumper_sim_node.cycle.phases.PhaseMachine` object of the engine).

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

Energy ledger (whole structure), closed up to integration error: an
:class:`~jumper_sim_node.cycle.ledger.EnergyLedger` object (its lines: cycle.ledger).
"""
from __future__ import annotations

import math
from operator import attrgetter

from jumper_actuation.protocol.phases import PHASES
from jumper_description.design.description import Description
from jumper_sim_node.cycle.events import first_event
from jumper_sim_node.cycle.ledger import EnergyLedger, mechanical_energy
from jumper_sim_node.cycle.phases import BREAKPOINTS, SETTLE_WINDOW_S, TIME_EPS, PhaseMachine
from jumper_sim_node.cycle.samples import SAMPLE_FIELDS, CycleSample, Outline, new_sample
from jumper_sim_node.integrators.explicit import IntegrationError
from jumper_sim_node.models.structure import KINK_MARGIN, Mode, StructureModel

MODELS = ('prb', 'beam')

RTOL = 1e-10                       # default relative tolerance of the model's integrator
QS_MAX_SHIFT = 1e-2                # rad: a projection follows a moving fraction chunk by chunk
#                                    (the reset moves theta ~3e-3 rad per 5 ms chunk)
GRID_EPS = 1e-6                    # fraction of a grid spacing that snaps a time to it
MAX_EVENTS_PER_CALL = 10000

__all__ = [
    'MODELS',
    'PHASES',
    'SAMPLE_FIELDS',
    'CycleEngine',
    'CycleError',
    'CycleSample',
    'make_cycle',
]


class CycleError(RuntimeError):
    """A request the cycle cannot honour (one-line message)."""


def make_cycle(desc: Description, *, model: str = 'prb', start: str = 's1',
               case: str = 'with', sample_rate_hz: float = 20000.0,
               quasistatic_rate_hz: float = 200.0, rtol: float = RTOL) -> CycleEngine:
    """The cycle of ``desc`` with the structure model ``model`` ('prb' | 'beam')."""
    if case not in ('with', 'without'):
        raise ValueError(f"case must be 'with' or 'without', got {case!r}")
    # the bare structure's equilibria (Fig. 1a), as every batch checks them first: a design
    # whose S2 only the cold actuators make is refused here as there. Imported here, as the
    # models are: scipy.optimize (0.56 s) at the sim node's module import left its new DDS
    # participant less time to match the analysis node before the first sample, and the
    # volatile t = 0 sample of paper mode was lost in 4 of 6 runs of test_optimize_loop
    from jumper_sim_node.models.prb.equilibria import equilibria_batch
    from jumper_sim_node.models.prb.kinematics import Geometry
    why = str(equilibria_batch(Geometry.from_description(desc), desc.tape_law)[2][()])
    if why:
        raise CycleError(why)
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


def _rates(sample_rate_hz, quasistatic_rate_hz, rtol) -> tuple:
    """(sample rate, quasistatic rate, their integer ratio, rtol), checked."""
    rate = _positive('sample_rate_hz', sample_rate_hz)
    qs_rate = _positive('quasistatic_rate_hz', quasistatic_rate_hz)
    ratio = rate / qs_rate
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ValueError('sample_rate_hz must be an integer multiple of quasistatic_rate_hz'
                         f' (got {sample_rate_hz} and {quasistatic_rate_hz})')
    if not (isinstance(rtol, (int, float)) and 1e-13 <= rtol <= 1e-4):
        raise ValueError(f'rtol must lie in [1e-13, 1e-4], got {rtol!r}')
    return rate, qs_rate, round(ratio), float(rtol)


def _rest_states(model: StructureModel) -> tuple:
    """The model's cold S1 and S2 equilibria (CycleError where the design is not bistable)."""
    s1, s2 = model.equilibrium('s1'), model.equilibrium('s2')
    if s1 is None:
        raise CycleError('no cold S1 equilibrium on the tape rising branch: the design is '
                         'not bistable')
    if s2 is None:
        raise CycleError('no cold S2 equilibrium on the post-buckled branch: the design is '
                         'not bistable')
    return s1, s2


def _advance_arguments(t_target, xi_f1, xi_f2, t_now: float) -> tuple:
    """(t_target, xi1, xi2) of an advance call as floats, checked."""
    try:
        t_target = float(t_target)
        xi1, xi2 = float(xi_f1), float(xi_f2)
    except (TypeError, ValueError):
        raise ValueError('advance(t_target, xi_f1, xi_f2) takes numbers') from None
    if not math.isfinite(t_target):
        raise ValueError(f't_target must be finite, got {t_target}')
    if t_target < t_now - TIME_EPS:
        raise ValueError(f't_target = {t_target} s lies before the current time '
                         f'{t_now} s')
    for name, xi in (('xi_f1', xi1), ('xi_f2', xi2)):
        if not (math.isfinite(xi) and 0.0 <= xi <= 1.0):
            raise ValueError(f'{name} must lie in [0, 1], got {xi}')
    return t_target, xi1, xi2


def grid_indices(ta: float, tb: float, rate: float) -> range:
    """Integer grid indices j with ta < j / rate <= tb."""
    lo = math.floor(ta * rate + GRID_EPS) + 1
    hi = math.floor(tb * rate + GRID_EPS)
    return range(lo, max(hi + 1, lo))


class CycleEngine:
    """Event-driven simulation of the whole actuation cycle of ``model``, advanced in chunks.

    ``advance(t_target, xi_f1, xi_f2)`` integrates from ``.t`` to ``t_target`` with the
    fractions held constant over the call and returns the samples on the grid (see the
    module docstring) in (t, t_target]."""

    def __init__(self, model: StructureModel, desc: Description, *, start: str = 's1',
                 sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                 rtol: float = RTOL):
        if start not in ('s1', 'paper'):
            raise ValueError(f"start must be 's1' or 'paper', got {start!r}")
        (self.sample_rate_hz, self.quasistatic_rate_hz, self.quasistatic_ratio,
         self.rtol) = _rates(sample_rate_hz, quasistatic_rate_hz, rtol)
        self.shape_ratio = 0        # > 0: the model's outline on every shape_ratio-th sample
        self.model = model
        self.desc = desc
        self.case = model.case
        self.start = start
        s1, s2 = _rest_states(model)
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
        self.reference_moment = model.reference_moment     # M_lock: the calm test's scale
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
        self._xi = (0.0, 0.0)
        self._h = 1e-5
        self.machine = PhaseMachine(self)
        self.books = EnergyLedger(self.model,                  # the energy ledger (J)
                                  mechanical_energy(self.model, self._y, self.mode),
                                  self._strain_ref)

    @property
    def t(self) -> float:
        return self._t

    @property
    def theta(self) -> float:
        """The model's theta of the current state (rad)."""
        return float(self.model.theta(self._y))

    @property
    def f1_slack(self) -> bool:
        return self._f1_slack

    # -- the phase machine's records (cycle.phases.PhaseMachine) -----------------------
    phase = property(attrgetter('machine.phase'), doc='The current phase (PHASES).')
    phase_log = property(attrgetter('machine.phase_log'), doc='[(phase, t_enter)].')
    events = property(attrgetter('machine.events'), doc='The events so far (dicts).')
    liftoff = property(attrgetter('machine.liftoff'), doc="The jump's liftoff sample.")
    touchdown = property(attrgetter('machine.touchdown'), doc="The landing's sample.")
    flights = property(attrgetter('machine.flights'), doc="The snap's flights.FlightLog.")
    snap_onset_time = property(attrgetter('machine.snap_onset_time'), doc='s, or NaN.')
    buckled_time = property(attrgetter('machine.buckled_time'),
                            doc='The tapes buckled (paper mode: the release), s, or NaN.')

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
        on_grid = abs(x - j) < GRID_EPS and self._on_shape_grid(j)
        shape = Outline(self.model.shape, self._y) if on_grid else None
        return self._sample_of(self._point(self._y), self._t, self.machine.phase, shape)

    def release(self) -> None:
        """Paper mode: let go of the structure held at desc.snap.start_angle."""
        if self.start != 'paper':
            raise CycleError("release() applies only to start='paper' (this cycle starts "
                             f"{self.start!r}: the F1 actuator drives its snap)")
        if self._released:
            raise CycleError(f'already released at t = {self.snap_onset_time:.6f} s')
        self._held = False
        self._released = True
        self.set_f1_slack(True)
        self.machine.release()

    @property
    def ledger(self) -> dict:
        """Energies of the whole structure (J) and the closure residual (cycle.ledger)."""
        return self.books.report(self._y, self.mode)

    # -- the changes the phase machine asks for ----------------------------------------
    def set_f1_slack(self, slack: bool) -> None:
        """F1 slack (exerting nothing) or taut; its elastic energy leaves or comes back."""
        if slack == self._f1_slack:
            return
        e = float(self.model.f1_energy(self._y, self._xi[0]))
        self.books.book('f1_slack_exchange', -e if slack else e)
        self._f1_slack = slack
        self.machine.event('f1_slack' if slack else 'f1_taut', f1_energy=e)

    def lift_off(self) -> None:
        """The feet leave the ground (the ground force is zero): the flight state."""
        self._contact = False
        self._y = self.model.lift_off(self._y)

    def touch_down(self) -> tuple:
        """The touchdown's impact on the current flight state: (kinetic energy lost J,
        rebounds); the feet are down unless they rebound."""
        y, loss, rebounds = self.model.impact(self._y, self.restitution)
        self._y = y
        self.books.book('impact_loss', loss)
        self._contact = not rebounds
        return loss, rebounds

    def ground_force(self) -> float:
        """Ground force per foot of the current state (N)."""
        return self.model.ground_force(self._y, self.mode)

    def _set_fractions(self, xi1, xi2):
        if (xi1, xi2) == self._xi:
            return
        before = self.model.energies(self._y, self.mode)['actuator_elastic']
        self._xi = (xi1, xi2)
        after = self.model.energies(self._y, self.mode)['actuator_elastic']
        self.books.book('actuator_work', after - before)

    # -- evaluation ----------------------------------------------------------------------
    def _at_rest(self) -> bool:
        return self._held or (self._qs and self._contact)

    def _point(self, y):
        """(sample values, inertial force, kinetic energy) of y in the current mode."""
        return self.model.sample_values(y, self.mode, self._at_rest())

    def _sample_of(self, point, t, phase, shape=None) -> CycleSample:
        vals, _, ke = point
        return new_sample((float(t), phase, bool(self._contact)) + tuple(vals)
                          + (float(self._xi[0]), float(self._xi[1]), self._f1_slack,
                             self.quasistatic, ke), shape)

    def _shape_in(self, step, t: float):
        """The model's outline of a step's dense output at t (an Outline's computation)."""
        return self.model.shape(step(t))

    def _on_shape_grid(self, j: int) -> bool:
        """Outlines (StructureModel.shape) are asked for on grid index j: every
        ``shape_ratio``-th (0: never); the state is built only there."""
        return bool(self.shape_ratio) and j % self.shape_ratio == 0

    # -- the stepping API ----------------------------------------------------------------
    def advance(self, t_target: float, xi_f1: float, xi_f2: float) -> list:
        """Integrate to ``t_target`` with the fractions held; the new grid samples."""
        t_target, xi1, xi2 = _advance_arguments(t_target, xi_f1, xi_f2, self._t)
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
            self.machine.interrupt_calm()
        try:
            self._integrate(t_target, out)
        except IntegrationError as exc:
            raise CycleError(str(exc)) from None
        return out

    # -- quasistatic projection ----------------------------------------------------------
    def _project(self, y=None) -> bool:
        """Project (y or the current state) on the equilibrium; book the released energy."""
        if not self._contact or self.machine.phase not in ('S1', 'S2', 'RESETTING'):
            return False
        y = self._y if y is None else y
        new = self.model.equilibrium_near(y, self.mode, QS_MAX_SHIFT)
        if new is None:
            return False
        th = self.model.theta(new)
        if min(abs(th - r) for r in self.kinks) < KINK_MARGIN:
            return False
        if new is not y:
            mode = self.mode
            self.books.book('quasistatic_relaxation', mechanical_energy(self.model, y, mode)
                            - mechanical_energy(self.model, new, mode))
        self._y = new
        return True

    def _static(self, ta, tb, out):
        """Samples of the unchanging (held or projected) state on (ta, tb]: calm all along,
        so the classification is solved in closed form instead of point by point."""
        js = grid_indices(ta, tb, self.sample_rate_hz)
        machine = self.machine
        if len(js):
            r = self.sample_rate_hz
            th = float(self.model.theta(self._y))
            machine.classify(js[0] / r, th, True, 0.0, 0.0)      # starts the calm window
            t_s1 = None
            if machine.phase == 'RESETTING' and th < self.lock_rotation:
                j_s1 = math.ceil((machine.calm_since + SETTLE_WINDOW_S) * r - GRID_EPS)
                if j_s1 <= js[-1]:
                    t_s1 = max(j_s1, js[0]) / r
            ratio = self.quasistatic_ratio
            emit = range(-(-js[0] // ratio) * ratio, js[-1] + 1, ratio)
            if emit:
                point = self._point(self._y)
                phase = machine.phase
                outline = None                  # the same for every sample: computed once
                for j in emit:
                    t = j / r
                    shape = None
                    if self._on_shape_grid(j):
                        outline = shape = outline or Outline(self.model.shape, self._y)
                    out.append(self._sample_of(
                        point, t, 'S1' if t_s1 is not None and t >= t_s1 - TIME_EPS else phase,
                        shape))
            if t_s1 is not None:
                machine.set_phase('S1', t_s1)
        self._t = float(tb)

    # -- integration ---------------------------------------------------------------------
    def _event_values(self, y) -> dict:
        turnaround = self.machine.phase == 'SNAPPING' and self._f1_slack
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
                    self.machine.apply(hit[0], hit[2])
                    rows = self.machine.take_rows()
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
        grid = grid_indices(ta, tb, r)
        points = self.model.samples_in(step, [j / r for j in grid], self.mode,
                                       self._at_rest())
        for j, point in zip(grid, points):
            t = j / r
            vals = point[0]
            settled = self.machine.classify(t, vals[0], contact, point[1], vals[1])
            phase = self.machine.phase
            shape = Outline(self._shape_in, step, t) if self._on_shape_grid(j) else None
            out.append(self._sample_of(point, t, phase, shape))
            if settled and phase in ('S1', 'S2', 'RESETTING') and self._project(step(t)):
                self._qs = True
                self._t = t
                return t
        return None
