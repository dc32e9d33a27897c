"""Calibration of ONE loss against Table 1's physical row, and the snap's energy ledger.

The physical prototype jumped 0.163 m with the reset actuators prestretched (case
'without') and 0.145 m without prestretch ('with'); the lossless models over-predict both
(paper Sec. 4.2). Here each loss of ``desc.losses`` is taken ALONE: its one parameter is
fitted so that the pseudo-rigid-body snap (prb_snap.simulate_snap, the description's gravity,
Eq. 17 or centre-of-mass height) gives 0.163 m in the case 'without', then the case 'with'
is PREDICTED with no further fitting and compared with 0.145 m. Nothing else is tuned.

The same for the beam model (``model='beam'``: beam_snap.simulate_beam_snap, simplified mass,
the description's gravity, jump_metrics' heights) with each of its losses: the feet's
friction, the parasitic and the spring-end masses (beam._loss_masses) and the fold damping.
:func:`calibrate_all` runs the calibrations as parallel points through
``parallel.run_points`` (local processes, or a Dask cluster), one calibration a point.

Root solve: the workspace's one bracketed solver (prb_equilibria.bracketed_root, Brent) on
height(p) - target over [0, p_hi], p_hi doubled from a first guess until the height falls
below the target (or the loss's admissible range ends: then the loss cannot explain the
measurement on its own, which is a result too). A design without liftoff counts as height 0.
A "root" where the height jumps across the target is no fit: reported as such (the beam's
height against mu jumps between 0.15 and 0.20 m for mu 1.4-2, a range no foot has; the cause
is not analysed).

``snap_ledger(desc, case)`` books where the strain energy released between release and
liftoff went: vertical KE, internal (horizontal) KE, friction and damping work (quadrature
of their power over the RK4 steps), energy taken by the F2 actuators and by gravity, and the
residual of the closure.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from jumper_description.design.description import Description, DescriptionError
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb import dynamics as dyn
from jumper_sim_node.models.prb.equilibria import bracketed_root, equilibrium_angle
from jumper_sim_node.models.prb.kinematics import kinematics, leaf_energy, mass_height
from jumper_sim_node.models.prb.model import mode_stiffness_and_mass
from jumper_sim_node.models.prb.snap import SnapError, simulate_snap

#: Table 1, physical model: jump heights (m) per case.
PHYSICAL_HEIGHT_M = {'without': 0.163, 'with': 0.145}
FIT_CASE, PREDICT_CASE = 'without', 'with'
METRICS = ('eq17', 'com')
MODELS = ('prb', 'beam')
FIT_TOL_M = 1e-4          # |fitted height - target| of a fit; more: the height jumps there


@dataclass(frozen=True)
class Loss:
    """One loss parameter: its description key, YAML unit, first guess, admissible upper
    end (YAML units) and the range a physically plausible value lies in."""

    name: str
    key: str
    unit: str
    guess: float
    upper: float
    plausible: tuple
    plausible_note: str


LOSSES = {
    'friction': Loss('friction', 'losses.foot_friction_coefficient', '', 0.3, 5.0, (0.2, 0.6),
                     'mu of a metal or printed foot on a lab bench: 0.2-0.6'),
    'parasitic_mass': Loss(
        'parasitic_mass', 'losses.parasitic_mass_top_tape_midspan_g', 'g', 10.0, 500.0,
        (0.0, 10.0), 'the actuators\' power leads carried by the structure, assumed at the '
                     'top tape mid-span: a few grams, <= 10 g (a supply of tens of grams '
                     'on a 70 g jumper would be a second structure)'),
    'fold_damping': Loss(
        'fold_damping', 'losses.fold_damping_Nmm_s_per_rad', 'N mm s/rad', 1.0, 1000.0,
        (0.0, 0.05), 'as the damping ratio zeta of the linearised S2 mode: a bolted spring-'
                     'steel structure, zeta <= 0.05'),
    'spring_mass': Loss(
        'spring_mass', 'losses.actuator_spring_mass_g', 'g', 1.0, 11.0, (0.3, 3.0),
        'each NiTi spring\'s own mass, half at each end (a few cm of 0.5-1 mm wire coil: '
        '0.3-3 g)'),
}


class CalibrationError(ValueError):
    """A request the calibration cannot honour (one line)."""


def jump_height(desc: Description, case: str, metric: str = 'eq17',
                model: str = 'prb') -> float:
    """Height (m) of the ``model`` snap of ``desc`` (its losses, its gravity): Eq. 17 or
    the centre-of-mass ballistic height; 0 when the snap has no liftoff."""
    if metric not in METRICS:
        raise CalibrationError(f'metric must be one of {METRICS}, got {metric!r}')
    g = desc.environment.gravity
    if model == 'beam':
        from jumper_analysis.metrics.jump import jump_metrics
        from jumper_sim_node.models.beam.snap import simulate_beam_snap
        j = jump_metrics(simulate_beam_snap(desc, case, gravity=g).trajectory, g=g)
        if j is None:
            return 0.0
        return j.jump_height_eq17_m if metric == 'eq17' else j.jump_height_com_m
    try:
        lo = simulate_snap(desc, case, gravity=g).liftoff
    except SnapError:
        return 0.0
    return lo.eq17_height(g) if metric == 'eq17' else lo.com_height(g)


def with_loss(desc: Description, loss: str, value: float) -> Description:
    """``desc`` with every loss off except ``loss`` set to ``value`` (YAML units)."""
    base = {k.key: 0.0 for k in LOSSES.values()}
    base[LOSSES[loss].key] = float(value)
    return desc.with_overrides(base)


@dataclass(frozen=True)
class Calibration:
    loss: str
    model: str                    # 'prb' or 'beam'
    key: str
    unit: str
    metric: str
    value: float | None           # fitted parameter (YAML units), None: no root in range
    fitted_case: str
    fitted_height_m: float | None
    predicted_case: str
    predicted_height_m: float | None
    predicted_error_m: float | None      # predicted - measured
    predicted_rel_error: float | None
    lossless_heights_m: dict
    height_range_m: tuple         # heights of the fitted case at 0 and at the range's end
    plausible: bool | None
    plausibility: str
    equivalent: dict              # e.g. zeta of the fold damping

    def as_dict(self) -> dict:
        return asdict(self)


def _equivalent(desc: Description, loss: str, value: float) -> dict:
    """A physical reading of the fitted value (fold damping: zeta of the S2 mode)."""
    if loss != 'fold_damping':
        return {}
    d = with_loss(desc, loss, value)
    p = dyn.PrbParameters.from_description(d, case=FIT_CASE)
    th = equilibrium_angle(p, 's2')
    if th is None:
        return {}
    kq, a = mode_stiffness_and_mass(p, th)
    c = p.damping                               # per half: two folds
    return {'damping_ratio_s2_mode': c / (2.0 * math.sqrt(kq * a)),
            'per_half_N_m_s_per_rad': c}


def calibrate(desc: Description, loss: str, metric: str = 'eq17',
              target: float = PHYSICAL_HEIGHT_M[FIT_CASE], model: str = 'prb') -> Calibration:
    """Fit ``loss`` alone on the case 'without' (``target`` m), predict 'with', with the
    ``model``'s snap."""
    if loss not in LOSSES:
        raise CalibrationError(f'loss must be one of {tuple(LOSSES)}, got {loss!r}')
    if model not in MODELS:
        raise CalibrationError(f'model must be one of {MODELS}, got {model!r}')
    spec = LOSSES[loss]
    try:
        clean = with_loss(desc, loss, 0.0)
    except DescriptionError as exc:
        raise CalibrationError(str(exc)) from None

    def height(value, case=FIT_CASE):
        try:
            d = with_loss(desc, loss, value)
        except DescriptionError:             # beyond what the description admits
            return math.nan
        return jump_height(d, case, metric, model)

    h0 = jump_height(clean, FIT_CASE, metric, model)
    lossless = {c: jump_height(clean, c, metric, model) for c in PHYSICAL_HEIGHT_M}
    hi, h_hi = spec.guess, height(spec.guess)
    while h_hi > target and hi < spec.upper:
        hi = min(2.0 * hi, spec.upper)
        h_hi = height(hi)
    common = {'loss': loss, 'model': model, 'key': spec.key, 'unit': spec.unit, 'metric': metric,
                  'fitted_case': FIT_CASE, 'predicted_case': PREDICT_CASE,
                  'lossless_heights_m': lossless}
    if not (h0 > target > h_hi):            # no root in [0, upper]: cannot explain it
        h_end = h_hi if math.isfinite(h_hi) else h0
        return Calibration(value=None, fitted_height_m=None, predicted_height_m=None,
                           predicted_error_m=None, predicted_rel_error=None,
                           height_range_m=(h0, h_end), plausible=None,
                           plausibility=f'cannot reach {target:.3f} m on its own: '
                                        f'{h0:.3f} m -> {h_end:.3f} m over 0..{hi:g} '
                                        f'{spec.unit}'.rstrip(),
                           equivalent={}, **common)
    value = bracketed_root(lambda v: height(v) - target, 0.0, hi, xtol=1e-7 * hi)
    fitted = height(value)
    if not abs(fitted - target) <= FIT_TOL_M:     # a jump of the height, not a root
        return Calibration(value=None, fitted_height_m=None, predicted_height_m=None,
                           predicted_error_m=None, predicted_rel_error=None,
                           height_range_m=(h0, h_hi), plausible=None,
                           plausibility=f'no continuous fit: the height jumps across '
                                        f'{target:.3f} m near {value:.4g}'
                                        f'{" " + spec.unit if spec.unit else ""} (to '
                                        f'{fitted:.3f} m)',
                           equivalent={}, **common)
    pred = height(value, PREDICT_CASE)
    meas = PHYSICAL_HEIGHT_M[PREDICT_CASE]
    eq = _equivalent(desc, loss, value)
    shown = eq.get('damping_ratio_s2_mode', value)
    lo_p, hi_p = spec.plausible
    ok = lo_p <= shown <= hi_p
    return Calibration(value=value, fitted_height_m=fitted, predicted_height_m=pred,
                       predicted_error_m=pred - meas, predicted_rel_error=pred / meas - 1.0,
                       height_range_m=(h0, h_hi), plausible=ok,
                       plausibility=f'{"plausible" if ok else "NOT plausible"}: '
                                    f'{spec.plausible_note}', equivalent=eq, **common)


def calibration_points(metrics=('eq17',), models=MODELS) -> list:
    """(loss, metric, model) of every single-loss calibration."""
    return [(loss, metric, model) for model in models for metric in metrics for loss in LOSSES]


def _calibrate_point(desc: Description, loss: str, metric: str, model: str) -> Calibration:
    return calibrate(desc, loss, metric, model=model)


def calibrate_all(desc: Description, metrics=('eq17',), models=MODELS, *,
                  workers: int | None = 1, scheduler: str | None = None,
                  progress=None) -> list:
    """Every single-loss calibration, for each metric and model, one calibration a point
    through the executor (parallel.executor: ``workers`` local processes, None one per core,
    1 in this process; or the Dask cluster at ``scheduler``); in the order of
    :func:`calibration_points`. ``progress(done, total)`` after each."""
    from jumper_analysis.design import parallel
    points = [(desc, *p) for p in calibration_points(metrics, models)]
    with parallel.executor(workers, scheduler) as ex:
        return parallel.run_points(ex, _calibrate_point, points, progress)


def height_curves(desc: Description, loss: str, values, metric: str = 'eq17') -> dict:
    """case -> heights (m) of the snap with ``loss`` alone at each of ``values``."""
    return {case: np.array([jump_height(with_loss(desc, loss, v), case, metric)
                            for v in values]) for case in PHYSICAL_HEIGHT_M}


# ------------------------------------------------------------------------------------------
# The snap's energy ledger
# ------------------------------------------------------------------------------------------
LEDGER_PARTS = ('vertical_ke', 'internal_ke', 'friction', 'damping', 'actuator', 'gravity')


def _quadrature(t, f):
    """Trapezoid rule on the (possibly uneven) RK4 steps."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def snap_ledger(desc: Description, case: str, dt: float = 1e-5) -> dict:
    """Where the strain energy released from release to liftoff went (J, whole structure):
    ``strain_released`` = vertical_ke + internal_ke + friction + damping + actuator (energy
    taken by the F2 springs) + gravity (potential gained) + ``residual``."""
    g = desc.environment.gravity
    try:
        res = simulate_snap(desc, case, gravity=g, dt=dt)
    except SnapError as exc:
        raise CalibrationError(f'{case} reset actuation: {exc}') from None
    p = replace(dyn.PrbParameters.from_description(desc, case=case), gravity=g)
    geo = p.geometry
    tr = res.trajectory
    th, w = np.asarray(tr.extras['theta']), np.asarray(tr.extras['theta_dot'])
    t = np.asarray(tr.t)
    ends = (0, len(t) - 1)
    k = kinematics(geo, th[list(ends)])
    strain = 2.0 * (leaf_energy(geo, k.theta) + 2.0 * np.asarray(
        tape_spring(p.tape_law).energy(k.theta)))
    act = 2.0 * p.f2_count * np.asarray(dyn.actuator_energy(p, k.x2, 0.0))
    grav = 2.0 * g * mass_height(geo.m, geo.extra_masses, k.xb, k.xt, k.y_d)
    ke = 2.0 * float(dyn.kinetic_energy(p, th[-1], w[-1]))
    ke_v = 2.0 * float(dyn.vertical_kinetic_energy(p, th[-1], w[-1]))
    fric = 2.0 * _quadrature(t, dyn.friction_power(p, th, w, 0.0, 0.0, f1_active=False))
    damp = 2.0 * _quadrature(t, p.damping * w * w)
    out = {'case': case, 'strain_released': float(strain[0] - strain[1]),
           'vertical_ke': ke_v, 'internal_ke': ke - ke_v, 'friction': fric, 'damping': damp,
           'actuator': float(act[1] - act[0]), 'gravity': float(grav[1] - grav[0]),
           'liftoff_time_s': res.liftoff.t}
    out['residual'] = out['strain_released'] - sum(out[k] for k in LEDGER_PARTS)
    return out


__all__ = ['FIT_CASE', 'LEDGER_PARTS', 'LOSSES', 'METRICS', 'MODELS',
           'PHYSICAL_HEIGHT_M', 'PREDICT_CASE', 'Calibration', 'CalibrationError', 'Loss',
           'calibrate', 'calibrate_all', 'calibration_points', 'height_curves', 'jump_height',
           'snap_ledger', 'with_loss']
