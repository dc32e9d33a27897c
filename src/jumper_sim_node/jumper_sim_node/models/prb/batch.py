"""The paper-mode snap of many designs at once (no rclpy).

:func:`batch_snap` integrates N designs (Geometry fields as arrays) with the same RK4 step as
:func:`jumper_sim_node.models.prb.snap.simulate_snap`
(``integrators.explicit.rk4_second_order_step`` on prb.dynamics' equations) and locates
each liftoff inside its step; the design sweep and optimize run on it. The march is
compiled (:mod:`jumper_sim_node.models.prb.batch_kernel`, numba, on the same equation
functions as the scalar path): each design is stepped until its own liftoff, so a batch
costs the sum of its designs' steps, not its slowest design's steps times a fixed numpy
overhead. The figures at liftoff are evaluated here, vectorised, by prb.kinematics and
prb.dynamics.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields, replace

import numpy as np

from jumper_description.design.description import Description, NitiSpring, TapeLaw
from jumper_sim_node.laws.tape import tape_spring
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


def batch_snap(geometry: Geometry, tape_law: TapeLaw, niti: NitiSpring, *,  # noqa: PLR0913  (the batch's options, by keyword)
               case: str = 'with', f2_count=1, gravity: float = 0.0, start_angle=None,
               dt: float = DEFAULT_BATCH_DT, t_end: float = 0.03, friction: float = 0.0,
               damping: float = 0.0) -> BatchSnapResult:
    """Paper-mode snaps of N designs at once: fixed-step RK4 on prb.dynamics' contact
    equations (F1 off, xi = 0; ``friction`` mu at the feet and a viscous ``damping``
    N m s/rad per half, both 0 by default; the Geometry's point masses), compiled
    (:mod:`jumper_sim_node.models.prb.batch_kernel`: each design stops at its own liftoff).

    ``geometry``: a Geometry whose fields are scalars or arrays broadcasting to (N,) (see
    :func:`stack_geometries`, or ``Geometry.from_description(d)`` with fields replaced by
    arrays); ``tape_law`` and ``niti`` are shared by all designs; ``f2_count`` (F2 springs
    per half) and ``start_angle`` (rad; default the tape law's regain-stiffness angle, the
    paper's 5.075 deg) may be arrays too. ``case`` 'with' | 'without' as in simulate_snap.
    Liftoff is located inside its step for every design (Illinois root of lam on the
    re-integrated sub-step). Designs without liftoff get ``success=False``, a status code
    (BATCH_STATUS) and NaN results; nothing raises for a bad design.
    """
    if case not in ('with', 'without'):
        raise SnapError(f"case must be 'with' or 'without', got {case!r}")
    if not (dt > 0.0 and t_end > 0.0):
        raise SnapError(f'dt and t_end must be > 0, got dt={dt!r}, t_end={t_end!r}')
    p, th0 = _batch_parameters(geometry, tape_law, niti, case, f2_count, gravity,
                               tape_law.regain_stiffness_rotation if start_angle is None
                               else start_angle, damping, friction)
    status, out_th, out_w, out_t, steps = _run_kernel(p, th0, float(dt),
                                                      math.ceil(t_end / dt - 1e-9))
    with np.errstate(all='ignore'):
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
        success=success, status=status, steps=int(steps), dt=float(dt))


def _run_kernel(p: dyn.PrbParameters, th0, dt: float, n_max: int):
    """(status, theta, theta_dot, t_liftoff, steps) of batch_kernel.snap_designs for the
    parameters' (N,) arrays (imported here: numba loads only when a batch runs)."""
    from jumper_sim_node.models.prb import batch_kernel as kern
    g = p.geometry
    law = tape_spring(p.tape_law)
    extra = g.extra_masses
    extras = None if extra is None else np.ascontiguousarray(
        np.stack(np.broadcast_arrays(*extra)), dtype=float)
    with np.errstate(all='ignore'):
        mu_lever = np.ascontiguousarray(p.friction * g.foot_lever, dtype=float)
    return kern.snap_designs(
        th0, tuple(np.ascontiguousarray(getattr(g, f), dtype=float)
                   for f in ('a', 'b', 'alpha', 'l1', 'l2', 'l0', 'ei')),
        np.ascontiguousarray(g.m, dtype=float), extras,
        tuple(np.ascontiguousarray(t, dtype=float) for t in law.table[:3]),   # one signature
        kern.spring_fields(p.niti), bool(p.unilateral),
        np.ascontiguousarray(p.f2_count, dtype=float), float(p.f1_share), float(p.gravity),
        float(p.damping), float(p.friction), mu_lever, float(p.slip_rate), dt, int(n_max))


def _batch_parameters(geometry, tape_law, niti, case, f2_count, gravity, start_angle,  # noqa: PLR0917  (the batch's parameters, in the order of the call above)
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


def warm_cache() -> str:
    """Compile the kernel's two forms (without and with extra masses) into the JIT cache
    (``make build``: no test or user run pays the cold compile). Returns the cache's root."""
    from jumper_description.design.description import load_description
    from jumper_sim_node.integrators import jit
    d = load_description()
    batch_snap_description(d, case='with', t_end=1e-3)
    batch_snap_description(d, case='with', t_end=1e-3, m_top=np.array([1e-4]))
    return str(jit.ROOT)


__all__ = ['BATCH_STATUS', 'DEFAULT_BATCH_DT', 'BatchSnapResult', 'batch_snap',
           'batch_snap_description', 'stack_geometries', 'warm_cache']

if __name__ == '__main__':
    print(f'prb.batch: the compiled kernel is cached in {warm_cache()}', file=sys.stderr)
