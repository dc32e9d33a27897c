"""The PRB model's losses (desc.losses) against closed forms and independent geometry.

* off by default: the lossless model, unchanged (docs/models.md figures);
* friction: a sliding block on the same contact equations (stopping distance and work in
  closed form), the break-away threshold at release, and the friction work of a snap as
  mu lam |dx_foot| with the foot's position built from the corner geometry;
* point masses: the mass matrix against the kinetic energy of every point, positions built
  from the description's chord (not prb.kinematics) and differentiated numerically; an
  added rigid mass changes the period of the linearised S2 mode as sqrt(A'/A);
* damping: the decay of the damped free vibration about S2, exp(-C t / (2A));
* the cycle engine's ledger with friction and damping on closes, and its friction line is
  the integral of mu lam |x_foot'| |theta_dot| over the samples.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.integrators.explicit import rk4_step
from jumper_sim_node.models.prb import dynamics as dyn
from jumper_sim_node.models.prb.equilibria import equilibrium_angle
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics, mass_matrix
from jumper_sim_node.models.prb.model import mode_stiffness_and_mass
from jumper_sim_node.models.prb.snap import simulate_snap

D = load_description()
G = D.environment.gravity


def _with(**losses):
    return D.with_overrides({f'losses.{k}': v for k, v in losses.items()})


# --------------------------------------------------------------------------- defaults
def test_losses_off_by_default_leave_the_lossless_model():
    p = dyn.PrbParameters.from_description(D, case='with')
    assert p.friction == 0.0 and p.damping == 0.0
    assert p.geometry.extra_masses is None
    assert p.geometry.half_mass == pytest.approx(D.masses.total / 2.0, rel=1e-15)
    # docs/models.md, paper-mode snap (g = 0): 6.041 ms / 0.1792 J and 6.998 ms / 0.1115 J
    for case, t_ms, ke in (('without', 6.041, 0.1792), ('with', 6.998, 0.1115)):
        lo = simulate_snap(D, case).liftoff
        assert lo.t * 1e3 == pytest.approx(t_ms, abs=5e-4)
        assert lo.ke_vertical == pytest.approx(ke, abs=5e-5)
        assert lo.total_mass == pytest.approx(D.masses.total, rel=1e-15)


# --------------------------------------------------------------------------- friction
def test_sliding_block_on_the_contact_equations():
    """A block of mass M sliding with v0 under Coulomb friction (A = M, B = D = E = 0,
    Q = 0, lever 1): it stops after v0^2 / (2 mu g), friction takes 1/2 M v0^2, then sticks."""
    mass, mu, v0, g = 0.2, 0.4, 1.5, 9.81

    def acc(y):
        sigma, moving = dyn.slip_direction(y[1], 0.0, mu * mass * g)
        thdd, lam = dyn.contact_terms(mass, 0.0, 0.0, y[1], 0.0, 0.0, mass, g,
                                      mu * sigma, moving)
        return thdd, lam, sigma

    h = 1e-5
    y, work, t = (0.0, v0), 0.0, 0.0
    while y[1] > 0.0:
        _, lam, sigma = acc(y)
        # the stop inside this step, at constant deceleration (RK4's stages would straddle
        # the stop and their signs cancel)
        if y[1] <= mu * g * h:
            s = y[1] / (mu * g)
            work += mu * lam * (y[1] * s - 0.5 * mu * g * s * s)
            y = (y[0] + y[1] * s - 0.5 * mu * g * s * s, 0.0)
            break
        new = rk4_step(lambda s: (s[1], acc(s)[0]), y, h)
        work += mu * lam * (new[0] - y[0])
        y, t = new, t + h
    assert y[0] == pytest.approx(v0 ** 2 / (2 * mu * g), rel=1e-12)
    assert work == pytest.approx(0.5 * mass * v0 ** 2, rel=1e-12)
    assert t == pytest.approx(v0 / (mu * g), abs=h)
    thdd, _, sigma = acc(y)                 # at rest, no drive: stuck
    assert thdd == 0.0 and sigma == 0.0


def test_break_away_at_release():
    """At rest the feet slip only if |Q| exceeds the largest friction moment mu l M g
    (l = (b/2 + L2) sin theta, the foot's horizontal travel per radian): just below the
    threshold mu* the structure accelerates, above it friction holds it (thdd = 0). Near
    the flat tapes l is small: mu* ~ 270, far above the description's bound (5), so no
    plausible mu holds S1 and at mu = 5 the snap still starts, slower than lossless."""
    p = dyn.PrbParameters.from_description(D, case='without', gravity=G)
    th0 = D.snap.start_angle
    q0 = float(dyn.generalized_force(p, kinematics(p.geometry, th0), 0.0, 0.0, 0.0,
                                     f1_active=False))
    lever = (0.5 * D.tape.length + D.corner.l2) * math.sin(th0)
    mu_star = q0 / (lever * 0.5 * D.masses.total * G)
    assert mu_star > 10.0
    for mu, moves in ((0.99 * mu_star, True), (1.01 * mu_star, False)):
        pm = dataclasses.replace(p, friction=mu)
        thdd = float(dyn.contact_acceleration(pm, th0, 0.0, f1_active=False)[0])
        assert (thdd > 0.0) is moves and (thdd == 0.0) is not moves
    slow = simulate_snap(_with(foot_friction_coefficient=5.0), 'without', gravity=G)
    assert slow.liftoff.t > simulate_snap(D, 'without', gravity=G).liftoff.t


def _foot_x(theta):
    """Horizontal distance of the foot tip from the symmetry axis: the bottom tape half from
    the axis to the corner (b/2), then L2 on to the foot, both at angle theta."""
    return (0.5 * D.tape.length + D.corner.l2) * np.cos(theta)


@pytest.mark.parametrize('case', ['without', 'with'])
def test_snap_friction_work_is_mu_lam_dx(case):
    """The friction power integrated over the snap equals sum mu lam |dx_foot| over the
    steps (x_foot from the geometry, lam from the trajectory): per foot, two feet."""
    mu = 0.4
    d = _with(foot_friction_coefficient=mu)
    res = simulate_snap(d, case, gravity=G, dt=1e-5)
    tr = res.trajectory
    th, w = tr.extras['theta'], tr.extras['theta_dot']
    lam = tr.extras['ground_force_per_foot']
    assert np.all(w[1:] > 0.0) and np.all(lam[:-1] > 0.0)
    dx = np.abs(np.diff(_foot_x(th)))
    work_geo = 2.0 * float(np.sum(mu * 0.5 * (lam[1:] + lam[:-1]) * dx))
    p = dyn.PrbParameters.from_description(d, case=case, gravity=G)
    power = dyn.friction_power(p, th, w, 0.0, 0.0, f1_active=False)
    work_pow = 2.0 * float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(tr.t)))
    assert work_geo > 0.01
    assert work_pow == pytest.approx(work_geo, rel=1e-4)     # two O(h^2) quadratures
    # and the energy balance closes with it: T + V + W_friction constant
    e = tr.extras['kinetic_energy'] + tr.extras['potential_energy']
    assert e[0] - e[-1] == pytest.approx(work_pow, rel=1e-4)
    lossless = simulate_snap(D, case, gravity=G).liftoff
    assert res.liftoff.ke_vertical < lossless.ke_vertical
    assert res.liftoff.t > lossless.t                        # friction slows the snap


# --------------------------------------------------------------------------- masses
def _points(theta):
    """(mass key, vertical, horizontal) position of every point mass of the half model, from
    the description's chord and the geometry of Fig. 4 (foot on the ground at z = 0)."""
    b2, l1, l2 = 0.5 * D.tape.length, D.corner.l1, D.corner.l2
    s, c = np.sin(theta), np.cos(theta)
    chord = D.chord(theta)
    bottom = (l2 * s, b2 * c)
    top = (l2 * s + chord, b2 * c)
    return {
        'bottom': bottom, 'top': top,
        'bottom_mid': (bottom[0] + b2 * s, 0.0), 'top_mid': (top[0] - b2 * s, 0.0),
        'f2_bottom': (bottom[0] - l1 * s, bottom[1] + l1 * c),
        'f2_top': (top[0] + l1 * s, top[1] + l1 * c),
    }


def test_mass_matrix_is_the_kinetic_energy_of_every_point():
    lo = {'parasitic_mass_top_corners_g': 3.0, 'parasitic_mass_bottom_corners_g': 2.0,
          'parasitic_mass_top_tape_midspan_g': 8.0, 'parasitic_mass_bottom_tape_midspan_g': 5.0,
          'actuator_spring_mass_g': 1.2, 'actuator_spring_end_fraction': 0.4}
    d = _with(**lo)
    g = Geometry.from_description(d)
    end = 0.4 * 1.2e-3
    masses = {'bottom': g.m + 2e-3, 'top': g.m + 3e-3, 'bottom_mid': 2.5e-3 + 0.5 * end,
              'top_mid': 4e-3 + 0.5 * end, 'f2_bottom': end, 'f2_top': end}
    # the whole structure keeps its 70 g (the springs' mass is part of it) plus the
    # parasitic masses: 2 x (3 + 2) g at the corners, 8 + 5 g at the mid-spans
    assert 2.0 * sum(masses.values()) == pytest.approx(D.masses.total + 23e-3, rel=1e-13)
    assert 2.0 * g.half_mass == pytest.approx(D.masses.total + 23e-3, rel=1e-13)
    th = np.linspace(math.radians(4.0), math.radians(33.0), 12)
    h = 1e-6
    a_num = sum(m * ((_points(th + h)[k][0] - _points(th - h)[k][0]) ** 2
                     + (_points(th + h)[k][1] - _points(th - h)[k][1]) ** 2) / (2 * h) ** 2
                for k, m in masses.items())
    d_num = sum(m * (_points(th + h)[k][0] - _points(th - h)[k][0]) / (2 * h)
                for k, m in masses.items())
    a_mass, _, d_mass, _, m_half, a_h = mass_matrix(g, kinematics(g, th))
    assert np.allclose(a_mass, a_num, rtol=1e-7)
    assert np.allclose(d_mass, d_num, rtol=1e-7)
    assert m_half == pytest.approx(sum(masses.values()), rel=1e-14)
    a_h_num = sum(m * ((_points(th + h)[k][1] - _points(th - h)[k][1]) / (2 * h)) ** 2
                  for k, m in masses.items())
    assert np.allclose(a_h, a_h_num, rtol=1e-7)
    # gravity: the potential's z-independent part is g sum m_i u_i
    p = dyn.PrbParameters.from_description(d, case='with')
    p0 = dyn.PrbParameters.from_description(d, case='with', gravity=0.0)
    vg = dyn.potential_energy(p, th) - dyn.potential_energy(p0, th)
    assert np.allclose(vg, p.gravity * sum(m * _points(th)[k][0] for k, m in masses.items()),
                       rtol=1e-12)


def _free_vibration(p, theta_eq, amplitude, periods, dt=2e-6):
    """Small free vibration about theta_eq in contact (F1 taut, cold): theta(t) by RK4."""
    s = dyn.ScalarPrb(p)
    kq, a = mode_stiffness_and_mass(p, theta_eq)
    n = int(periods * 2 * math.pi * math.sqrt(a / kq) / dt)

    def f(y):
        return (y[1], s.contact(y[0], y[1], 0.0, 0.0, True)[0])
    y = (theta_eq + amplitude, 0.0)
    out = np.empty(n + 1)
    out[0] = y[0]
    for i in range(n):
        y = rk4_step(f, y, dt)
        out[i + 1] = y[0]
    return np.arange(n + 1) * dt, out - theta_eq, kq, a


def _upward_crossings(t, x):
    i = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


@pytest.mark.parametrize('where,key,extra', [
    ('top corner', 'parasitic_mass_top_corners_g', lambda k, dm: dm * (k.xt_d ** 2
                                                                       + k.y_d ** 2)),
    ('top tape mid-span', 'parasitic_mass_top_tape_midspan_g',
     lambda k, dm: 0.5 * dm * (k.xt_d - 0.5 * D.tape.length * math.cos(k.theta)) ** 2),
])
def test_added_mass_changes_the_period_of_the_linearised_mode(where, key, extra):
    """No gravity (the added weight would shift the equilibrium and the stiffness): an
    added rigid mass dm leaves K and raises A by dm |velocity per unit theta_dot|^2, so the
    period of the S2 mode grows as sqrt(A'/A); measured on the free vibration."""
    dm = 10e-3
    p0 = dyn.PrbParameters.from_description(D, case='with', gravity=0.0)
    p1 = dyn.PrbParameters.from_description(_with(**{key: dm * 1e3}), case='with',
                                            gravity=0.0)
    th = equilibrium_angle(p0, 's2')
    assert equilibrium_angle(p1, 's2') == pytest.approx(th, abs=1e-12)
    k = kinematics(p0.geometry, th)
    a0 = float(dyn.kinetic_energy(p0, th, 1.0)) * 2.0
    a_expected = a0 + float(extra(k, dm))
    periods = []
    for p in (p0, p1):
        t, x, kq, a = _free_vibration(p, th, 1e-4, 4.5)
        periods.append(float(np.mean(np.diff(_upward_crossings(t, x)))))
    assert a == pytest.approx(a_expected, rel=1e-12)
    assert periods[1] / periods[0] == pytest.approx(math.sqrt(a_expected / a0), rel=1e-4)
    assert periods[0] == pytest.approx(2 * math.pi * math.sqrt(a0 / kq), rel=1e-3)


# --------------------------------------------------------------------------- damping
def test_damped_free_vibration_decays_at_c_over_2a():
    """Fold damping c per fold (2 c per half): A x'' + 2c x' + K x = 0, so the amplitude
    decays as exp(-2c t / (2A)) and the damped period is 2 pi / sqrt(K/A - (c/A)^2)."""
    c_fold_nmm = 0.2                        # N mm s/rad (the lossy cycle's, zeta ~ 2 %)
    p = dyn.PrbParameters.from_description(_with(fold_damping_Nmm_s_per_rad=c_fold_nmm),
                                           case='with', gravity=0.0)
    assert p.damping == pytest.approx(2 * c_fold_nmm * 1e-3)
    th = equilibrium_angle(p, 's2')
    t, x, kq, a = _free_vibration(p, th, 1e-4, 6.5)
    rate = p.damping / (2.0 * a)
    omega_d = math.sqrt(kq / a - rate ** 2)
    zeta = rate / math.sqrt(kq / a)
    assert 0.01 < zeta < 0.2
    up = _upward_crossings(t, x)
    assert np.mean(np.diff(up)) == pytest.approx(2 * math.pi / omega_d, rel=1e-3)
    # peaks of x: successive ratio exp(-rate T_d)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    ratios = x[i[1:]] / x[i[:-1]]
    assert np.allclose(ratios, math.exp(-rate * 2 * math.pi / omega_d), rtol=2e-3)


# --------------------------------------------------------------------------- cycle ledger
@pytest.fixture(scope='module')
def lossy_cycle():
    from jumper_sim_node.cycle.runner import run_full_cycle
    d = _with(foot_friction_coefficient=0.3, fold_damping_Nmm_s_per_rad=0.2,
              parasitic_mass_top_tape_midspan_g=5.0)
    res = run_full_cycle(d, case='with', stop_at_phase='S2')
    return d, res


def test_cycle_ledger_books_each_loss_and_closes(lossy_cycle):
    _d, res = lossy_cycle
    led = res.ledger
    assert 'S2' in res.phase_sequence and 'AIRBORNE' in res.phase_sequence
    assert led['friction_dissipated'] > 1e-3
    assert led['damping_dissipated'] > 1e-3
    assert led['dissipated'] == pytest.approx(led['friction_dissipated']
                                              + led['damping_dissipated'], rel=1e-14)
    assert led['relative_residual'] < 1e-6


def test_cycle_friction_line_is_mu_lam_dx(lossy_cycle):
    """Friction power 2 mu lam |x_foot'| |theta_dot| integrated over the 20 kHz samples in
    contact (regularised sign: |sigma| = 1 above SLIP_RATE, the samples below it are a
    negligible share of the work) against the booked friction line."""
    d, res = lossy_cycle
    h = res.history
    mu = d.losses.foot_friction
    lever = (0.5 * d.tape.length + d.corner.l2) * np.sin(h['theta'])
    power = 2.0 * mu * h['ground_force_per_foot'] * lever * np.abs(h['theta_dot'])
    power = np.where(h['contact'] & ~h['quasistatic'], power, 0.0)
    cuts = np.nonzero(np.diff(h['contact'].astype(int)))[0]
    seg = np.split(np.arange(len(h['t'])), cuts + 1)
    work = sum(float(np.sum(0.5 * (power[s][1:] + power[s][:-1]) * np.diff(h['t'][s])))
               for s in seg if len(s) > 1)
    assert work == pytest.approx(res.ledger['friction_dissipated'], rel=2e-2)
