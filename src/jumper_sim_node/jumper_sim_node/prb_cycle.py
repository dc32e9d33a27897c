"""The full actuation cycle of the pseudo-rigid-body (PRB) model, with a stepping API.

Beyond the paper (Santer 2010 analyses the snap S1 -> S2 and the quasistatic reset
separately): one continuous simulation of the half model of prb_dynamics, gravity on, with
the actuator fractions xi1 (F1) and xi2 (F2) as inputs.

Cycle and phases (``PrbCycle.phase``)::

    S1 --snap onset--> SNAPPING --liftoff--> AIRBORNE --touchdown--> LANDED --settled--> S2
    S2 --theta moves back--> RESETTING --settled near S1--> S1

* ``S1``: start at rest on the cold S1 equilibrium (tape rising branch, xi1 = xi2 = 0, root
  of Q found numerically), or, with ``start='paper'``, held at ``desc.snap.start_angle``
  until :meth:`PrbCycle.release`.
* ``S1 -> SNAPPING``: theta crosses the tape's peak (lock) rotation upwards (the tape
  buckles, equilibrium is lost); paper mode: at ``release()``.
* F1 slack: during the dynamic snap F1 exerts no force (the folds outrun the contracting
  actuator, paper Sec. 3.3). Modelled choice: F1 goes slack when the tape has buckled, i.e.
  when theta passes the foot of the tape's drop (the first breakpoint after the peak where
  the moment stops falling) -- slackening at the peak itself would let the unbuckled tape
  throw the structure back to S1 -- and is taut again at the first touchdown (or, with no
  jump, at the first turning point theta_dot = 0). Paper mode: slack from release.
* ``SNAPPING -> AIRBORNE``: the ground force per foot lam (vertical momentum balance,
  prb_dynamics) crosses zero downwards: liftoff. Flight: (theta, z) by flight_acceleration.
* ``AIRBORNE -> LANDED``: the foot height z returns to 0 (touchdown, impact law below).
  Any later liftoff (a hop of the vibrating structure) and touchdown keep the phase.
* ``LANDED -> S2``: settled (below). Without a jump SNAPPING goes straight to S2.
* ``S2 -> RESETTING``: theta falls RESET_DEPARTURE below the cold S2 equilibrium (only F2
  can push it there: every F1 state pushes theta up).
* ``RESETTING -> S1``: settled with theta below the tape's peak rotation (rising branch).

Settled: for SETTLE_WINDOW_S without interruption the feet are down, the inertial
generalised force |A thdd + B thd^2| is below CALM_INERTIA * M_lock and |theta_dot| is
below CALM_RATE (the window spans several periods of the slowest mode, so a turning point of
a vibration does not count).

Impact law (touchdown): an impulse Lambda at the feet (vertical). With the mass matrix
M = [[A, D], [D, 2m]] of (theta, z), D = m (x_b' + x_t'), the impulse acts on z only:
z_dot+ = -e z_dot-, theta_dot+ = theta_dot- - (D / A)(z_dot+ - z_dot-), Lambda =
(2m - D^2/A)(z_dot+ - z_dot-); e = desc.full_cycle.touchdown_restitution (default 0:
plastic; below V_STICK the impact is plastic whatever e). The kinetic energy lost,
T- - T+ >= 0, is booked as ``impact_loss``.

Damping: a viscous moment -c theta_dot (PrbParameters.damping) with
c = 2 zeta sqrt(K A), zeta = desc.full_cycle.structural_damping_ratio, K = -dQ/dtheta and A
the generalised mass at the cold S2 equilibrium (its linearised mode). It acts whenever F1 is
taut: the jump itself (F1 slack) is undamped, as the paper's model.

Quasistatic: while settled in S1, S2 or RESETTING, the structure is projected onto the
equilibrium of the current fractions at each ``advance`` (fractions are constant over a
call, so the equilibrium is fixed): theta_dot = 0 and no ODE steps. A projection is used
only if that equilibrium is within QS_MAX_SHIFT of the current theta and at least
KINK_MARGIN from a tape breakpoint; otherwise the motion is integrated. The potential
energy released by a projection (what damping would take from the tiny oscillation a
step in xi excites) is booked as ``quasistatic_relaxation``. Samples are emitted at
k / sample_rate_hz while integrated, thinned to k / quasistatic_rate_hz while quasistatic
(projected, or held in paper mode).

Integration: DOP853 (scipy's tableau, error norm, step control and dense output, run on
plain floats with prb_dynamics.ScalarPrb as the right-hand side) in segments between
events: tape breakpoints (where the slope of the tape law changes: "tape unlock" at the
peak going up, "tape lock" going down), the actuators' slack points (extension x = 0, where
the NiTi law's slope jumps; not logged), liftoff, touchdown, F1 slack/taut, located by
bisection on the dense output. Step sizes follow the dynamics (microseconds in the snap,
milliseconds in a slow drift); the quasistatic projection takes none.

Energy ledger (whole structure = 2 x half model), closed by construction up to integration
error: strain (leaf + tapes) + actuator elastic + kinetic + gravity
= initial + actuator_work + f1_slack_exchange - damping - quasistatic_relaxation
- impact_loss. actuator_work is the non-conservative work of changing fractions: at each
change of (xi1, xi2) at fixed configuration, V(new) - V(old) (exact for fractions that are
piecewise constant in time, as this API holds them). f1_slack_exchange books the F1 elastic
energy that leaves with the actuator when it goes slack and comes back when it is taut.
"""
from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field, fields, replace

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop
from scipy.optimize import brentq

from jumper_actuation import niti
from jumper_description.description import Description

from .prb_dynamics import PrbParameters, ScalarPrb, generalized_force
from .prb_kinematics import generalized_mass, kinematics
from .trajectory import Trajectory

PHASES = ('S1', 'SNAPPING', 'AIRBORNE', 'LANDED', 'S2', 'RESETTING')

RTOL = 1e-10                       # DOP853 relative tolerance
ATOL = np.array([1e-12, 1e-9, 1e-12, 1e-9, 1e-13])   # theta, theta_dot, z, z_dot, W_damp
CALM_INERTIA = 1e-3                # |A thdd + B thd^2| / M_lock below this: calm
CALM_RATE = 0.02                   # rad/s
SETTLE_WINDOW_S = 0.1              # s of uninterrupted calm = settled
RESET_DEPARTURE = math.radians(0.5)   # theta below cold S2 by this: RESETTING
QS_MAX_SHIFT = 2e-4                # rad, largest equilibrium shift a projection may take
KINK_MARGIN = math.radians(0.05)   # no projection this close to a tape breakpoint
V_STICK = 1e-4                     # m/s, touchdown slower than this is plastic
TIME_EPS = 1e-12                   # s
GRID_EPS = 1e-6                    # fraction of a grid spacing that snaps a time to it
MAX_EVENTS_PER_CALL = 10000
_BREAKPOINTS = ('x1_zero', 'x2_zero')   # actuator slack points: segment ends, no event logged


class CycleError(RuntimeError):
    """A request the cycle cannot honour (one-line message)."""


@dataclass(frozen=True)
class CycleSample:
    """One sample of the cycle. Heights above the ground; per-spring actuator forces;
    ``ke_vertical`` of the whole structure (Eq. 16); lam = ground force per foot."""

    t: float
    phase: str
    contact: bool
    theta: float
    theta_dot: float
    theta_ddot: float
    z: float                  # foot height
    z_dot: float
    z_ddot: float
    z_bottom: float
    v_bottom: float
    a_bottom: float
    z_top: float
    v_top: float
    a_top: float
    z_com: float
    v_com: float
    a_com: float
    ke_vertical: float
    ground_force_per_foot: float
    x1: float
    x1_dot: float
    f1_force: float
    x2: float
    x2_dot: float
    f2_force: float
    m_tape: float             # moment of one tape end, N m
    m_leaf: float             # M_ls, N m
    xi1: float = 0.0
    xi2: float = 0.0
    f1_slack: bool = False
    quasistatic: bool = False
    kinetic_energy: float = 0.0   # whole structure, J (all velocity components)


SAMPLE_FIELDS = tuple(f.name for f in fields(CycleSample))


def _new_sample(values) -> CycleSample:
    """CycleSample(*values) without the frozen dataclass's per-field __setattr__ (the
    samples are built at 20 kHz); equal to the constructor's result."""
    s = object.__new__(CycleSample)
    s.__dict__.update(zip(SAMPLE_FIELDS, values))
    return s


_NUMERIC = ('theta', 'theta_dot', 'theta_ddot', 'z', 'z_dot', 'z_ddot', 'z_bottom', 'v_bottom',
            'a_bottom', 'z_top', 'v_top', 'a_top', 'z_com', 'v_com', 'a_com', 'ke_vertical',
            'lam', 'x1', 'x1_dot', 'f1_force', 'x2', 'x2_dot', 'f2_force', 'm_tape', 'm_leaf')


# ------------------------------------------------------------------------------------------
# Equilibria and damping
# ------------------------------------------------------------------------------------------
def _q(p: PrbParameters, theta, xi1, xi2, f1_active=True):
    return generalized_force(p, kinematics(p.geometry, theta), 0.0, xi1, xi2, f1_active)


def tape_kinks(p: PrbParameters) -> tuple:
    """Rotations (rad) where the slope of the tape law changes: the integration events."""
    r = np.asarray(p.tape_law.rotation, dtype=float)
    m = np.asarray(p.tape_law.moment, dtype=float)
    k = np.diff(m) / np.diff(r)
    k_ext = np.concatenate([[k[0]], k, [0.0]])   # linear below, constant beyond
    return tuple(float(r[i]) for i in range(len(r))
                 if abs(k_ext[i + 1] - k_ext[i]) > 1e-12 * max(1.0, abs(k_ext[i])))


def buckled_rotation(p: PrbParameters) -> float:
    """The foot of the tape's drop: first breakpoint after the peak where the moment stops
    falling (rad)."""
    r = np.asarray(p.tape_law.rotation, dtype=float)
    m = np.asarray(p.tape_law.moment, dtype=float)
    i = int(np.argmax(m))
    while i + 1 < len(r) and m[i + 1] < m[i]:
        i += 1
    return float(r[i])


def equilibrium_angle(p: PrbParameters, branch: str, xi1: float = 0.0, xi2: float = 0.0,
                      f1_active: bool = True):
    """Stable equilibrium theta (rad) in contact, at rest, for fixed fractions, or None.

    ``branch`` 's1': on the tape's rising branch (below its peak rotation); 's2': beyond the
    foot of the drop (post-buckled plateau). First stable root (Q falling through 0)."""
    lock = p.tape_law.lock_rotation
    if branch == 's1':
        lo, hi = lock - 0.35, lock
    elif branch == 's2':
        lo, hi = buckled_rotation(p), min(float(p.tape_law.rotation[-1]), 1.4)
    else:
        raise ValueError(f"branch must be 's1' or 's2', got {branch!r}")
    grid = np.linspace(lo, hi, 400)
    q = np.asarray(_q(p, grid, xi1, xi2, f1_active), dtype=float)
    idx = np.nonzero((q[:-1] > 0.0) & (q[1:] <= 0.0))[0]
    if branch == 's1':
        idx = idx[::-1]          # the rising-branch root nearest the peak
    if len(idx) == 0:
        return None
    i = int(idx[0])
    return float(brentq(lambda th: _q(p, th, xi1, xi2, f1_active), grid[i], grid[i + 1],
                        xtol=1e-15, rtol=4 * np.finfo(float).eps))


def mode_stiffness_and_mass(p: PrbParameters, theta: float, xi1=0.0, xi2=0.0):
    """K = -dQ/dtheta (central difference) and A at theta, per half model."""
    h = 1e-7
    kq = -(_q(p, theta + h, xi1, xi2) - _q(p, theta - h, xi1, xi2)) / (2.0 * h)
    a, _ = generalized_mass(p.geometry, kinematics(p.geometry, theta))
    return float(kq), float(a)


def damping_coefficient(desc: Description, p: PrbParameters, theta_s2: float) -> float:
    """c = 2 zeta sqrt(K A) of the linearised cold S2 mode (N m s/rad per half)."""
    kq, a = mode_stiffness_and_mass(p, theta_s2)
    if kq <= 0.0:
        raise CycleError(f'the S2 equilibrium at {math.degrees(theta_s2):.3f} deg is not '
                         'stable (K <= 0): no damping reference')
    return 2.0 * desc.full_cycle.structural_damping_ratio * math.sqrt(kq * a)


# ------------------------------------------------------------------------------------------
# DOP853 on plain floats
# ------------------------------------------------------------------------------------------
# scipy's DOP853 (its tableau, error norm, step-size control and dense output, so the steps
# are those of scipy.integrate.DOP853 up to rounding) on lists of floats: the state has 3 to
# 5 components, where numpy's per-call overhead dominated the step.
_NS = _dop.N_STAGES                                      # 12
_C = [float(c) for c in _dop.C]
_A = [[(j, float(_dop.A[s, j])) for j in range(s) if _dop.A[s, j] != 0.0]
      for s in range(_dop.N_STAGES_EXTENDED)]
_B = [(j, float(_dop.B[j])) for j in range(_NS) if _dop.B[j] != 0.0]
_E3 = [(j, float(_dop.E3[j])) for j in range(_NS + 1) if _dop.E3[j] != 0.0]
_E5 = [(j, float(_dop.E5[j])) for j in range(_NS + 1) if _dop.E5[j] != 0.0]
_D = [[(j, float(_dop.D[r, j])) for j in range(_dop.N_STAGES_EXTENDED) if _dop.D[r, j] != 0.0]
      for r in range(_dop.D.shape[0])]
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ERR_EXP = -1.0 / 8.0                                    # -1 / (error estimator order + 1)


def _combiner(coefs, with_state):
    """A function for sum_j c_j K[j] over the nonzero (j, c_j) of coefs, per component:
    ``f(K)``, or with ``with_state`` ``f(y, K, h) = y + h sum_j c_j K[j]``. Generated as one
    comprehension with the coefficients inlined (exact float reprs), the stages' inner loop."""
    ks = [f'k{j}' for j, _ in coefs]
    expr = ' + '.join(f'{c!r} * k{j}' for j, c in coefs)
    rows = ', '.join(f'K[{j}]' for j, _ in coefs)
    if with_state:
        src = f'lambda y, K, h: [y_ + h * ({expr}) for y_, {", ".join(ks)} in zip(y, {rows})]'
    else:
        src = f'lambda K: [{expr} for {", ".join(ks)}, in zip({rows})]'
    return eval(src, {})                                  # noqa: S307 (own constants only)


_STAGE = [None] + [_combiner(_A[s], True) for s in range(1, _dop.N_STAGES_EXTENDED)]
_STEP_B = _combiner(_B, True)
_ERR3, _ERR5 = _combiner(_E3, False), _combiner(_E5, False)
_DENSE = [_combiner(coefs, False) for coefs in _D]


class _Step:
    """One accepted DOP853 step; its dense output is built on first use (three more
    evaluations of the right-hand side)."""

    __slots__ = ('fun', 't_old', 't', 'y_old', 'y', 'f', 'K', 'h', 'h_next', '_F')

    def __init__(self, fun, t, y, f, h_abs, t_bound, rtol, atol, n_norm):
        """From (t, y, f = fun(t, y)) with the proposed step h_abs, clipped at t_bound;
        rejected tries shrink it as scipy's RungeKutta does. ``n_norm``: the dimension of
        the error norm (components not integrated count as exact zeros)."""
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        n = len(y)
        while True:
            if h_abs < min_step:
                raise CycleError(f'integration failed at t = {t:.6f} s (step size too small)')
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            K = [f]
            for s in range(1, _NS):
                K.append(fun(t + _C[s] * h, _STAGE[s](y, K, h)))
            y_new = _STEP_B(y, K, h)
            f_new = fun(t + h, y_new)
            K.append(f_new)
            e5, e3 = _ERR5(K), _ERR3(K)
            n5 = n3 = 0.0
            for i in range(n):
                sc = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                a5, a3 = e5[i] / sc, e3[i] / sc
                n5 += a5 * a5
                n3 += a3 * a3
            if n5 == 0.0 and n3 == 0.0:
                err = 0.0
            else:
                err = h_abs * n5 / math.sqrt((n5 + 0.01 * n3) * n_norm)
            if err < 1.0:
                factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR,
                                                            _SAFETY * err ** _ERR_EXP)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * err ** _ERR_EXP)
            rejected = True
        self.fun, self.t_old, self.t, self.y_old, self.y = fun, t, t_new, y, y_new
        self.f, self.K, self.h, self.h_next, self._F = f_new, K, h, h_abs, None

    def __call__(self, t):
        """The dense output (scipy's Dop853DenseOutput) at t, a list of floats."""
        F = self._F
        if F is None:
            K, h, t0, y0 = self.K, self.h, self.t_old, self.y_old
            for s in range(_NS + 1, _dop.N_STAGES_EXTENDED):
                K.append(self.fun(t0 + _C[s] * h, _STAGE[s](y0, K, h)))
            dy = [b - a for a, b in zip(y0, self.y)]
            f0 = K[0]
            rows = [dy, [h * a - d for a, d in zip(f0, dy)],
                    [2.0 * d - h * (a + b) for d, a, b in zip(dy, f0, self.f)]]
            rows += [[h * v for v in comb(K)] for comb in _DENSE]
            F = self._F = list(zip(*rows[::-1]))      # per component, highest power first
        x = (t - self.t_old) / self.h
        x1 = 1.0 - x
        return [y0 + ((((((c6 * x + c5) * x1 + c4) * x + c3) * x1 + c2) * x + c1) * x1 + c0) * x
                for y0, (c6, c5, c4, c3, c2, c1, c0) in zip(self.y_old, F)]


# ------------------------------------------------------------------------------------------
# The stepping simulator
# ------------------------------------------------------------------------------------------
class PrbCycle:
    """Event-driven PRB simulation of the whole actuation cycle, advanced in chunks.

    ``advance(t_target, xi_f1, xi_f2)`` integrates from ``.t`` to ``t_target`` with the
    fractions held constant over the call and returns the samples on the grid (see the
    module docstring) in (t, t_target]."""

    def __init__(self, desc: Description, *, start: str = 's1', case: str = 'with',
                 sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                 rtol: float = RTOL):
        """``rtol``: DOP853 relative tolerance. In 1 ms calls the call, not the tolerance,
        bounds most steps (1.20 steps/ms at 1e-10, 1.07 at 1e-8 over snap, flight and 1 s of
        landing), so the default costs little."""
        if start not in ('s1', 'paper'):
            raise ValueError(f"start must be 's1' or 'paper', got {start!r}")
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        for name, val in (('sample_rate_hz', sample_rate_hz),
                          ('quasistatic_rate_hz', quasistatic_rate_hz)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0.0):
                raise ValueError(f'{name} must be a positive number, got {val!r}')
        ratio = sample_rate_hz / quasistatic_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError('sample_rate_hz must be an integer multiple of quasistatic_rate_hz'
                             f' (got {sample_rate_hz} and {quasistatic_rate_hz})')
        if not (isinstance(rtol, (int, float)) and 1e-13 <= rtol <= 1e-4):
            raise ValueError(f'rtol must lie in [1e-13, 1e-4], got {rtol!r}')
        self.rtol = float(rtol)
        self.desc = desc
        self.case = case
        self.start = start
        self.sample_rate_hz = float(sample_rate_hz)
        self.quasistatic_rate_hz = float(quasistatic_rate_hz)
        self._ratio = int(round(ratio))
        p0 = PrbParameters.from_description(desc, case=case)
        self.theta_s1 = equilibrium_angle(p0, 's1')
        self.theta_s2 = equilibrium_angle(p0, 's2')
        if self.theta_s1 is None:
            raise CycleError('no cold S1 equilibrium on the tape rising branch: the design is '
                             'not bistable')
        if self.theta_s2 is None:
            raise CycleError('no cold S2 equilibrium on the post-buckled branch: the design is '
                             'not bistable')
        self.damping = damping_coefficient(desc, p0, self.theta_s2)
        self._p_free = p0
        self._p_damped = replace(p0, damping=self.damping)
        self._s_free = ScalarPrb(self._p_free)
        self._s_damped = ScalarPrb(self._p_damped)
        self._atol5 = [float(v) for v in ATOL * (self.rtol / RTOL)]
        self._atol3 = [self._atol5[0], self._atol5[1], self._atol5[4]]
        self.kinks = tape_kinks(p0)
        self.lock_rotation = p0.tape_law.lock_rotation
        self.buckled_rotation = buckled_rotation(p0)
        self.restitution = desc.full_cycle.touchdown_restitution
        self._m = p0.geometry.m
        self._g = p0.gravity
        self._m_ref = p0.tape_law.lock_moment
        self.reset()

    # -- state --------------------------------------------------------------------------
    def reset(self, start: str | None = None) -> None:
        """Back to the initial state (``start`` None: the constructor's)."""
        if start is not None:
            if start not in ('s1', 'paper'):
                raise ValueError(f"start must be 's1' or 'paper', got {start!r}")
            self.start = start
        self._t = 0.0
        th0 = self.theta_s1 if self.start == 's1' else float(self.desc.snap.start_angle)
        self._y = np.array([th0, 0.0, 0.0, 0.0, 0.0])
        self._contact = True
        self._f1_slack = False
        self._held = self.start == 'paper'
        self._released = False
        self._qs = self.start == 's1'          # at rest on the equilibrium
        self._qs_k = None
        self._phase = 'S1'
        self._xi = (0.0, 0.0)
        self._h = 1e-5
        self._calm_since = 0.0 if self.start == 's1' else None
        self._jumped = False
        self._buckled = False
        self._w_act = 0.0
        self._w_slack = 0.0
        self._w_impact = 0.0
        self._w_relax = 0.0
        self.events: list = []
        self.phase_log: list = [('S1', 0.0)]
        self.liftoff: CycleSample | None = None
        self.touchdown: CycleSample | None = None
        self.snap_onset_time = float('nan')
        self._e0 = self._energies()['mechanical']
        self._strain_ref = float(2.0 * self._strain(self.theta_s1))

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
    def state(self) -> CycleSample:
        return self._sample_of(self._point(self._y), self._t, self._phase)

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
        self.snap_onset_time = self._t
        self._buckled = True
        self._calm_since = None
        self._event('release')

    # -- energies ------------------------------------------------------------------------
    def _strain(self, theta):
        return self._s_free.strain_energy(float(theta))

    def _act_energy(self, theta, xi1, xi2, slack, k=None):
        s = self._s_free
        k = s.kinematics(float(theta)) if k is None else k
        e = s.f2_count * s.actuator_energy(k.x2, xi2)
        if not slack:
            e += s.f1_share * s.actuator_energy(k.x1, xi1)
        return e

    def _f1_energy(self, theta, xi1):
        s = self._s_free
        return s.f1_share * s.actuator_energy(s.kinematics(float(theta)).x1, xi1)

    def _energy_parts(self, y):
        """Half-model energies of the state y (5 numbers) at the current fractions."""
        s = self._s_free
        th, thd, z, zd = float(y[0]), float(y[1]), float(y[2]), float(y[3])
        k = s.kinematics(th)
        a_mass, _ = s.generalized_mass(k)
        m = self._m
        return {
            'strain': s.strain_energy(th),
            'actuator_elastic': self._act_energy(th, *self._xi, self._f1_slack, k),
            'kinetic': (0.5 * a_mass * thd * thd + m * (k.xb_d + k.xt_d) * thd * zd
                        + m * zd * zd),
            'gravity': m * self._g * (2.0 * z + k.xb + k.xt),
        }

    def _energies(self, y=None) -> dict:
        y = self._y if y is None else y
        half = self._energy_parts(y)
        out = {key: 2.0 * float(v) for key, v in half.items()}
        out['mechanical'] = sum(out.values())
        out['damping_dissipated'] = 2.0 * float(y[4])
        return out

    @property
    def ledger(self) -> dict:
        """Energies of the whole structure (J) and the closure residual."""
        e = self._energies()
        out = dict(e)
        out['initial_mechanical'] = self._e0
        out['actuator_work'] = 2.0 * self._w_act
        out['f1_slack_exchange'] = 2.0 * self._w_slack
        out['quasistatic_relaxation'] = 2.0 * self._w_relax
        out['impact_loss'] = 2.0 * self._w_impact
        res = (e['mechanical'] - self._e0 - out['actuator_work'] - out['f1_slack_exchange']
               + e['damping_dissipated'] + out['quasistatic_relaxation'] + out['impact_loss'])
        out['residual'] = res
        out['scale'] = self._strain_ref
        out['relative_residual'] = abs(res) / self._strain_ref
        return out

    # -- bookkeeping ---------------------------------------------------------------------
    def _event(self, name, **info):
        self.events.append({'name': name, 't': float(self._t), 'phase': self._phase,
                            'theta': float(self._y[0]), **info})

    def _set_phase(self, phase, t=None):
        if phase != self._phase:
            self._phase = phase
            self.phase_log.append((phase, float(self._t if t is None else t)))

    def _set_slack(self, slack: bool):
        if slack == self._f1_slack:
            return
        e = float(self._f1_energy(self._y[0], self._xi[0]))
        self._w_slack += -e if slack else e
        self._f1_slack = slack
        self._event('f1_slack' if slack else 'f1_taut', f1_energy=2.0 * e)

    def _set_fractions(self, xi1, xi2):
        if (xi1, xi2) == self._xi:
            return
        th = float(self._y[0])
        slack = self._f1_slack
        k = self._s_free.kinematics(th)
        before = self._act_energy(th, *self._xi, slack, k)
        after = self._act_energy(th, xi1, xi2, slack, k)
        self._w_act += after - before
        self._xi = (xi1, xi2)

    @property
    def _params(self) -> PrbParameters:
        return self._p_free if self._f1_slack else self._p_damped

    @property
    def _scalar(self) -> ScalarPrb:
        return self._s_free if self._f1_slack else self._s_damped

    # -- evaluation ----------------------------------------------------------------------
    def _point(self, y, contact=None, held=None):
        """The sample quantities at the state y (5 numbers) in the current mode: the
        values of _NUMERIC (in order), the inertial force A thdd + B thd^2 and the kinetic
        energy of the whole structure."""
        contact = self._contact if contact is None else contact
        held = self._held if held is None else held
        s = self._scalar
        xi1, xi2 = self._xi
        slack = self._f1_slack
        th, thd = float(y[0]), float(y[1])
        m = self._m
        k, a_mass, b_mass, q, f1, f2 = s.point(th, thd, xi1, xi2, not slack)
        if held or (self._qs and contact):
            thd = thdd = z = zd = zdd = 0.0
            lam = 2.0 * m * self._g
        elif contact:
            thdd, lam = s.contact_from(k, a_mass, b_mass, q, thd)
            z = zd = zdd = 0.0
        else:
            thdd, zdd = s.flight_from(k, a_mass, b_mass, q, thd)
            lam = 0.0
            z, zd = float(y[2]), float(y[3])
        w2 = thd * thd
        zb, vb = z + k.xb, zd + k.xb_d * thd
        ab = zdd + k.xb_d * thdd + k.xb_dd * w2
        zt, vt = z + k.xt, zd + k.xt_d * thd
        at = zdd + k.xt_d * thdd + k.xt_dd * w2
        ke_total = 2.0 * (0.5 * a_mass * w2 + m * (k.xb_d + k.xt_d) * thd * zd + m * zd * zd)
        vals = (th, thd, thdd, z, zd, zdd, zb, vb, ab, zt, vt, at,
                0.5 * (zb + zt), 0.5 * (vb + vt), 0.5 * (ab + at),
                0.5 * (2.0 * m * vb * vb + 2.0 * m * vt * vt), lam,
                k.x1, k.x1_d * thd, f1, k.x2, k.x2_d * thd, f2, s.tape_moment(th), k.m_leaf)
        return vals, a_mass * thdd + b_mass * w2, ke_total

    def _sample_of(self, point, t, phase) -> CycleSample:
        vals, _, ke = point
        return _new_sample((float(t), phase, bool(self._contact)) + vals
                           + (float(self._xi[0]), float(self._xi[1]), self._f1_slack,
                              self.quasistatic, ke))

    # -- grid ----------------------------------------------------------------------------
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
        self._integrate(t_target, out)
        return out

    # -- quasistatic projection ----------------------------------------------------------
    def _equilibrium_near(self, th0):
        """Newton on Q from th0 at the current fractions: (theta, K) or None."""
        s = self._scalar
        xi1, xi2 = self._xi
        f1 = not self._f1_slack

        def q_at(th):
            return s.generalized_force(th, 0.0, xi1, xi2, f1)
        kq = self._qs_k
        if kq is None:
            h = 1e-7
            kq = -(q_at(th0 + h) - q_at(th0 - h)) / (2 * h)
        if not kq > 0.0:
            return None
        th = th0
        q = q_at(th)
        for _ in range(12):
            if abs(q) < 1e-9 * self._m_ref:
                break
            step = q / kq
            th = th + step
            if abs(th - th0) > 10 * QS_MAX_SHIFT:
                return None
            q_new = q_at(th)
            if abs(step) > 1e-9:
                k_sec = -(q_new - q) / step          # secant update of the stiffness
                if k_sec > 0.0:
                    kq = k_sec
            q = q_new
        else:
            return None
        if abs(th - th0) > QS_MAX_SHIFT:
            return None
        if min(abs(th - r) for r in self.kinks) < KINK_MARGIN:
            return None
        return th, kq

    def _project(self, y=None) -> bool:
        """Project (y or the current state) on the equilibrium; book the released energy."""
        if not self._contact or self._phase not in ('S1', 'S2', 'RESETTING'):
            return False
        y = self._y if y is None else y
        found = self._equilibrium_near(float(y[0]))
        if found is None:
            self._qs_k = None
            return False
        th, self._qs_k = found
        if th == y[0] and y[1] == 0.0 and y[3] == 0.0:
            return True                       # already on the equilibrium
        new = np.array([th, 0.0, 0.0, 0.0, float(y[4])])
        e_old = sum(self._energy_parts(y).values())
        e_new = sum(self._energy_parts(new).values())
        self._w_relax += e_old - e_new
        self._y = new
        return True

    def _static(self, ta, tb, out):
        """Samples of the unchanging (held or projected) state on (ta, tb]: calm all along,
        so the classification is solved in closed form instead of point by point."""
        js = self._grid(ta, tb)
        if len(js):
            r = self.sample_rate_hz
            th = float(self._y[0])
            t_first = js[0] / r
            self._classify(t_first, th, True, 0.0, 0.0)      # starts the calm window
            t_s1 = None
            if self._phase == 'RESETTING' and th < self.lock_rotation:
                j_s1 = math.ceil((self._calm_since + SETTLE_WINDOW_S) * r - GRID_EPS)
                if j_s1 <= js[-1]:
                    t_s1 = max(j_s1, js[0]) / r
            ratio = self._ratio
            emit = range(-(-js[0] // ratio) * ratio, js[-1] + 1, ratio)
            if len(emit):
                point = self._point(self._y)
                phase = self._phase
                for j in emit:
                    t = j / r
                    out.append(self._sample_of(
                        point, t, 'S1' if t_s1 is not None and t >= t_s1 - TIME_EPS else phase))
            if t_s1 is not None:
                self._set_phase('S1', t_s1)
        self._t = float(tb)

    def _classify(self, t, th, contact, inertia, thd):
        """Settle / reset transitions at grid time t (no change of physics)."""
        calm = (contact and abs(inertia) < CALM_INERTIA * self._m_ref
                and abs(thd) < CALM_RATE)
        if not calm:
            self._calm_since = None
        elif self._calm_since is None:
            self._calm_since = t
        settled = calm and t - self._calm_since >= SETTLE_WINDOW_S - TIME_EPS
        ph = self._phase
        if ph == 'LANDED' and settled and not self._f1_slack:
            self._set_phase('S2', t)
        elif ph == 'SNAPPING' and settled and not self._f1_slack and self._buckled:
            self._set_phase('S2', t)
        elif ph == 'S2' and th < self.theta_s2 - RESET_DEPARTURE:
            self._set_phase('RESETTING', t)
        elif ph == 'RESETTING' and settled and th < self.lock_rotation:
            self._set_phase('S1', t)
        return settled

    # -- integration ---------------------------------------------------------------------
    def _rhs(self):
        """The right-hand side in the current mode, on plain floats: contact integrates
        (theta, theta_dot, W_damp) (z = z_dot = 0 exactly), flight all five components."""
        s = self._scalar
        xi1, xi2 = self._xi
        f1 = not self._f1_slack
        c = s.damping
        if self._contact:
            acc = s.contact

            def f(_t, y):
                w = y[1]
                return [w, acc(y[0], w, xi1, xi2, f1)[0], c * w * w]
        else:
            acc = s.flight

            def f(_t, y):
                w = y[1]
                thdd, zdd = acc(y[0], w, xi1, xi2, f1)
                return [w, thdd, y[3], zdd, c * w * w]
        return f

    def _event_values(self, y):
        """Event function values at state y (dict name -> value) for the current mode."""
        vals = {}
        th = float(y[0])
        for i, r in enumerate(self.kinks):
            vals[('kink', i)] = th - r
        sp = self._scalar
        k = sp.kinematics(th)
        if not self._f1_slack:
            vals['x1_zero'] = k.x1          # F1 law's breakpoint: slack below x1 = 0
        if sp.f2_count != 0.0:
            vals['x2_zero'] = k.x2
        if self._contact:
            _, lam = sp.contact(th, float(y[1]), *self._xi, not self._f1_slack)
            vals['liftoff'] = lam
            if self._phase == 'SNAPPING' and self._f1_slack and not self._jumped:
                vals['turnaround'] = float(y[1])
        else:
            vals['touchdown'] = float(y[2])
        return vals

    @staticmethod
    def _crossed(name, a, b):
        if isinstance(name, tuple) or name in _BREAKPOINTS:     # either direction
            return a != 0.0 and b != 0.0 and (a > 0.0) != (b > 0.0)
        if name == 'touchdown':
            return a >= 0.0 and b < 0.0
        return a > 0.0 and b <= 0.0 if name == 'turnaround' else a > 0.0 and b < 0.0

    def _locate(self, sol, name, ta, tb, ga):
        """Bisection on the dense output: the earliest time after the crossing."""
        lo, hi = ta, tb
        sa = ga > 0.0
        for _ in range(200):
            if hi - lo <= 1e-14 * max(1.0, abs(hi)):
                break
            mid = 0.5 * (lo + hi)
            g = self._event_values(sol(mid))[name]
            if name == 'touchdown':
                before = g >= 0.0
            elif name == 'turnaround':
                before = g > 0.0
            else:
                before = (g > 0.0) == sa and g != 0.0
            if before:
                lo = mid
            else:
                hi = mid
        return hi

    def _integrate(self, t_target, out):
        n_events = 0
        while self._t < t_target - TIME_EPS:
            contact = self._contact
            fun = self._rhs()
            y5 = [float(v) for v in self._y]
            if contact:
                y, atol = [y5[0], y5[1], y5[4]], self._atol3

                def full(v):
                    return [v[0], v[1], 0.0, 0.0, v[2]]
            else:
                y, atol = y5, self._atol5

                def full(v):
                    return v
            t = self._t
            f = fun(t, y)
            h_abs = min(self._h, t_target - t)
            rtol = self.rtol
            g_prev = self._event_values(y5)
            while True:
                step = _Step(fun, t, y, f, h_abs, t_target, rtol, atol, 5)

                def sol(tt, step=step):
                    return full(step(tt))
                y5_new = full(step.y)
                g_new = self._event_values(y5_new)
                hit = None
                for name, gb in g_new.items():
                    ga = g_prev.get(name)
                    if ga is not None and self._crossed(name, ga, gb):
                        te = self._locate(sol, name, step.t_old, step.t, ga)
                        if hit is None or te < hit[1]:
                            hit = (name, te, ga < 0.0)
                t_end = hit[1] if hit else step.t
                y_end = sol(t_end) if hit else y5_new
                t_qs = self._process(sol, step.t_old, t_end, out)
                if t_qs is not None:
                    self._static(t_qs, t_target, out)
                    return
                if step.h_next:
                    self._h = step.h_next
                self._t, self._y = float(t_end), np.array(y_end, dtype=float)
                if hit:
                    n_events += 1
                    if n_events > MAX_EVENTS_PER_CALL:
                        raise CycleError(f'more than {MAX_EVENTS_PER_CALL} events in one '
                                         f'advance near t = {self._t:.6f} s (chattering)')
                    self._apply(hit[0], hit[2])
                    break
                g_prev = g_new
                if step.t >= t_target:
                    self._t = t_target
                    return
                t, y, f, h_abs = step.t, step.y, step.f, step.h_next
        self._t = max(self._t, t_target)

    def _process(self, sol, ta, tb, out):
        """Samples and settle checks on the grid in (ta, tb]; the time of a quasistatic
        entry (the state is then projected) or None."""
        r = self.sample_rate_hz
        contact = self._contact
        for j in self._grid(ta, tb):
            t = j / r
            y = sol(t)
            point = self._point(y)
            settled = self._classify(t, y[0], contact, point[1], y[1])
            out.append(self._sample_of(point, t, self._phase))
            if settled and self._phase in ('S1', 'S2', 'RESETTING'):
                self._qs_k = None
                if self._project(y):
                    self._qs = True
                    self._t = t
                    return t
        return None

    def _apply(self, name, rising=True):
        """The event at self._t (state self._y): change mode, phase, ledger. ``rising``:
        the event function was negative before the crossing."""
        if isinstance(name, tuple):
            r = self.kinks[name[1]]
            up = rising
            kind = 'tape_breakpoint'
            if r == self.lock_rotation:
                kind = 'tape_unlock' if up else 'tape_lock'
            self._event(kind, rotation=r, up=bool(up))
            if kind == 'tape_unlock' and self._phase == 'S1':
                self._set_phase('SNAPPING')
                self.snap_onset_time = self._t
                self._event('snap_onset')
            if (up and r == self.buckled_rotation and self._phase == 'SNAPPING'
                    and not self._buckled):
                self._buckled = True
                self._set_slack(True)
            self._calm_since = None
            return
        if name == 'liftoff':
            self._contact = False
            self._y[2] = 0.0
            self._y[3] = 0.0
            if self._phase == 'SNAPPING':
                self._jumped = True
                self._set_phase('AIRBORNE')
                self.liftoff = self.state
                self._event('liftoff', ke_vertical=self.liftoff.ke_vertical)
            else:
                self._event('hop')
            self._calm_since = None
            return
        if name in _BREAKPOINTS:              # the step restarts on the breakpoint
            return
        if name == 'turnaround':
            self._set_slack(False)
            self._event('snap_turnaround')
            return
        if name == 'touchdown':
            self._impact()
            return
        raise AssertionError(name)

    def _impact(self):
        s = self._scalar
        th, thd, _, zd = (float(v) for v in self._y[:4])
        self._y[2] = 0.0
        k = s.kinematics(th)
        a_mass, _ = s.generalized_mass(k)
        d = self._m * (k.xb_d + k.xt_d)
        e = self.restitution if abs(zd) >= V_STICK else 0.0
        zd_new = -e * zd
        dz = zd_new - zd
        thd_new = thd - (d / a_mass) * dz
        t_before = s.kinetic_energy(th, thd, zd)
        t_after = s.kinetic_energy(th, thd_new, zd_new)
        self._w_impact += t_before - t_after
        self._y[1] = thd_new
        self._y[3] = zd_new
        first = self._phase == 'AIRBORNE'
        if first:
            self._set_phase('LANDED')
        self._event('touchdown', z_dot=zd, impact_loss=2.0 * (t_before - t_after))
        if self._f1_slack:
            self._set_slack(False)
        if zd_new > 0.0:
            self._contact = False
        else:
            self._contact = True
            self._y[3] = 0.0
            _, lam = self._scalar.contact(th, thd_new, *self._xi, not self._f1_slack)
            if lam < 0.0:
                self._contact = False
                self._event('hop')
        if first:
            self.touchdown = self.state
        self._calm_since = None


# ------------------------------------------------------------------------------------------
# Trajectory and the whole-run API
# ------------------------------------------------------------------------------------------
def _arrays(samples) -> dict:
    out = {}
    get = operator.attrgetter(*SAMPLE_FIELDS)
    columns = list(zip(*map(get, samples))) if samples else [()] * len(SAMPLE_FIELDS)
    for name, vals in zip(SAMPLE_FIELDS, columns):
        if name == 'phase':
            out[name] = np.array(vals, dtype=object)
        elif name in ('contact', 'f1_slack', 'quasistatic'):
            out[name] = np.array(vals, dtype=bool)
        else:
            out[name] = np.array(vals, dtype=float)
    return out


def _trajectory(h: dict, desc: Description, model, case, release_time, liftoff_time):
    m = desc.masses.lumped
    extras = {k: h[k] for k in ('theta', 'theta_dot', 'theta_ddot', 'z', 'z_dot',
                                'ground_force_per_foot', 'x1', 'f1_force', 'x2', 'f2_force',
                                'm_tape', 'm_leaf', 'xi1', 'xi2', 'phase')}
    return Trajectory(
        model=model, case=case, t=h['t'], contact=h['contact'],
        z_bottom=h['z_bottom'], v_bottom=h['v_bottom'], a_bottom=h['a_bottom'],
        z_top=h['z_top'], v_top=h['v_top'], a_top=h['a_top'],
        z_com=h['z_com'], v_com=h['v_com'], a_com=h['a_com'], ke_vertical=h['ke_vertical'],
        total_mass=4.0 * m, corner_mass=m, gravity=desc.environment.gravity,
        eq15_factor=desc.eq15_factor, release_time=release_time,
        event_liftoff_time=liftoff_time, extras=extras)


def samples_to_trajectory(samples, desc: Description, model: str = 'prb', case: str = 'with',
                          *, release_time: float | None = None,
                          event_liftoff_time: float | None = None) -> Trajectory:
    """A Trajectory from CycleSamples. ``release_time`` defaults to the first SNAPPING
    sample, ``event_liftoff_time`` to the first AIRBORNE sample (pass the event times of
    PrbCycle for the exact values)."""
    samples = list(samples)
    if not samples:
        raise ValueError('samples_to_trajectory needs at least one sample')
    h = _arrays(samples)
    if release_time is None:
        snap = np.nonzero(h['phase'] == 'SNAPPING')[0]
        release_time = float(h['t'][snap[0]]) if len(snap) else 0.0
    if event_liftoff_time is None:
        air = np.nonzero(h['phase'] == 'AIRBORNE')[0]
        event_liftoff_time = float(h['t'][air[0]]) if len(air) else float('nan')
    return _trajectory(h, desc, model, case, release_time, event_liftoff_time)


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
        return _trajectory(self.history, self.desc, 'prb', self.case,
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
    n_qs = cyc._ratio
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
    h = _arrays(samples)
    jump = _jump_metrics(cyc, h, desc)
    p0 = cyc._p_free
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
        'ke_vertical': lo.ke_vertical, 'eq17_height': lo.ke_vertical / (m4 * g),
        'v_com': lo.v_com, 'com_ballistic_height': lo.v_com ** 2 / (2.0 * g),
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
