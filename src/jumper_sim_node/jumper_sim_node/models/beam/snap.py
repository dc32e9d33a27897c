"""The beam model's paper-mode snap (Sec. 3.5): from ``desc.snap.start_angle`` at rest to
just after liftoff, HHT-alpha with step control, the liftoff located on the momentum force
and on the reaction; the sampled Trajectory the report's beam rows and the calibrations
use. The structure is :func:`jumper_sim_node.models.beam.structure.build_structure`'s."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.models.beam.hht import (
    HhtState,
    StepControl,
    consistent_acceleration,
    hht_step,
)
from jumper_sim_node.models.beam.parts import BeamError
from jumper_sim_node.models.beam.structure import (
    DEFAULT_TOL,
    BeamStructure,
    build_structure,
    place_structure,
    set_friction_normals,
    structure_shape,
    vertical_state,
)
from jumper_sim_node.models.trajectory import Trajectory


@dataclass
class BeamSnapResult:
    trajectory: Trajectory
    liftoff_shape: dict               # deformed geometry at liftoff (see _shape)
    liftoff_time: float               # s after release, from the integrator's own crossing
    reaction_liftoff_time: float      # s, crossing of the foot multiplier (Lagrange)
    steps: int                        # accepted HHT steps
    rejected_steps: int
    newton_iterations: int            # total over accepted and rejected steps
    max_newton_iterations: int
    hht_alpha: float
    tol: float
    n_elements: int
    mass_model: str
    full: bool
    case: str
    release_shape: dict = field(default_factory=dict)

    @property
    def mean_newton_iterations(self) -> float:
        return self.newton_iterations / max(self.steps + self.rejected_steps, 1)


def _signals(st: BeamStructure, s: HhtState, scale: float, foot_idx: list, m_half: float):
    """(t, momentum force, foot reaction) of one state: what the step loop watches."""
    sys = st.system
    a = s.a
    num_a = float(st.masses_z @ a)
    for am in sys.attached:
        i = am.point.node
        r = float(s.u[3 * i + 2])
        d0, d1 = am.point.d
        wx, wz = math.cos(r) * d0 - math.sin(r) * d1, math.sin(r) * d0 + math.cos(r) * d1
        om, al = float(s.v[3 * i + 2]), float(a[3 * i + 2])
        num_a += am.m * (float(a[3 * i + 1]) + al * wx - om * om * wz)
    momentum = (num_a + m_half * sys.gravity) * (st.copies / 2.0)
    reaction = -float(s.lam[foot_idx].sum()) * scale / len(foot_idx)
    return s.t, momentum, reaction


def _series(st: BeamStructure, states: list, signals: list) -> dict:
    """Every series of the trajectory for the accepted states, in one vectorised pass:
    corner z/v/a, com, vertical KE split, energies, reaction, corner rotations."""
    sys = st.system
    U = np.array([s.u for s in states])
    V = np.array([s.v for s in states])
    A = np.array([s.a for s in states])
    b, t = st.bottom, st.top
    sig = np.array(signals)
    out = vertical_state(st, U, V, A)
    out.update(
        t=sig[:, 0], momentum_force=sig[:, 1], reaction=sig[:, 2],
        energy=sys.potential_energy(U) + sys.kinetic_energy(U, V),
        theta_bottom=st.theta0 - U[:, 3 * b + 2], theta_top=st.theta0 + U[:, 3 * t + 2],
    )
    return out


def simulate_beam_snap(desc: Description, case: str = 'without', *, mass_model='simplified',  # noqa: PLR0913  (options by keyword, each with its default)
                       n_elements=None, full=False, hht_alpha=None, tol=DEFAULT_TOL,
                       gravity=0.0, sample_rate_hz=None, circular=False, h_init=1e-6,
                       h_max=2e-4, t_max=0.05, max_steps=200000,
                       fixed_step=None) -> BeamSnapResult:
    """Snap from ``desc.snap.start_angle`` at rest to just after liftoff (see module doc).

    ``fixed_step`` (s) switches the automated step control off (constant h). Use it with
    ``hht_alpha = 0``: the trapezoidal rule has no numerical damping, and on a constrained
    (index-3) system with changing steps its accelerations and multipliers grow an
    alternating oscillation (Cardona and Geradin), which the acceleration-based error
    estimate feeds back into ever smaller steps; at constant h it stays bounded.

    Raises BeamError (naming time, step and residual) on Newton failure, step collapse or
    no liftoff before ``t_max``; ValueError on bad arguments."""
    alpha = float(desc.beam.hht_alpha if hht_alpha is None else hht_alpha)
    _check_snap_arguments(alpha, tol, sample_rate_hz, fixed_step)
    st = build_structure(desc, case, mass_model=mass_model, n_elements=n_elements, full=full,
                         gravity=gravity, circular=circular)
    sys = st.system
    u, _ = place_structure(st, desc.snap.start_angle)
    release_shape = structure_shape(st, u)
    for c in st.rotation_constraints:
        c.active = False
    scale = sys.constraint_scale()
    state = consistent_acceleration(sys, u, scale, where=' at release')
    P = sys.pattern()
    foot_idx = [P['pcs'].index(c) for c in st.foot_constraints]
    m_half = float(np.sum(st.masses_z)) + sum(am.m for am in sys.attached)
    sig0 = _signals(st, state, scale, foot_idx, m_half)
    if not sig0[1] > 0.0:
        raise BeamError(f'the feet do not press on the ground at release (momentum force '
                        f'{sig0[1]:.4g} N): no snap to lift off from')
    run = _SnapRun(st, scale, foot_idx, m_half, alpha, tol, desc.leaf.length, h_init,
                   h_max, t_max, max_steps, fixed_step, sample_rate_hz)
    run.march(state, sig0)
    t_lift, states = run.t_lift, run.states
    # liftoff shape: interpolate the two states around the crossing
    i = next(k for k in range(1, len(states)) if states[k].t >= t_lift)
    w = (t_lift - states[i - 1].t) / (states[i].t - states[i - 1].t)
    u_lift = (1.0 - w) * states[i - 1].u + w * states[i].u
    traj = _trajectory(st, _series(st, states, run.sigs), t_lift, case, mass_model, gravity,
                       desc, sample_rate_hz)
    return BeamSnapResult(
        trajectory=traj, liftoff_shape=structure_shape(st, u_lift), liftoff_time=t_lift,
        reaction_liftoff_time=run.t_lift_r, steps=run.n_acc, rejected_steps=run.n_rej,
        newton_iterations=run.n_newton, max_newton_iterations=run.max_newton,
        hht_alpha=alpha, tol=tol, n_elements=st.n_elements, mass_model=mass_model, full=full,
        case=case, release_shape=release_shape)


def _check_snap_arguments(alpha, tol, sample_rate_hz, fixed_step):
    if not 0.0 <= alpha <= 1.0 / 3.0 + 1e-12:
        raise ValueError(f'hht_alpha must be in [0, 1/3] (SAMCEF convention), got {alpha}')
    if not tol > 0.0:
        raise ValueError(f'tol must be > 0, got {tol}')
    if sample_rate_hz is not None and not sample_rate_hz > 0.0:
        raise ValueError(f'sample_rate_hz must be > 0, got {sample_rate_hz}')
    if fixed_step is not None and not fixed_step > 0.0:
        raise ValueError(f'fixed_step must be > 0, got {fixed_step}')


#: Largest step growth of the snap (the cycle, which runs far longer, allows 1.25 x:
#: jumper_sim_node.models.beam.stepper.GROWTH)
GROWTH = 2.0


class _SnapRun:
    """The HHT steps of the paper-mode snap from release to just after liftoff: HHT's step
    control (hht.StepControl, on the massive dofs' acceleration change), the liftoff
    located on the momentum force and on the reaction (linear between the steps around
    each zero). Keeps every accepted state and its signals."""

    def __init__(self, st, scale, foot_idx, m_half, alpha, tol, lref, h_init, h_max, t_max,  # noqa: PLR0913, PLR0917  (the snap's integration settings, from simulate_beam_snap)
                 max_steps, fixed_step, sample_rate_hz):
        self.st, self.scale, self.foot_idx, self.m_half = st, scale, foot_idx, m_half
        self.alpha = alpha
        self.control = StepControl(alpha, tol, lref, h_max, GROWTH)
        self.h = h_init if fixed_step is None else float(fixed_step)
        self.h_min, self.t_max = 1e-9 * h_init, t_max
        self.max_steps, self.fixed_step, self.rate = max_steps, fixed_step, sample_rate_hz
        sys = st.system
        massive = np.zeros(sys.ndof, dtype=bool)
        massive[0::3] = sys.mass_diag[0::3] > 0
        massive[1::3] = sys.mass_diag[1::3] > 0
        for am in sys.attached:
            massive[3 * am.point.node:3 * am.point.node + 3] = True
        self.massive = np.flatnonzero(massive)
        self.n_acc = self.n_rej = self.n_newton = self.max_newton = 0
        self.t_lift = self.t_lift_r = math.nan
        self.states, self.sigs = [], []

    def march(self, state, sig0):
        self.states, self.sigs = [state], [sig0]
        t_stop = math.inf
        while state.t < t_stop:
            new = self._accepted_step(state)
            if new is None:
                continue
            row = _signals(self.st, new, self.scale, self.foot_idx, self.m_half)
            prev = self.sigs[-1]
            if math.isnan(self.t_lift) and prev[1] > 0.0 >= row[1]:
                self.t_lift = prev[0] + prev[1] / (prev[1] - row[1]) * (row[0] - prev[0])
                t_stop = row[0] + (2.0 / self.rate if self.rate else 0.0)
            if math.isnan(self.t_lift_r) and prev[2] > 0.0 >= row[2]:
                self.t_lift_r = prev[0] + prev[2] / (prev[2] - row[2]) * (row[0] - prev[0])
            self.sigs.append(row)
            self.states.append(new)
            state = new

    def _accepted_step(self, state):
        """One HHT step from state: the new state, or None when the step was rejected (h
        reduced); raises BeamError on a step limit, no liftoff or a collapsed step."""
        st, sys = self.st, self.st.system
        set_friction_normals(st, state.lam, self.scale)
        if self.n_acc + self.n_rej >= self.max_steps:
            raise BeamError(f'step limit {self.max_steps} reached at t = {state.t:.6e} s')
        if state.t > self.t_max:
            raise BeamError(f'no liftoff within {self.t_max} s after release (t = '
                            f'{state.t:.4e} s, momentum force {self.sigs[-1][1]:.4g} N)')
        h = self.h
        new, its = hht_step(sys, state, h, self.alpha, scale=self.scale)
        self.n_newton += its
        self.max_newton = max(self.max_newton, its)
        if new is None:
            self.n_rej += 1
            if self.fixed_step is not None:
                raise BeamError(f'Newton failed at t = {state.t:.6e} s (step {self.n_acc + 1}'
                                f', fixed h = {h:.3e} s, {its} iterations)')
            self.h = self.control.after_failure(h)
            if self.h < self.h_min:
                raise BeamError(f'Newton failed and the step collapsed at t = {state.t:.6e} '
                                f's (step {self.n_acc + 1}, h = {self.h:.3e} s, {its} '
                                'iterations without convergence)')
            return None
        m, ctrl = self.massive, self.control
        err = ctrl.error(h, float(np.abs(new.a[m] - state.a[m]).max()))
        if self.fixed_step is None and ctrl.rejects(h, err, self.h_min * 10):
            self.n_rej += 1
            self.h = ctrl.after_rejection(h, err)
            return None
        self.n_acc += 1
        if self.fixed_step is None:
            self.h = ctrl.next_size(h, err)
        return new


_SERIES = ('z_bottom', 'v_bottom', 'a_bottom', 'z_top', 'v_top', 'a_top', 'z_com', 'v_com',
           'a_com', 'ke_vertical')


_EXTRAS = ('ke_vertical_top', 'ke_vertical_bottom', 'momentum_force', 'reaction', 'energy',
           'theta_bottom', 'theta_top')


def _trajectory(st, series, t_lift, case, mass_model, gravity, desc, sample_rate_hz):  # noqa: PLR0917  (the run's series and its settings)
    t = series['t']
    cols = {k: series[k] for k in _SERIES + _EXTRAS}
    if sample_rate_hz:
        tt = np.arange(0.0, t[-1] + 1e-15, 1.0 / sample_rate_hz)
        cols = {k: np.interp(tt, t, v) for k, v in cols.items()}
        t = tt
    contact = t <= t_lift
    return Trajectory(
        model=f'beam-{mass_model}', case=case, t=t, contact=contact,
        **{k: cols[k] for k in _SERIES}, total_mass=st.total_mass, corner_mass=st.corner_mass,
        gravity=gravity, eq15_factor=desc.eq15_factor, release_time=0.0,
        event_liftoff_time=t_lift, extras={k: cols[k] for k in _EXTRAS})
