"""The paper-mode snap of many designs at once (vectorised over designs, no rclpy).

:func:`batch_snap` integrates N designs (Geometry fields as arrays) with the same RK4 step as
:func:`jumper_sim_node.models.prb.snap.simulate_snap`
(``integrators.explicit.rk4_second_order_step`` on prb.dynamics' vectorised equations) and
locates each liftoff inside its step; the design sweep runs on it. Its march keeps a
working set of the designs still in contact (compacted as they lift off).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from jumper_description.design.description import Description, NitiSpring, TapeLaw
from jumper_sim_node.integrators.explicit import rk4_second_order_step
from jumper_sim_node.models.prb import dynamics as dyn
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics, mass_matrix
from jumper_sim_node.models.prb.snap import SnapError
from jumper_sim_node.models.trajectory import com_ballistic_height, eq17_height

#: Default step of batch_snap, s (t_lift and KE within ~1e-5 of converged; bench).
DEFAULT_BATCH_DT = 1e-4

# ------------------------------------------------------------------------------------------
# batch_snap
# ------------------------------------------------------------------------------------------
#: batch_snap status codes (BatchSnapResult.status) and their meaning.
BATCH_STATUS = {
    0: 'lifted off',
    1: 'no motion: the leaf moment does not beat the tape and actuator resistance',
    2: 'the feet are not pressed on the ground at release',
    3: 'no liftoff before t_end',
    4: 'theta left the valid range (below the start angle, past 90 deg or non-finite)',
}


@dataclass(frozen=True)
class BatchSnapResult:
    """Per-design results of batch_snap (arrays of shape (N,); NaN where not success)."""

    t_liftoff: np.ndarray     # s
    theta: np.ndarray         # rad, at liftoff (or where the design stopped)
    theta_dot: np.ndarray     # rad/s
    v_bottom: np.ndarray      # m/s
    v_top: np.ndarray         # m/s
    ke_vertical: np.ndarray   # J, Eq. 16 for the whole structure
    v_com: np.ndarray         # m/s
    total_mass: np.ndarray    # kg, 4 m
    success: np.ndarray       # bool
    status: np.ndarray        # int, keys of BATCH_STATUS
    steps: int                # time steps taken
    dt: float

    def eq17_height(self, g: float = 9.81) -> np.ndarray:
        return eq17_height(self.ke_vertical, self.total_mass, g)

    def com_height(self, g: float = 9.81) -> np.ndarray:
        return com_ballistic_height(self.v_com, g)


def stack_geometries(geometries) -> Geometry:
    """One Geometry whose fields are (N,) arrays, from N scalar Geometries."""
    geometries = list(geometries)
    if not geometries:
        raise SnapError('stack_geometries needs at least one Geometry')
    return Geometry(**{f.name: np.array([getattr(g, f.name) for g in geometries], dtype=float)
                       for f in fields(Geometry)})


def _take(p: dyn.PrbParameters, idx) -> dyn.PrbParameters:
    g = Geometry(**{f.name: getattr(p.geometry, f.name)[idx] for f in fields(Geometry)})
    return replace(p, geometry=g, f2_count=np.asarray(p.f2_count)[idx])


def batch_snap(geometry: Geometry, tape_law: TapeLaw, niti: NitiSpring, *,
               case: str = 'with', f2_count=1, gravity: float = 0.0, start_angle=None,
               dt: float = DEFAULT_BATCH_DT, t_end: float = 0.03, friction: float = 0.0,
               damping: float = 0.0) -> BatchSnapResult:
    """Paper-mode snaps of N designs at once: vectorised fixed-step RK4 on
    prb.dynamics.contact_acceleration (F1 off, xi = 0; ``friction`` mu at the feet and a
    viscous ``damping`` N m s/rad per half, both 0 by default; the Geometry's point masses).

    ``geometry``: a Geometry whose fields are scalars or arrays broadcasting to (N,) (see
    :func:`stack_geometries`, or ``Geometry.from_description(d)`` with fields replaced by
    arrays); ``tape_law`` and ``niti`` are shared by all designs; ``f2_count`` (F2 springs
    per half) and ``start_angle`` (rad; default the tape law's regain-stiffness angle, the
    paper's 5.075 deg) may be arrays too. ``case`` 'with' | 'without' as in simulate_snap.
    Liftoff is located inside its step for every design (vectorised Illinois root of lam on
    the re-integrated sub-step). Designs without liftoff get ``success=False``, a status
    code (BATCH_STATUS) and NaN results; nothing raises for a bad design.
    """
    if case not in ('with', 'without'):
        raise SnapError(f"case must be 'with' or 'without', got {case!r}")
    if not (dt > 0.0 and t_end > 0.0):
        raise SnapError(f'dt and t_end must be > 0, got dt={dt!r}, t_end={t_end!r}')
    p, th0 = _batch_parameters(geometry, tape_law, niti, case, f2_count, gravity,
                               tape_law.regain_stiffness_rotation if start_angle is None
                               else start_angle, damping, friction)

    def acc(th, w, pp=p):
        thdd, lam, _ = dyn.contact_acceleration(pp, th, w, 0.0, 0.0, f1_active=False)
        return thdd, lam

    def rk4(th, w, a1, h, pp=p):
        return rk4_second_order_step(lambda t_, w_: acc(t_, w_, pp), th, w, a1, h)

    with np.errstate(all='ignore'):
        status, th, w, a, t0, steps = _march(p, th0, acc, rk4, dt,
                                             math.ceil(t_end / dt - 1e-9), friction)
        ok = np.flatnonzero(status == 0)
        out_th = np.where(status == 0, np.nan, th)
        out_w = np.where(status == 0, np.nan, w)
        out_t = np.full(th0.size, np.nan)
        if ok.size:
            s = _locate_batch(acc, rk4, _take(p, ok), th[ok], w[ok], a[ok], float(dt))
            out_t[ok] = t0[ok] + s
            out_th[ok], out_w[ok] = rk4(th[ok], w[ok], a[ok], s, _take(p, ok))
        geo = p.geometry
        k = kinematics(geo, out_th)
        vb, vt = k.xb_d * out_w, k.xt_d * out_w
        ke = 2.0 * dyn.vertical_kinetic_energy(p, out_th, out_w)       # Eq. 16
        _, _, dm, _, mh, _ = mass_matrix(geo, k)
        success = status == 0
        nan = np.where(success, 1.0, np.nan)
    return BatchSnapResult(
        t_liftoff=out_t, theta=out_th, theta_dot=out_w, v_bottom=vb * nan, v_top=vt * nan,
        ke_vertical=ke * nan, v_com=dm * out_w / mh * nan, total_mass=2.0 * geo.half_mass,
        success=success, status=status, steps=steps, dt=float(dt))


def _batch_parameters(geometry, tape_law, niti, case, f2_count, gravity, start_angle,
                      damping, friction):
    """(PrbParameters with (N,) arrays, start angles (N,)) of the designs broadcast."""
    names = [f.name for f in fields(Geometry)]
    arrays = [np.asarray(getattr(geometry, n), dtype=float) for n in names]
    shape = np.broadcast_shapes(*(a.shape for a in arrays), np.shape(f2_count),
                                np.shape(start_angle))
    if len(shape) > 1:
        raise SnapError(f'batch_snap takes 1-D design arrays, got shape {shape}')
    n_des = int(np.prod(shape)) if shape else 1
    geo = Geometry(**{n: np.broadcast_to(a, (n_des,)).copy() for n, a in zip(names, arrays)})
    p = dyn.PrbParameters(geometry=geo, tape_law=tape_law, niti=niti,
                          f2_count=np.broadcast_to(np.asarray(f2_count, float),
                                                   (n_des,)).copy(),
                          f1_share=0.5, gravity=float(gravity),
                          unilateral=(case == 'without'), damping=float(damping),
                          friction=float(friction))
    return p, np.broadcast_to(np.asarray(start_angle, float), (n_des,)).copy()


def _march(p, th0, acc, rk4, dt, n_max, friction):
    """RK4 steps of every design until its ground force crosses zero (status 0, the state
    at the start of the crossing step kept for the location), it fails (1: no positive
    acceleration at the start, 2: no positive ground force, 4: a bad state) or n_max steps
    pass (3). Returns (status, theta, theta_dot, theta_ddot, t0, steps)."""
    n_des = th0.size
    th, w = th0.copy(), np.zeros(n_des)
    a, lam = acc(th, w)
    status = np.full(n_des, -1, dtype=int)        # -1: still running
    status[~(a > 0.0)] = 1
    status[(status == -1) & ~(lam > 0.0)] = 2
    t0 = np.zeros(n_des)                          # start time of the crossing step
    steps = 0
    # working set: the designs still in contact; compacted as designs lift off so the
    # cost per step follows the number of running designs (no per-design Python loop)
    idx = np.flatnonzero(status == -1)
    q, ths, ws, as_, th0s = _take(p, idx), th[idx], w[idx], a[idx], th0[idx]
    run = np.ones(idx.size, dtype=bool)
    while idx.size and steps < n_max:
        th1, w1 = rk4(ths, ws, as_, dt, q)
        a1, lam1 = acc(th1, w1, q)
        crossed = run & (lam1 <= 0.0)
        bad = run & ~crossed & ~((th1 >= th0s - 1e-12) & (th1 < 0.5 * math.pi)
                                 & np.isfinite(th1) & np.isfinite(w1)
                                 & ((w1 >= 0.0) | (friction == 0.0)))   # stuck feet
        if np.any(crossed):          # keep the step-start state: located below
            gi = idx[crossed]
            status[gi], t0[gi] = 0, steps * dt
            th[gi], w[gi], a[gi] = ths[crossed], ws[crossed], as_[crossed]
        if np.any(bad):
            gi = idx[bad]
            status[gi], th[gi], w[gi] = 4, th1[bad], w1[bad]
        run &= ~(crossed | bad)
        ths = np.where(run, th1, ths)
        ws = np.where(run, w1, ws)
        as_ = np.where(run, a1, as_)
        steps += 1
        if run.sum() < 0.75 * run.size:
            keep = np.flatnonzero(run)
            idx, ths, ws, as_, th0s = idx[keep], ths[keep], ws[keep], as_[keep], th0s[keep]
            q = _take(q, keep)
            run = np.ones(idx.size, dtype=bool)
    gi = idx[run]
    status[gi], th[gi], w[gi] = 3, ths[run], ws[run]
    return status, th, w, a, t0, steps


def _locate_batch(acc, rk4, q, ths, ws, as_, dt, max_iter=50):
    """Vectorised Illinois (modified regula falsi) root in s in [0, dt] of
    lam(RK4 step of length s) for designs with lam(0) > 0 >= lam(dt); each design stops
    iterating when its bracket is below 1e-12 dt or its estimate has settled."""
    n = ths.size
    lo, hi = np.zeros(n), np.full(n, dt)
    flo = acc(ths, ws, q)[1]
    fhi = acc(*rk4(ths, ws, as_, dt, q), q)[1]
    s = np.where(fhi == 0.0, dt, 0.5 * dt)
    side = np.zeros(n, dtype=int)
    todo = np.flatnonzero(fhi != 0.0)
    tol = 1e-12 * dt
    for _ in range(max_iter):
        if not todo.size:
            break
        qq = _take(q, todo)
        l, h, fl, fh, sd = lo[todo], hi[todo], flo[todo], fhi[todo], side[todo]
        den = fl - fh
        sn = np.where(den > 0.0, (l * (-fh) + h * fl) / np.where(den > 0.0, den, 1.0),
                      0.5 * (l + h))
        sn = np.clip(sn, l, h)
        fs = acc(*rk4(ths[todo], ws[todo], as_[todo], sn, qq), qq)[1]
        right = fs <= 0.0                      # root in [l, sn]
        fl = np.where(~right, fs, np.where(sd == 1, 0.5 * fl, fl))
        fh = np.where(right, fs, np.where(sd == -1, 0.5 * fh, fh))
        l, h = np.where(right, l, sn), np.where(right, sn, h)
        settled = (np.abs(sn - s[todo]) <= tol) | (h - l <= tol) | (fs == 0.0)
        lo[todo], hi[todo], flo[todo], fhi[todo] = l, h, fl, fh
        side[todo], s[todo] = np.where(right, 1, -1), sn
        todo = todo[~settled]
    return s


def batch_snap_description(desc: Description, *, case: str = 'with', gravity: float = 0.0,
                           f2_springs_per_half=None, dt: float = DEFAULT_BATCH_DT,
                           t_end: float = 0.03, **geometry_arrays) -> BatchSnapResult:
    """batch_snap over ``desc`` (its losses included) with Geometry fields (SI) replaced by
    arrays, e.g.
    ``batch_snap_description(d, case='with', alpha=np.radians(np.linspace(50, 60, 101)))``."""
    names = {f.name for f in fields(Geometry)}
    unknown = set(geometry_arrays) - names
    if unknown:
        raise SnapError(f'unknown Geometry field(s) {", ".join(sorted(unknown))} '
                        f'(known: {", ".join(sorted(names))})')
    g = replace(Geometry.from_description(desc),
                **{k: np.asarray(v, dtype=float) for k, v in geometry_arrays.items()})
    f2 = (desc.actuation.f2_springs_per_half if f2_springs_per_half is None
          else f2_springs_per_half)
    return batch_snap(g, desc.tape_law, desc.actuation.niti, case=case, f2_count=f2,
                      gravity=gravity, start_angle=desc.snap.start_angle, dt=dt, t_end=t_end,
                      friction=desc.losses.foot_friction,
                      damping=2.0 * desc.losses.fold_damping)


__all__ = ['BATCH_STATUS', 'DEFAULT_BATCH_DT', 'BatchSnapResult', 'batch_snap',
           'batch_snap_description', 'stack_geometries']
