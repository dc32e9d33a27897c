"""The paper's 1-DOF dynamic snap (Santer Sec. 3.4, Eqs. 13-17); many designs: prb.batch.

The structure is released at rest from ``desc.snap.start_angle`` (absolute theta), F1 exerts
no force (the folds outrun the contracting actuator), the F2 spring(s) resist by Eq. 2
('with' reset actuation) or not at all ('without', F_cold = 0). The feet stay on the ground
until liftoff: the first crossing of the ground force per foot

    lam = m (xdd_b + xdd_t) + 2 m g          (prb.dynamics.contact_acceleration)

from positive to zero (with g = 0 this is Eq. 15's R = -(b/(b+2 L2)) m (xdd_b + xdd_t)
rising from negative to zero). ``gravity=0.0`` reproduces the paper's Eq. 4 exactly; the twin
passes ``desc.environment.gravity``.

Integrators
-----------
* ``'rk4'``: the paper's fixed-step classical Runge-Kutta. The liftoff is located INSIDE the
  step: the root in s of lam(RK4 step of length s from the last accepted state), by Brent's
  method, so the located state is itself an RK4 state (same order of accuracy as the steps).
* ``'adaptive'``: scipy's DOP853 with tight tolerances and a terminal event on lam, as a
  cross-check.

One formulation: the equations of motion are those of prb.dynamics. The hot loop of the
scalar RK4 uses :func:`scalar_model`, prb.dynamics.ScalarPrb (the plain-``math`` fast path,
held equal to the vectorised functions to 1e-12) bound to the snap (F1 inactive, xi = 0);
every output series is recomputed from the integrated states with prb.dynamics itself.
:func:`jumper_sim_node.models.prb.batch.batch_snap` steps arrays of designs with the same RK4
(integrators.explicit.rk4_second_order_step).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from jumper_description.design.description import Description
from jumper_sim_node.integrators.explicit import rk4_march, rk4_second_order_step
from jumper_sim_node.models.prb import dynamics as dyn
from jumper_sim_node.models.prb.kinematics import (
    centre_of_mass,
    kinematics,
    mass_height,
    mass_matrix,
)
from jumper_sim_node.models.trajectory import (
    Trajectory,
    com_ballistic_height,
    eq15_contact_force,
    eq17_height,
)

#: Default RK4 step, s: the coarsest power-of-ten-ish step at which the whole-structure
#: energy T + V is conserved to 1e-9 (relative to the kinetic energy at liftoff) in both
#: cases (see README "Paper-mode snap"; the liftoff time and KE converge to 0.1 % at far
#: coarser steps, see bench/bench_prb_snap.py).
DEFAULT_DT = 5e-5
#: Tolerances of the adaptive cross-check.
ADAPTIVE_RTOL = 1e-12
ADAPTIVE_ATOL = 1e-14


class SnapError(ValueError):
    """A design (or request) for which the paper-mode snap has no liftoff."""


# ------------------------------------------------------------------------------------------
# Parameters and the scalar fast path
# ------------------------------------------------------------------------------------------
def snap_parameters(desc: Description, case: str = 'with', *, gravity: float = 0.0,
                    f2_springs_per_half: float | None = None) -> dyn.PrbParameters:
    """PrbParameters of the paper-mode snap (F1 off is a call argument). The losses of
    ``desc.losses`` are in (all off by default: the paper's lossless Eq. 4): parasitic and
    spring masses, fold damping and exact Coulomb friction at the feet."""
    if case not in ('with', 'without'):
        raise SnapError(f"case must be 'with' or 'without', got {case!r}")
    if not (isinstance(gravity, (int, float)) and math.isfinite(gravity) and gravity >= 0.0):
        raise SnapError(f'gravity must be a finite number >= 0, got {gravity!r}')
    if f2_springs_per_half is not None and not (
            isinstance(f2_springs_per_half, (int, float)) and f2_springs_per_half >= 0):
        raise SnapError(f'f2_springs_per_half must be >= 0, got {f2_springs_per_half!r}')
    return dyn.PrbParameters.from_description(desc, case=case, gravity=float(gravity),
                                              f2_springs_per_half=f2_springs_per_half)


def scalar_model(p: dyn.PrbParameters):
    """(contact, flight): plain-float accelerations of the snap (F1 off, xi = 0), bound from
    prb.dynamics.ScalarPrb (the one scalar fast path).

    ``contact(theta, theta_dot) -> (theta_ddot, lam)`` and
    ``flight(theta, theta_dot) -> (theta_ddot, z_ddot)``, the same equations as
    prb.dynamics.contact_acceleration / flight_acceleration with ``f1_active=False``.
    """
    s = dyn.ScalarPrb(p)
    c, f = s.contact, s.flight

    def contact(th, thd):
        return c(th, thd, 0.0, 0.0, False)

    def flight(th, thd):
        return f(th, thd, 0.0, 0.0, False)
    return contact, flight


# ------------------------------------------------------------------------------------------
# Results
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Liftoff:
    """State at the located liftoff (half-model corner velocities; KE of the whole
    structure, Eq. 16)."""

    t: float             # s from release
    theta: float         # rad
    theta_dot: float     # rad/s
    v_bottom: float      # m/s
    v_top: float         # m/s
    ke_vertical: float   # J, Eq. 16: m (v_t^2 + v_b^2) (all point masses' vertical KE)
    total_mass: float    # kg, 4 m (+ the parasitic masses)
    v_centre: float | None = None   # m/s, centre of mass (None: the corners' mean)

    @property
    def v_com(self) -> float:
        return 0.5 * (self.v_bottom + self.v_top) if self.v_centre is None else self.v_centre

    def eq17_height(self, g: float = 9.81) -> float:
        """Eq. 17: U_KE / (4 m g), m (all vertical KE into height)."""
        return eq17_height(self.ke_vertical, self.total_mass, g)

    def com_height(self, g: float = 9.81) -> float:
        """Ballistic centre-of-mass height v_com^2 / (2 g), m."""
        return com_ballistic_height(self.v_com, g)


@dataclass(frozen=True)
class SnapResult:
    trajectory: Trajectory
    liftoff: Liftoff
    steps: int                 # integrator steps (RK4: fixed steps incl. the located one)
    integrator: str            # 'rk4' | 'adaptive'
    dt: float                  # RK4 step, s (nan for adaptive)
    case: str
    gravity: float
    f2_springs_per_half: float
    kinetic_energy: np.ndarray    # J, whole structure, at trajectory.t
    potential_energy: np.ndarray  # J, whole structure (leaves, tapes, F2 springs, gravity)

    @property
    def energy_drift(self) -> float:
        """max |E - E0| over the contact samples / KE at liftoff (E = T + V)."""
        c = np.asarray(self.trajectory.contact, dtype=bool)
        e = self.kinetic_energy[c] + self.potential_energy[c]
        ke = float(self.kinetic_energy[c][-1])
        return float(np.max(np.abs(e - e[0])) / ke)


# ------------------------------------------------------------------------------------------
# simulate_snap
# ------------------------------------------------------------------------------------------
def _fly(flight, y, duration, dt):
    """The flight state (theta, theta_dot, z, z_dot) after ``duration`` by RK4 steps of at
    most dt."""
    def f(s):
        thdd, zdd = flight(s[0], s[1])
        return (s[1], thdd, s[3], zdd)
    n = max(1, math.ceil(duration / dt - 1e-9))
    return rk4_march(f, tuple(y), duration / n, n)


class _Checker:
    """The validity checks shared by both integrators (one-line SnapError messages).
    ``friction``: the feet's Coulomb friction is on, so a snap whose theta_dot falls to zero
    before liftoff sticks there (the integrators use the forward-slip law)."""

    def __init__(self, th0, t_end, friction=False):
        self.th0, self.t_end, self.friction = th0, t_end, friction

    def state(self, t, th, w):
        if not (math.isfinite(th) and math.isfinite(w)):
            raise SnapError(f'the snap state became non-finite at t = {t * 1e3:.3f} ms')
        if self.friction and w < 0.0:
            raise SnapError(f'the feet stuck (friction) at t = {t * 1e3:.3f} ms before '
                            'lifting off: no jump')
        if th < self.th0 - 1e-12:
            raise SnapError(f'the structure reversed below the start angle '
                            f'{math.degrees(self.th0):.3f} deg at t = {t * 1e3:.3f} ms '
                            'before lifting off: no jump')
        if th >= 0.5 * math.pi:
            raise SnapError(f'theta passed 90 deg at t = {t * 1e3:.3f} ms without liftoff')

    def timeout(self):
        raise SnapError(f'no liftoff before t_end = {self.t_end * 1e3:.3f} ms')


def simulate_snap(desc: Description, case: str = 'without', *, integrator: str = 'rk4',
                  dt: float | None = None, gravity: float = 0.0,
                  f2_springs_per_half: float | None = None,
                  sample_rate_hz: float | None = None, t_end: float = 0.03) -> SnapResult:
    """The paper-mode dynamic snap from release at rest to the located liftoff.

    ``case``: 'without' (F_cold = 0 on the F2 springs) or 'with' (Eq. 2). ``gravity``: 0
    is the paper's Eq. 4; pass ``desc.environment.gravity`` for the twin.
    ``f2_springs_per_half``: None = the description's count (1); 2 = the paper's literal
    2*F2. ``sample_rate_hz``: sample the trajectory on t = k / rate up to and including the
    first sample after liftoff (integrated exactly to the grid points; after liftoff the
    flight equations run); None: the integrator's own steps, ending at the liftoff.
    ``dt`` is the RK4 step (ignored by 'adaptive'). Trajectory extras (arrays at t):
    theta, theta_dot, theta_ddot, z_feet (foot height, > 0 in flight), ground_force_per_foot
    (lam, the vertical momentum balance), eq15_R (Eq. 15 with its moment factor), and
    kinetic_energy / potential_energy of the whole structure.
    Raises SnapError for a design or request without a liftoff.
    """
    p = snap_parameters(desc, case, gravity=gravity, f2_springs_per_half=f2_springs_per_half)
    if integrator not in ('rk4', 'adaptive'):
        raise SnapError(f"integrator must be 'rk4' or 'adaptive', got {integrator!r}")
    if dt is None:
        dt = DEFAULT_DT
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
        raise SnapError(f'dt must be a positive number, got {dt!r}')
    if not (isinstance(t_end, (int, float)) and t_end > 0.0 and math.isfinite(t_end)):
        raise SnapError(f't_end must be a positive number, got {t_end!r}')
    if sample_rate_hz is not None and not (
            isinstance(sample_rate_hz, (int, float)) and math.isfinite(sample_rate_hz)
            and sample_rate_hz > 0.0):
        raise SnapError(f'sample_rate_hz must be a positive number, got {sample_rate_hz!r}')
    contact, flight = scalar_model(p)
    th0 = float(desc.snap.start_angle)
    a0, lam0 = contact(th0, 0.0)
    if not a0 > 0.0:
        m_ls = desc.leaf.bending_stiffness * desc.leaf_turning_angle(th0) / desc.leaf.length
        raise SnapError(f'no motion: at release the leaf moment (2 M_ls = {2e3 * m_ls:.1f} N mm)'
                        ' does not beat the tape, actuator and friction resistance '
                        f'(theta_ddot = {a0:.3g} rad/s^2)')
    if not lam0 > 0.0:
        raise SnapError(f'the feet are not pressed on the ground at release (lam = {lam0:.3g}'
                        ' N): the paper-mode snap needs a compressive ground force')
    check = _Checker(th0, float(t_end), p.friction > 0.0)
    if integrator == 'rk4':
        t, th, w, z, zd, cont, lift, steps = _run_rk4(contact, flight, th0, a0, lam0, float(dt),
                                                    float(t_end), sample_rate_hz, check)
        used_dt = float(dt)
    else:
        t, th, w, z, zd, cont, lift, steps = _run_adaptive(contact, flight, th0, float(dt),
                                                         float(t_end), sample_rate_hz, check)
        used_dt = float('nan')
    return _result(desc, p, case, integrator, used_dt, steps, t, th, w, z, zd, cont, lift)


def _run_rk4(contact, flight, th0, a0, lam0, dt, t_end, rate, check):  # noqa: PLR0917  (the RK4 march's state and step)
    """RK4 steps of dt from release, the liftoff located inside its step (the root in s of
    lam after a step of length s, by Brent's method: the located state is itself an RK4
    state). Samples: every step (``rate`` None: grid point k at k dt, ending at the
    liftoff) or the grid k / rate (each interval in steps of at most dt, ending at the first
    grid point after the liftoff, reached in flight)."""
    ts, ths, ws, zs, zds, cs = [0.0], [th0], [0.0], [0.0], [0.0], [True]
    th, w, a = th0, 0.0, a0
    steps = 0

    def locate(h):
        """Root in s of lam after an RK4 step of length s from (th, w): (s, th, w)."""
        def f(s):
            ths_, ws_ = rk4_second_order_step(contact, th, w, a, s)
            return contact(ths_, ws_)[1]
        if f(h) == 0.0:
            s = h
        else:
            s = brentq(f, 0.0, h, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
        th_l, w_l = rk4_second_order_step(contact, th, w, a, s)
        return s, th_l, w_l

    if rate is None:
        nsub = 1

        def grid_time(k):
            return k * dt

        def step_of(k):
            return dt
    else:
        nsub = max(1, math.ceil(1.0 / rate / dt - 1e-9))

        def grid_time(k):
            return k / rate

        def step_of(k):
            return ((k + 1) / rate - k / rate) / nsub
    k = 0
    while True:
        tk = grid_time(k)
        if tk >= t_end:
            check.timeout()
        h = step_of(k)
        for j in range(nsub):
            t0 = tk + j * h
            th1, w1 = rk4_second_order_step(contact, th, w, a, h)
            a1, lam1 = contact(th1, w1)
            steps += 1
            if lam1 <= 0.0:
                s, th_l, w_l = locate(h)
                tl = t0 + s
                check.state(tl, th_l, w_l)
                if rate is None:                   # the located liftoff is the last sample
                    ts.append(tl), ths.append(th_l), ws.append(w_l)
                    zs.append(0.0), zds.append(0.0), cs.append(True)
                    return ts, ths, ws, zs, zds, cs, (tl, th_l, w_l), steps
                # first grid point strictly after the liftoff, reached in flight
                kn = k + 1
                while kn / rate <= tl:
                    kn += 1
                y = _fly(flight, (th_l, w_l, 0.0, 0.0), kn / rate - tl, dt)
                ts.append(kn / rate), ths.append(y[0]), ws.append(y[1])
                zs.append(y[2]), zds.append(y[3]), cs.append(False)
                return ts, ths, ws, zs, zds, cs, (tl, th_l, w_l), steps
            check.state(t0 + h, th1, w1)
            th, w, a = th1, w1, a1
        k += 1
        ts.append(grid_time(k)), ths.append(th), ws.append(w)
        zs.append(0.0), zds.append(0.0), cs.append(True)


def _run_adaptive(contact, flight, th0, dt, t_end, rate, check):
    def rhs(_t, y):
        return (y[1], contact(y[0], y[1])[0])

    def lift(_t, y):
        return contact(y[0], y[1])[1]
    lift.terminal, lift.direction = True, -1.0

    def below(_t, y):
        return y[0] - (check.th0 - 1e-9)
    below.terminal, below.direction = True, -1.0

    def vertical(_t, y):
        return y[0] - 0.5 * math.pi
    vertical.terminal, vertical.direction = True, 1.0

    sol = solve_ivp(rhs, (0.0, t_end), (th0, 0.0), method='DOP853', rtol=ADAPTIVE_RTOL,
                    atol=ADAPTIVE_ATOL, events=(lift, below, vertical),
                    dense_output=rate is not None)
    if sol.status == -1:
        raise SnapError(f'adaptive integration failed: {sol.message}')
    if len(sol.t_events[1]) or len(sol.t_events[2]):
        te = sol.t[-1]
        check.state(te, (check.th0 - 1.0) if len(sol.t_events[1]) else 2.0, 0.0)
    if not len(sol.t_events[0]):
        check.timeout()
    tl = float(sol.t_events[0][0])
    yl = sol.y_events[0][0]
    steps = len(sol.t) - 1
    if rate is None:
        ts = list(sol.t[:-1]) + [tl]
        ths = list(sol.y[0, :-1]) + [float(yl[0])]
        ws = list(sol.y[1, :-1]) + [float(yl[1])]
        n = len(ts)
        return ts, ths, ws, [0.0] * n, [0.0] * n, [True] * n, (tl, yl[0], yl[1]), steps
    kmax = 0
    while (kmax + 1) / rate <= tl:
        kmax += 1
    tg = np.arange(kmax + 1) / rate
    yg = sol.sol(tg)
    ts, ths, ws = list(tg), list(yg[0]), list(yg[1])
    tn = (kmax + 1) / rate

    def frhs(_t, y):
        thdd, zdd = flight(y[0], y[1])
        return (y[1], thdd, y[3], zdd)
    fs = solve_ivp(frhs, (tl, tn), (float(yl[0]), float(yl[1]), 0.0, 0.0), method='DOP853',
                   rtol=ADAPTIVE_RTOL, atol=ADAPTIVE_ATOL)
    y = fs.y[:, -1]
    n = len(ts)
    return (ts + [tn], ths + [float(y[0])], ws + [float(y[1])], [0.0] * n + [float(y[2])],
            [0.0] * n + [float(y[3])], [True] * n + [False], (tl, yl[0], yl[1]), steps)


def _result(desc, p, case, integrator, dt, steps, t, th, w, z, zd, cont, lift  # noqa: PLR0913, PLR0917  (the fields of a SnapResult)
            ) -> SnapResult:
    t, th, w = np.asarray(t, float), np.asarray(th, float), np.asarray(w, float)
    z, zd, cont = np.asarray(z, float), np.asarray(zd, float), np.asarray(cont, bool)
    g = p.geometry
    m = g.m
    k = kinematics(g, th)
    thdd_c, lam, _ = dyn.contact_acceleration(p, th, w, 0.0, 0.0, f1_active=False, k=k)
    thdd_f, zdd_f, _ = dyn.flight_acceleration(p, th, w, 0.0, 0.0, f1_active=False, k=k)
    thdd = np.where(cont, thdd_c, thdd_f)
    zdd = np.where(cont, 0.0, zdd_f)
    lam = np.where(cont, lam, 0.0)
    z_b, z_t = z + k.xb, z + k.xt
    v_b, v_t = zd + k.xb_d * w, zd + k.xt_d * w
    a_b = zdd + k.xb_d * thdd + k.xb_dd * w * w
    a_t = zdd + k.xt_d * thdd + k.xt_dd * w * w
    _, _, dm, em, mh, _ = mass_matrix(g, k)    # every point mass (corner lumps + losses)
    ke_v = 2.0 * dyn.vertical_kinetic_energy(p, th, w, zd, k=k)      # Eq. 16
    z_c, v_c, a_c = centre_of_mass(mass_height(g.m, g.extra_masses, k.xb, k.xt, k.y_d), dm,
                                   em, mh, z, zd, zdd, w, thdd)
    kin = 2.0 * dyn.kinetic_energy(p, th, w, zd, k=k)
    pot = 2.0 * dyn.potential_energy(p, th, z, 0.0, 0.0, f1_active=False, k=k)
    factor = g.eq15_factor
    traj = Trajectory(
        model='prb', case=case, t=t, contact=cont,
        z_bottom=z_b, v_bottom=v_b, a_bottom=a_b, z_top=z_t, v_top=v_t, a_top=a_t,
        z_com=z_c, v_com=v_c, a_com=a_c,
        ke_vertical=ke_v, total_mass=2.0 * float(g.half_mass), corner_mass=m,
        gravity=p.gravity,
        eq15_factor=factor, release_time=0.0, event_liftoff_time=float(lift[0]),
        extras={'theta': th, 'theta_dot': w, 'theta_ddot': thdd, 'z_feet': z,
                'ground_force_per_foot': lam,
                'eq15_R': np.where(cont, eq15_contact_force(factor, m, a_b, a_t), 0.0),
                'kinetic_energy': kin, 'potential_energy': pot})
    tl, thl, wl = (float(v) for v in lift)
    kl = kinematics(g, thl)
    vb, vt = float(kl.xb_d * wl), float(kl.xt_d * wl)
    _, _, dm, _, mh, _ = mass_matrix(g, kl)
    lo = Liftoff(t=tl, theta=thl, theta_dot=wl, v_bottom=vb, v_top=vt,
                 ke_vertical=float(2.0 * dyn.vertical_kinetic_energy(p, thl, wl, k=kl)),
                 total_mass=float(2.0 * mh), v_centre=float(dm * wl / mh))
    return SnapResult(trajectory=traj, liftoff=lo, steps=int(steps), integrator=integrator,
                      dt=dt, case=case, gravity=float(p.gravity),
                      f2_springs_per_half=float(p.f2_count), kinetic_energy=kin,
                      potential_energy=pot)


__all__ = ['DEFAULT_DT', 'Liftoff', 'SnapError', 'SnapResult',
           'scalar_model', 'simulate_snap', 'snap_parameters']
