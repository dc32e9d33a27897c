"""The pseudo-rigid-body half model as a StructureModel (models.structure) for the cycle engine.

State: a list ``[theta, theta_dot, z, z_dot, W_damp, W_fric]`` of plain floats: corner
rotation (rad) and rate, foot height (m) and rate (both 0 in contact), and the work that the
viscous moments (W_damp) and the feet's friction (W_fric) have dissipated so far in the half
model (J, integrated with the motion).

Equations: prb.dynamics.ScalarPrb (contact = Eq. 14 with lam, flight by the 2x2 mass
matrix), integrated by integrators.Dop853Step; contact integrates (theta, theta_dot, W_damp,
W_fric) only (z = z_dot = 0 exactly), flight the first five (no friction in flight).

Damping: a viscous moment -c theta_dot with c = 2 zeta sqrt(K A), zeta =
desc.full_cycle.structural_damping_ratio, K = -dQ/dtheta and A the generalised mass at the
cold equilibrium of the side theta is on: S1's (theta below the tape's peak rotation) or
S2's, so that the lowest mode of either rest state rings down with the ratio zeta
(DEVIATION, modelled choice: one coefficient, S2's, left S1's mode at zeta / 4 and the
beam's at zeta / 10). The side changes at the peak rotation, a tape breakpoint, so an
integration segment never straddles it. It acts while F1 is taut. The fold damping of
desc.losses acts all the time, on top of it.

Friction (desc.losses.foot_friction): Coulomb at the feet in contact with a regularised
sign, sigma = clip(theta_dot / SLIP_RATE, -1, 1) (the engine has no stick mode: a stuck
foot creeps below SLIP_RATE; the quasistatic projections are frictionless). The paper-mode
snap (prb.snap) uses the exact law.

Impact law (touchdown): an impulse Lambda at the feet (vertical, no friction impulse). With
the mass matrix [[A, D], [D, M]] of (theta, z) (prb.kinematics.mass_terms; the paper's
corner lumps: D = m (x_b' + x_t'), M = 2m), the impulse acts on z only:
z_dot+ = -e z_dot-, theta_dot+ = theta_dot- - (D / A)(z_dot+ - z_dot-); below V_STICK the
impact is plastic whatever e (laws.contact). The kinetic energy lost T- - T+ >= 0 is
returned.

Energies are of the whole structure (2 x the half model).
"""
from __future__ import annotations

import math
from dataclasses import replace

from jumper_description.design.description import Description
from jumper_sim_node.integrators.explicit import Dop853Step
from jumper_sim_node.laws.contact import restitution as impact_restitution
from jumper_sim_node.models.prb.dynamics import (
    PrbParameters,
    ScalarPrb,
    kinetic_terms,
    vertical_kinetic_terms,
)
from jumper_sim_node.models.prb.equilibria import equilibrium_angle, root_along_force
from jumper_sim_node.models.prb.kinematics import centre_of_mass
from jumper_sim_node.models.structure import Mode

ATOL = (1e-12, 1e-9, 1e-12, 1e-9, 1e-13)    # theta, theta_dot, z, z_dot, W_damp at rtol 1e-10
ATOL_FRICTION = 1e-13                      # W_fric (integrated in contact only)
RTOL_REF = 1e-10
SLIP_RATE = 1e-3                           # rad/s, friction's regularised sign (cycle only)
SEARCH_FIRST_STEP = 1.0 / 1024             # of max_shift: equilibrium_near's first step


class PrbModel:
    """The PRB model of ``desc`` for ``case`` 'with' (cold F2 force, Eq. 2) or 'without'."""

    name = 'prb'

    def __init__(self, desc: Description, case: str = 'with'):
        p0 = replace(PrbParameters.from_description(desc, case=case), slip_rate=SLIP_RATE)
        self.case = case
        self.params = p0
        self._free = ScalarPrb(p0)
        tape = self._free.tape
        self.kinks = tape.kinks
        self.lock_rotation = tape.lock_rotation
        self.buckled_rotation = tape.buckled_rotation
        self.reference_moment = tape.lock_moment
        self.restitution = desc.full_cycle.touchdown_restitution
        zeta = desc.full_cycle.structural_damping_ratio
        theta_s1, theta_s2 = equilibrium_angle(p0, 's1'), equilibrium_angle(p0, 's2')
        self.damping = 0.0 if theta_s2 is None else damping_coefficient(p0, theta_s2, zeta)
        self.damping_s1 = (self.damping if theta_s1 is None else
                           damping_coefficient(p0, theta_s1, zeta))
        self._damped = tuple(ScalarPrb(replace(p0, damping=p0.damping + c))
                             for c in (self.damping_s1, self.damping))
        self._g = p0.gravity
        self._foot_arm = p0.geometry.foot_arm
        self._fsal = None          # (state, mode, f) of the last step: first stage reused

    # -- states --------------------------------------------------------------------------
    def rest_state(self, theta: float) -> list:
        return [float(theta), 0.0, 0.0, 0.0, 0.0, 0.0]

    def equilibrium(self, branch: str, xi1: float = 0.0, xi2: float = 0.0):
        th = equilibrium_angle(self.params, branch, xi1, xi2)
        return None if th is None else self.rest_state(th)

    def theta(self, y) -> float:
        return y[0]

    def lift_off(self, y) -> list:
        return [y[0], y[1], 0.0, 0.0, y[4], y[5]]

    def _scalar(self, mode: Mode, theta: float) -> ScalarPrb:
        """The equations of mode at theta: undamped while F1 is slack, else damped with the
        coefficient of theta's side (S1 below the peak rotation, S2 from it on)."""
        if mode.f1_slack:
            return self._free
        return self._damped[0] if theta < self.lock_rotation else self._damped[1]

    # -- quasistatic equilibrium -----------------------------------------------------------
    def equilibrium_near(self, y, mode: Mode, max_shift: float):
        """The stable root of Q (at rest, mode's fractions) that y's theta moves to: searched
        in the direction of Q, within max_shift, by the one solver
        (prb.equilibria.root_along_force), or None where there is none (a fold)."""
        s = self._free                   # at rest: no damping force
        xi1, xi2, f1 = mode.xi1, mode.xi2, not mode.f1_slack

        def q_at(th):
            return s.generalized_force(th, 0.0, xi1, xi2, f1)
        root = root_along_force(q_at, y[0], max_shift, max_shift * SEARCH_FIRST_STEP)
        return None if root is None else [root, 0.0, 0.0, 0.0, y[4], y[5]]

    # -- integration ---------------------------------------------------------------------
    def rhs(self, mode: Mode, theta: float):
        """f(t, y) of the integrated state of mode (contact: theta, theta_dot, W_damp,
        W_fric; flight: theta, theta_dot, z, z_dot, W_damp) with theta's side's damping."""
        s = self._scalar(mode, theta)
        xi1, xi2, f1 = mode.xi1, mode.xi2, not mode.f1_slack
        c = s.damping
        if mode.contact:
            acc = s.contact_power

            def f(_t, y):
                w = y[1]
                thdd, _, power = acc(y[0], w, xi1, xi2, f1)
                return [w, thdd, c * w * w, power]
        else:
            acc = s.flight

            def f(_t, y):
                w = y[1]
                thdd, zdd = acc(y[0], w, xi1, xi2, f1)
                return [w, thdd, y[3], zdd, c * w * w]
        return f

    def step(self, t: float, y, h: float, t_bound: float, mode: Mode, rtol: float):
        scale = rtol / RTOL_REF
        fun = self.rhs(mode, y[0])
        if mode.contact:
            yr = [y[0], y[1], y[4], y[5]]
            atol = (ATOL[0] * scale, ATOL[1] * scale, ATOL[4] * scale, ATOL_FRICTION * scale)
        else:
            yr, atol = y[:5], tuple(a * scale for a in ATOL)
        fs = self._fsal
        f = fs[2] if fs is not None and fs[0] is y and fs[1] == mode else fun(t, yr)
        st = _PrbStep(Dop853Step(fun, t, yr, f, h, t_bound, rtol, atol, 5), mode.contact, y[5])
        self._fsal = (st.y, mode, st.step.f)
        return st

    # -- events, impact, forces ----------------------------------------------------------
    def event_values(self, y, mode: Mode, turnaround: bool) -> dict:
        th = y[0]
        vals = {('kink', i): th - r for i, r in enumerate(self.kinks)}
        s = self._scalar(mode, th)
        k = s.kinematics(th)
        if not mode.f1_slack:
            vals['x1_zero'] = k.x1           # F1 law's breakpoint: slack below x1 = 0
        if s.f2_count != 0.0:
            vals['x2_zero'] = k.x2
        if mode.contact:
            vals['liftoff'] = s.contact(th, y[1], mode.xi1, mode.xi2, not mode.f1_slack)[1]
            if turnaround:
                vals['turnaround'] = y[1]
        else:
            vals['touchdown'] = y[2]
        return vals

    def ground_force(self, y, mode: Mode) -> float:
        return self._scalar(mode, y[0]).contact(y[0], y[1], mode.xi1, mode.xi2,
                                                not mode.f1_slack)[1]

    def impact(self, y, restitution: float):
        s = self._free
        th, thd, zd = y[0], y[1], y[3]
        a_mass, _, d, _, _, _ = s.mass(s.kinematics(th))
        e = impact_restitution(restitution, zd)
        zd_new = -e * zd
        thd_new = thd - (d / a_mass) * (zd_new - zd)
        loss = 2.0 * (s.kinetic_energy(th, thd, zd) - s.kinetic_energy(th, thd_new, zd_new))
        rebounds = zd_new > 0.0
        return [th, thd_new, 0.0, zd_new if rebounds else 0.0, y[4], y[5]], loss, rebounds

    # -- energies ------------------------------------------------------------------------
    def _actuator_energy(self, k, xi1, xi2, f1_slack) -> float:
        s = self._free
        law = s.actuator.energy_scalar
        e = s.f2_count * law(k.x2, xi2)
        if not f1_slack:
            e += s.f1_share * law(k.x1, xi1)
        return e

    def energies(self, y, mode: Mode) -> dict:
        s = self._free
        th, thd, z, zd = y[0], y[1], y[2], y[3]
        k = s.kinematics(th)
        a_mass, _, d, _, mh, _ = s.mass(k)
        return {
            'strain': 2.0 * s.strain_energy(th),
            'actuator_elastic': 2.0 * self._actuator_energy(k, mode.xi1, mode.xi2,
                                                            mode.f1_slack),
            'kinetic': 2.0 * kinetic_terms(a_mass, d, mh, thd, zd),
            'gravity': 2.0 * self._g * (mh * z + s.mass_height(k)),
        }

    def dissipation(self, y) -> dict:
        return {'damping': 2.0 * y[4], 'friction': 2.0 * y[5]}

    def f1_energy(self, y, xi1: float) -> float:
        s = self._free
        return 2.0 * s.f1_share * s.actuator.energy_scalar(s.kinematics(y[0]).x1, xi1)

    def shape(self, y) -> None:
        """None: the PRB outline is that of theta (outline.structure_lines)."""
        return

    def samples_in(self, step, times, mode: Mode, at_rest: bool) -> list:
        return [self.sample_values(step(t), mode, at_rest) for t in times]

    def sample_values(self, y, mode: Mode, at_rest: bool) -> tuple:
        s = self._scalar(mode, y[0])
        th, thd = y[0], y[1]
        k, mass, q, f1, f2 = s.point(th, thd, mode.xi1, mode.xi2, not mode.f1_slack)
        a_mass, b_mass, d, e, mh, a_h = mass
        if at_rest:
            thd = thdd = z = zd = zdd = 0.0
            lam = mh * self._g
        elif mode.contact:
            thdd, lam = s.contact_from(k, mass, q, thd)
            z = zd = zdd = 0.0
        else:
            thdd, zdd = s.flight_from(k, mass, q, thd)
            lam = 0.0
            z, zd = y[2], y[3]
        w2 = thd * thd
        zb, vb = z + k.xb, zd + k.xb_d * thd
        ab = zdd + k.xb_d * thdd + k.xb_dd * w2
        zt, vt = z + k.xt, zd + k.xt_d * thd
        at = zdd + k.xt_d * thdd + k.xt_dd * w2
        ke_total = 2.0 * kinetic_terms(a_mass, d, mh, thd, zd)
        vals = (th, thd, thdd, z, zd, zdd, zb, vb, ab, zt, vt, at,
                *centre_of_mass(s.mass_height(k), d, e, mh, z, zd, zdd, thd, thdd),
                2.0 * vertical_kinetic_terms(a_mass, a_h, d, mh, thd, zd), lam,
                k.x1, k.x1_d * thd, f1, k.x2, k.x2_d * thd, f2, s.tape.moment(th), k.m_leaf,
                self._foot_arm * math.cos(th), -self._foot_arm * math.sin(th) * thd)
        return vals, a_mass * thdd + b_mass * w2, ke_total


class _PrbStep:
    """A Dop853Step of the reduced contact state (or the flight state, whose friction work
    ``w_fric`` does not change) seen as full 6-component states."""

    __slots__ = ('_contact', '_w_fric', 'h_next', 'step', 't', 't_old', 'y')

    def __init__(self, step: Dop853Step, contact: bool, w_fric: float):
        self.step, self._contact, self._w_fric = step, contact, w_fric
        self.t_old, self.t, self.h_next = step.t_old, step.t, step.h_next
        self.y = self._full(step.y)

    def _full(self, v):
        if self._contact:
            return [v[0], v[1], 0.0, 0.0, v[2], v[3]]
        return [v[0], v[1], v[2], v[3], v[4], self._w_fric]

    def __call__(self, t: float):
        return self._full(self.step(t))


def mode_stiffness_and_mass(p: PrbParameters, theta: float, xi1=0.0, xi2=0.0):
    """K = -dQ/dtheta (central difference) and A at theta, per half model."""
    s = ScalarPrb(p)
    h = 1e-7
    kq = -(s.generalized_force(theta + h, 0.0, xi1, xi2)
           - s.generalized_force(theta - h, 0.0, xi1, xi2)) / (2.0 * h)
    a, _ = s.generalized_mass(s.kinematics(theta))
    return float(kq), float(a)


def damping_coefficient(p: PrbParameters, theta_eq: float, zeta: float) -> float:
    """c = 2 zeta sqrt(K A) of the linearised cold mode about the equilibrium theta_eq (N m
    s/rad per half)."""
    kq, a = mode_stiffness_and_mass(p, theta_eq)
    if kq <= 0.0:
        raise ValueError(f'the equilibrium at {math.degrees(theta_eq):.3f} deg is not '
                         'stable (K <= 0): no damping reference')
    return 2.0 * zeta * math.sqrt(kq * a)
