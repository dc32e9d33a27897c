"""The nonlinear beam model (jumper_sim_node.models.beam.structure on beam_core) as a StructureModel
(structure_model) for the cycle engine: the whole cycle, not only the paper's snap.

Structure: the half model of :func:`beam.build_structure` (one leaf of corotational
elements, rigid tape halves, corner pieces and feet on its end nodes; the tape midpoints
held on the symmetry axis), with gravity ``desc.environment.gravity``, and instead of the
paper's constant M*:

* the tape law on each tape end: a RotarySpring of jumper_sim_node.laws.tape (moment,
  tangent, energy of ``desc.tape_law``'s points) on the end node's rotation,
  theta_b = theta0 - r_b at the bottom, theta_t = theta0 + r_t at the top
  (theta0 = pi/2 - alpha, straight leaves);
* F1 (share ``f1_share_per_half``) between the tape midpoints and F2
  (``f2_springs_per_half``) between the attachment points, with the mode's fractions:
  jumper_sim_node.laws.actuator: niti's mixed law (1 - xi) F_cold + xi F_hot ('with'),
  xi F_hot ('without': no cold force); F1 exerts no force while ``mode.f1_slack``.

theta (the engine's coordinate) is the trailing corner rotation min(theta_b, theta_t): the
snap (SNAPPING) starts when both tapes have unlocked and F1 goes slack when both have
buckled, so F1 keeps pulling while one tape is still locked (the top tape, less loaded,
unlocks first; its corner drops and the feet may hop before the snap: a hop in S1). The
tape events ('kink', i) are stated on theta; 'turnaround' on the mean corner rate (the
trailing corner may oscillate during the snap). A quasistatic projection is refused when
either corner comes within the engine's KINK_MARGIN of a breakpoint or moves by more than
max_shift (the other tape's breakpoints are not events, so the dynamics take them).

State (:class:`BeamState`): nodal (u, v, a), the constraint multipliers (scaled, see
beam_core), the HHT static force, the mode for which they are consistent, and the works
dissipated so far (whole structure).

Contact (feet down): the foot constraint z = 0 is active (free to slide); its multiplier is
the ground force per foot ('liftoff' event). Flight: the constraint is released; the foot
height is the 'touchdown' event. A change of mode (fractions, F1 slack, contact) is taken
at the step start by :func:`beam_hht.consistent_state` (accelerations and multipliers
consistent with the new law at the same u, v).

Impact (touchdown): an impulse on the constraints (beam_hht.impulse) that sets the feet's
vertical velocity to -e times the one before (e = restitution; plastic below V_STICK:
jumper_sim_node.laws.contact, the PRB model's rule) and keeps the bilateral constraints'
velocities zero; the kinetic energy lost is returned. The feet are first put on the
ground by a rigid vertical shift of the located state (a few nm).

Damping (only while F1 is taut, as the PRB model): viscous moments -c_r r_dot on both end
rotations, c_r = zeta omega (phi^T M phi) / ((phi_rb^2 + phi_rt^2) / 2) / 2 ... chosen so
that the lowest mode (omega, phi) of the linearised cold equilibrium of the corner's side
has damping ratio zeta = desc.full_cycle.structural_damping_ratio: S1's while theta (the
trailing corner) is below the tape's peak rotation, S2's from it on, the same for both
corners (S2's coefficient alone gave S1's lowest mode, mostly leaf bending at 84.5 Hz,
zeta / 10, and the reset rang down for 6 s; a side per corner damped the still locked
corner 10 x while the other swung, and the snap started with a hop). With a circular leaf
(phi_rb = -phi_rt = dtheta) this is the PRB's c = 2 zeta sqrt(K A) on theta, side by side.
``damping`` and ``damping_s1`` are those c (2 c_r).
Its work is integrated by the trapezoidal rule over every step.

Integration: HHT-alpha of beam_core (desc.beam.hht_alpha) with its automated step size
(Newmark's local error estimate h^2 |beta - 1/6| |a_{n+1} - a_n| / leaf length <= tol,
``tol`` default beam.DEFAULT_TOL; the engine's ``rtol`` is not used). Dense output: cubic
Hermite in (u, v), linear in a and the multipliers, cheap, for events and samples; a state
that a computation must start from (step, impact, energies, equilibrium) is refined by
re-stepping HHT from the step's start to its time.

Energy: HHT with alpha > 0 dissipates numerically. Per step, the energy defect
E_n - E_{n+1} - damping work (no other non-conservative force acts within a step) is
carried as ``numerical`` work, its own entry of :meth:`BeamModel.dissipation` (the engine's
ledger line ``numerical_dissipated``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.integrators.explicit import IntegrationError
from jumper_sim_node.laws.actuator import ActuatorLaw, Fractions, spring_laws
from jumper_sim_node.laws.contact import restitution as impact_restitution
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.beam.hht import HhtState, consistent_state, hht_step, impulse
from jumper_sim_node.models.beam.outputs import BeamOutputs
from jumper_sim_node.models.beam.parts import BeamError, RotarySpring, Spring
from jumper_sim_node.models.beam.statics import BeamStatics
from jumper_sim_node.models.beam.structure import DEFAULT_TOL, build_structure, set_friction_normals
from jumper_sim_node.models.structure import Mode

__all__ = ['BeamModel', 'BeamState', 'BeamError']

H_MAX = 1e-3                        # s, largest HHT step of the cycle
#: Largest step growth. The Newmark recursion of (v, a) on dofs without inertia (the leaf,
#: the end rotations: HHT's high-frequency limit) has spectral radius 0.82 at a constant
#: step, 0.90 when each step is 1.25 x the last, 1.16 at 2 x: steps that kept doubling
#: after rejections grew those velocities without bound (the snap-only run allows 2 x).
GROWTH = 1.25
LIFT_GAP = 1e-12                    # m, feet above the ground at a liftoff (lift_off)
H_TINY = 1e-6                       # s, shorter steps by Taylor expansion (BeamModel._drift)
#: Share of the leaf's mass (desc.masses.leaf_each) lumped on its inner nodes in the
#: simplified mass model (taken from the corners, total unchanged). The massless leaf of
#: the paper's simplified model is a static elastica between its corners; after the landing
#: its corners can drive it over a fold of that elastica (a snap of the leaf alone), where
#: a massless leaf has no motion to follow and HHT's Newton fails. A small mass lets the
#: leaf snap dynamically; its vibrations are far above the structure's modes and
#: HHT's numerical damping takes them (booked as 'numerical' dissipation).
LEAF_MASS_RATIO = 1e-4
#: Rotary inertia of each corner node in the simplified model, as a share of
#: (total / 4) (b / 2)^2. The paper's point masses give a corner rotation no inertia of its
#: own (only through the tape midpoint's constraint, whose lever b/2 sin(theta) vanishes as
#: the tapes flatten): in the reverse snap the top corner then whips towards theta = 0 where
#: its equation of motion is singular. DEVIATION from the paper's simplified model.
CORNER_INERTIA_RATIO = 1e-3


@dataclass(eq=False)
class BeamState:
    """A state of the beam cycle model (see the module doc). ``origin`` = (start state,
    mode, time) marks a dense-output state, refined on demand into ``cache``."""

    t: float
    hs: HhtState               # u, v, a, lam (layout of ``contact``), Fs
    contact: bool
    key: Mode | None           # mode for which a, lam, Fs are consistent
    w_damp: float = 0.0        # J, structural damping (whole structure)
    w_num: float = 0.0         # J, HHT's numerical dissipation (whole structure)
    w_fric: float = 0.0        # J, the feet's friction (whole structure)
    origin: tuple | None = None
    cache: dict = field(default_factory=dict)
    prev: tuple | None = None  # (u of the massless dofs one step back, that step's size)
    prev2: tuple | None = None  # ... two steps back (BeamModel._light_guess)


class BeamModel(BeamOutputs, BeamStatics):
    """The beam model of ``desc`` for ``case`` 'with' (cold F2 force, Eq. 2) or 'without'."""

    name = 'beam'

    def __init__(self, desc: Description, case: str = 'with', *, mass_model='simplified',
                 n_elements=None, circular=False, hht_alpha=None, tol=DEFAULT_TOL,
                 h_max=H_MAX, leaf_mass_ratio=None, corner_inertia_ratio=None):
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        self.case, self.desc, self.tol, self.h_max = case, desc, float(tol), float(h_max)
        self.alpha = float(desc.beam.hht_alpha if hht_alpha is None else hht_alpha)
        if leaf_mass_ratio is None:
            leaf_mass_ratio = (LEAF_MASS_RATIO if mass_model == 'simplified' and not circular
                               else 0.0)
        self.leaf_mass = float(leaf_mass_ratio) * desc.masses.leaf_each
        if corner_inertia_ratio is None:
            corner_inertia_ratio = (CORNER_INERTIA_RATIO if mass_model == 'simplified'
                                    and not circular else 0.0)
        self.corner_inertia = (float(corner_inertia_ratio) * 0.25 * desc.masses.total
                               * (0.5 * desc.tape.length) ** 2)
        self.st = st = build_structure(desc, 'without', mass_model=mass_model,
                                       n_elements=n_elements, gravity=desc.environment.gravity,
                                       circular=circular, tape_plateau=False,
                                       leaf_mass=self.leaf_mass,
                                       corner_inertia=self.corner_inertia)
        sys = self.sys = st.system
        self.tape = tape = tape_spring(desc.tape_law)
        self.actuator = act = ActuatorLaw(desc.actuation.niti, unilateral=(case == 'without'))
        self._rb, self._rt = 3 * st.bottom + 2, 3 * st.top + 2
        laws = (tape.moment, tape.tangent, tape.energy)
        sys.rotary = [RotarySpring(self._rb, -1.0, st.theta0, *laws, 'tape bottom'),
                      RotarySpring(self._rt, 1.0, st.theta0, *laws, 'tape top')]
        self._fr = Fractions()
        l0, p, a = desc.actuation.niti.unstretched_length, st.points, desc.actuation
        self._f1 = Spring(p['mid_bottom'], p['mid_top'], l0, *spring_laws(act, self._fr, 1),
                          count=float(a.f1_share_per_half), label='F1')
        self._f2 = Spring(p['attach_bottom'], p['attach_top'], l0,
                          *spring_laws(act, self._fr, 2),
                          count=float(a.f2_springs_per_half), label='F2')
        sys.springs = [self._f1] + ([self._f2] if self._f2.count > 0 else [])
        self._foot = st.foot_constraints[0]
        self._scale = sys.constraint_scale()
        self._g = desc.environment.gravity
        self.kinks = tape.kinks
        self.lock_rotation = tape.lock_rotation
        self.buckled_rotation = tape.buckled_rotation
        self.reference_moment = tape.lock_moment
        self.restitution = desc.full_cycle.touchdown_restitution
        self._m_half = float(np.sum(sys.node_mass)) + sum(am.m for am in sys.attached)
        self._mz_nodes = st.masses_z[1::3]
        heavy = sys.node_mass > 0
        if self.leaf_mass > 0.0:        # the regularising leaf mass: light all the same
            heavy[st.bottom + 1:st.top] = False
        self._massive = np.flatnonzero(np.repeat(heavy, 3) & np.tile([True, True, False],
                                                                     sys.n))
        inert = np.zeros(sys.ndof, dtype=bool)
        inert[self._massive] = True
        if self.corner_inertia > 0.0:       # in the step error as the foot's displacement
            inert[[self._rb, self._rt]] = True
            self._massive_rot = np.array([self._rb, self._rt])
        else:
            self._massive_rot = np.zeros(0, dtype=int)
        for am in sys.attached:
            inert[3 * am.point.node:3 * am.point.node + 3] = True
        self._light = np.flatnonzero(~inert)           # dofs without inertia
        self._damp_c = None                 # (S1 side, S2 side) corner coefficients
        self._eq_cache: dict = {}
        self.damping = self.damping_s1 = 0.0
        self._calm_shapes = []
        self._calibrate_damping(desc.full_cycle.structural_damping_ratio)

    # -- mode and layout -----------------------------------------------------------------
    def _set_mode(self, mode: Mode, y: BeamState | None = None):
        """The laws of ``mode`` at the state y (None: a static use, where no damping or
        friction force acts): the corner damping, the folds' (desc.losses, always) and the
        structural one (F1 taut) of y's side, and the feet's friction normal forces from y's
        ground force (lagged: the force of the step's start)."""
        self._fr.xi1, self._fr.xi2 = float(mode.xi1), float(mode.xi2)
        self._fr.f1_taut = not mode.f1_slack
        self._foot.active = bool(mode.contact)
        fold = self.st.fold_damping                 # always on (desc.losses)
        if mode.f1_slack or self._damp_c is None or y is None:
            self.sys.damp_diag = fold
        else:
            d = self._damping_at(y.hs.u)
            self.sys.damp_diag = d if fold is None else d + fold
        if y is not None:
            set_friction_normals(self.st, y.hs.lam, self._scale, y.contact and mode.contact)

    def _damping_at(self, u):
        """The corners' viscous coefficient of theta's side (the trailing corner, as the
        engine's tape events): S1's below the tape's peak rotation, S2's from it on."""
        side = int(min(self.corners(u)) >= self.lock_rotation)
        d = self._eq_cache.get(('damp', side))
        if d is None:
            d = np.zeros(self.sys.ndof)
            d[self._rb] = d[self._rt] = self._damp_c[side]
            self._eq_cache[('damp', side)] = d
        return d

    def _foot_index(self):
        self._foot.active = True
        return self.sys.pattern()['pcs'].index(self._foot)

    def _to_layout(self, lam, contact_from, contact_to):
        if contact_from == contact_to:
            return lam
        j = self._foot_index()
        return np.delete(lam, j) if contact_from else np.insert(lam, j, 0.0)

    # -- refinement of dense-output states -----------------------------------------------
    def _exact(self, y: BeamState) -> BeamState:
        if y.origin is None:
            return y
        if 'exact' not in y.cache:
            y0, mode, t = y.origin
            y.cache['exact'] = self._hht(y0, t - y0.t, mode)[0]
        return y.cache['exact']

    def _consistent(self, y: BeamState, mode: Mode) -> BeamState:
        """y (exact) with accelerations and multipliers consistent with ``mode``."""
        y = self._exact(y)
        if y.key == mode:
            return y
        if y.cache.get('key') != mode:
            self._set_mode(mode, y)
            hs = consistent_state(self.sys, y.t, y.hs.u, y.hs.v, self._scale,
                                  where=' (mode change)', unchecked=self._light)
            hs.a[self._light] = 0.0
            hs.Fs[self._light] = 0.0     # no stale imbalance of a light dof into HHT's step
            y.cache['key'], y.cache['cons'] = mode, BeamState(
                y.t, hs, mode.contact, mode, y.w_damp, y.w_num, w_fric=y.w_fric)
        return y.cache['cons']

    # -- energies ------------------------------------------------------------------------
    def _energy_half(self, u, v) -> float:
        return self.sys.potential_energy(u) + self.sys.kinetic_energy(u, v)

    def _hht(self, y0: BeamState, h: float, mode: Mode):
        """One HHT step of size h from the consistent y0: (BeamState, error) or BeamError."""
        self._set_mode(mode, y0)
        if h < H_TINY:
            new = self._drift(y0.hs, h)
        else:
            with np.errstate(over='ignore', invalid='ignore'):    # a diverging trial:
                new, its = hht_step(self.sys, y0.hs, h, self.alpha,  # rejected below
                                    scale=self._scale, guess=self._light_guess(y0, h))
            if new is None:
                raise BeamError(f'HHT Newton failed at t = {y0.t:.6e} s (h = {h:.3e} s, '
                                f'{its} iterations)')
            # dofs without inertia (leaf, end rotations): their Newmark recursion of (v, a)
            # is HHT's high-frequency limit, which amplifies under changing steps and turns
            # Newton's tolerance into velocities of 1e3 m/s and more over a flight; their
            # rate is the second-order backward difference instead (no memory beyond two
            # steps; they carry no momentum)
            f = self._light
            d1 = (new.u[f] - y0.hs.u[f]) / h
            if y0.prev is not None:
                u_p, h_p = y0.prev
                d1 = d1 + h / (h + h_p) * (d1 - (y0.hs.u[f] - u_p) / h_p)
            new.v[f] = d1
            new.a[f] = 0.0
        new.t = y0.t + h
        beta = 0.25 * (1.0 + self.alpha) ** 2
        m = self._massive
        da = float(np.abs(new.a[m] - y0.hs.a[m]).max())
        if len(self._massive_rot):
            r = self._massive_rot
            da = max(da, self.desc.corner.l2 * float(np.abs(new.a[r] - y0.hs.a[r]).max()))
        err = abs(beta - 1.0 / 6.0) * h * h * da / self.desc.leaf.length
        w_d = 0.0
        if self.sys.damp_diag is not None:
            c = self.sys.damp_diag
            w_d = self.st.copies * 0.5 * h * float(y0.hs.v @ (c * y0.hs.v)
                                                   + new.v @ (c * new.v))
        e0 = y0.cache.get('e')
        if e0 is None:
            e0 = y0.cache['e'] = self._energy_half(y0.hs.u, y0.hs.v)
        e1 = self._energy_half(new.u, new.v)
        w_f = 0.0
        if self.sys.friction:          # the same lagged normals as the step's forces
            w_f = self.st.copies * 0.5 * h * (self.sys.friction_power(y0.hs.u, y0.hs.v)
                                              + self.sys.friction_power(new.u, new.v))
        w_n = self.st.copies * (e0 - e1) - w_d - w_f
        out = BeamState(y0.t + h, new, mode.contact, mode, y0.w_damp + w_d, y0.w_num + w_n,
                        prev=(y0.hs.u[self._light], h) if h >= H_TINY else None,
                        w_fric=y0.w_fric + w_f, prev2=y0.prev if h >= H_TINY else None)
        out.cache['e'] = e1
        return out, err

    def _light_guess(self, y0: BeamState, h: float):
        """Newton's start for the dofs without inertia, (dofs, u at t0 + h): the quadratic
        through their last three values. They follow the massive dofs quasi-statically, and
        HHT's start at a = a_n (0 for them) left them the largest first correction (~3e-4
        of the leaf length, against ~2e-6 for the massive dofs); this start takes the mean
        Newton iterations of the default cycle from 2.89 to 2.72 a step. None without two
        steps of history (the start of a segment)."""
        if y0.prev is None or y0.prev2 is None:
            return None
        (u1, h1), (u2, h2) = y0.prev, y0.prev2
        l0 = (h + h1) * (h + h1 + h2) / (h1 * (h1 + h2))
        l1 = -h * (h + h1 + h2) / (h1 * h2)
        l2 = h * (h + h1) / ((h1 + h2) * h2)
        f = self._light
        return f, l0 * y0.hs.u[f] + l1 * u1 + l2 * u2

    def _drift(self, hs: HhtState, h: float) -> HhtState:
        """A step shorter than H_TINY by Taylor expansion at constant acceleration and
        multipliers (error h^3 x jerk, ~1e-12 m): HHT's a = du / (beta h^2) would turn
        Newton's 1e-11 m tolerance into accelerations of 1e3 m/s^2 and more."""
        u = hs.u + h * hs.v + 0.5 * h * h * hs.a
        v = hs.v + h * hs.a
        Fs = self.sys.assemble(u, hs.lam, scale=self._scale, vel=v, acc=hs.a,
                               want_k=False)[0]
        Fs[self._light] = 0.0
        return HhtState(hs.t + h, u, v, hs.a.copy(), hs.lam.copy(), Fs)

    # -- states -------------------------------------------------------------------------
    def _rest(self, t, u, lam, contact, key, w_damp=0.0, w_num=0.0, w_fric=0.0) -> BeamState:
        z = np.zeros(self.sys.ndof)
        return BeamState(t, HhtState(t, u, z, z.copy(), lam, None), contact, key, w_damp,
                         w_num, w_fric=w_fric)

    # -- integration ---------------------------------------------------------------------
    def step(self, t: float, y, h: float, t_bound: float, mode: Mode, rtol: float):
        """One accepted HHT step (``rtol`` unused: the step error is ``tol``)."""
        y0 = self._consistent(y, mode)
        if y0.t != t:
            y0 = BeamState(t, y0.hs, y0.contact, y0.key, y0.w_damp, y0.w_num,
                           w_fric=y0.w_fric)
            y0.hs.t = t
        span = t_bound - t
        h_try = min(max(h, H_TINY), self.h_max)
        h = min(h_try, span)
        if 0.5 * span < h < span:
            h = 0.5 * span               # two halves rather than a sliver at t_bound
        # no HHT step shorter than H_TINY (Newton's tolerance would turn into huge
        # accelerations); the Taylor step only for a remainder below it
        h_floor = min(H_TINY, span)
        while True:
            try:
                y1, err = self._hht(y0, h, mode)
            except BeamError:
                if h <= h_floor:          # the engine's integrator failure: CycleError
                    raise IntegrationError(f'beam HHT Newton failed at the shortest step '
                                           f'at t = {t:.6e} s (h = {h:.3e} s)') from None
                h = max(0.25 * h, h_floor)
                continue
            if err > self.tol and h > h_floor:
                h = max(h * max(0.2, 0.9 * (self.tol / err) ** (1.0 / 3.0)), h_floor)
                continue
            break
        fac = 0.9 * (self.tol / max(err, 1e-300)) ** (1.0 / 3.0)
        h_next = min(h * min(GROWTH, max(0.5, fac)), self.h_max)
        if h >= span and h < h_try:          # cut by t_bound: keep the size it tried
            h_next = max(h_next, min(h_try, self.h_max))
        return BeamStep(y0, y1, mode, h_next, self._light)

    def event_values(self, y, mode: Mode, turnaround: bool) -> dict:
        u = y.hs.u
        corners = self.corners(u)
        th = min(corners)                              # self.theta(y): the trailing corner
        vals = {('kink', i): th - r for i, r in enumerate(self.kinks)}
        vals['first_unlock'] = self.lock_rotation - max(corners)
        if not mode.f1_slack:
            vals['x1_zero'] = self._extension(u, self._f1)
        if self._f2.count > 0:
            vals['x2_zero'] = self._extension(u, self._f2)
        if mode.contact:
            vals['liftoff'] = self.contact_force(y, mode)
            if turnaround:       # the mean corner rate: the snap's own turning point
                v = y.hs.v
                vals['turnaround'] = 0.5 * (float(v[self._rt]) - float(v[self._rb]))
        else:
            vals['touchdown'] = float(self.sys.point_state(u, self.st.points['foot'])[0][1])
        return vals

    def ground_force(self, y, mode: Mode) -> float:
        """Ground force per foot: minus the foot constraint's multiplier (N)."""
        if not mode.contact:
            return 0.0
        if y.origin is None and y.key != mode:
            y = self._consistent(y, mode)
        return -float(y.hs.lam[self._foot_index()]) * self._scale

    def contact_force(self, y, mode: Mode) -> float:
        """Ground force per foot of the state consistent with the contact ``mode`` at y's
        (u, v) (N; the liftoff event). Not HHT's multiplier: that one belongs to the
        alpha-shifted balance, and after a change of step size it carries a period-2
        oscillation of up to ~0.4 N (the weight per foot is 0.34 N) against this force, so
        a liftoff located on it released feet the ground still pushed (+0.14 N) and they
        fell back at once (a 'graze' 3e-8 s later). With this force, contact and flight
        agree at the switch: the freed foot's acceleration is -W N (W > 0, the foot's
        inverse effective mass), i.e. zero at N = 0 and upward for N < 0."""
        c = y.cache.get('n_cons')
        if c is not None and c[0] == mode:
            return c[1]
        span = y.cache.get('span')
        if span is not None:
            # inside a step: linear between the step's ends. The dense output's massless
            # dofs (cubic on backward-difference rates) miss the leaf's equilibrium by
            # ~1e-8 m, which the axial stiffness of an element (~1e8 N/m) turns into ~1 N
            y0, y1, frac = span
            n = ((1.0 - frac) * self.contact_force(y0, mode)
                 + frac * self.contact_force(y1, mode))
            y.cache['n_cons'] = (mode, n)
            return n
        self._set_mode(mode, y)
        hs = consistent_state(self.sys, y.t, y.hs.u, y.hs.v, self._scale,
                              where=' (contact force)', unchecked=self._light)
        n = -float(hs.lam[self._foot_index()]) * self._scale
        y.cache['n_cons'] = (mode, n)
        return n

    def lift_off(self, y) -> BeamState:
        """The flight state of y with the feet LIFT_GAP above the ground (a rigid shift of
        picometres: the foot constraint holds them at z = 0 to rounding, and a flight that
        started a hair below the ground would never see its touchdown cross zero)."""
        y = self._exact(y)
        lam = self._to_layout(y.hs.lam, y.contact, False)
        u = y.hs.u.copy()
        # index-3 HHT holds the feet at z = 0 but leaves their vertical velocity at up to
        # ~5e-5 m/s either way: projected onto the contact constraints (G v = 0; a
        # foot leaving at -5e-5 m/s crossed LIFT_GAP again within 2e-8 s)
        self._foot.active = True
        v, _ = impulse(self.sys, u, y.hs.v, np.zeros(self.sys.pattern()['nc']))
        u[1::3] += LIFT_GAP - float(self.sys.point_state(u, self.st.points['foot'])[0][1])
        hs = HhtState(y.t, u, v, y.hs.a, lam, None)
        return BeamState(y.t, hs, False, None, y.w_damp, y.w_num, w_fric=y.w_fric)

    def impact(self, y, restitution: float) -> tuple:
        y = self._exact(y)
        sys, foot = self.sys, self.st.points['foot']
        u = y.hs.u.copy()
        u[1::3] -= float(sys.point_state(u, foot)[0][1])      # feet onto the ground
        v = y.hs.v
        v_foot = float(sys.point_kinematics(u, v, y.hs.a, foot)[1][1])
        e = impact_restitution(restitution, v_foot)
        j = self._foot_index()
        target = np.zeros(sys.pattern()['nc'])
        target[j] = -e * v_foot
        v_new, _ = impulse(sys, u, v, target)
        c = self.st.copies
        loss = c * (sys.kinetic_energy(u, v) - sys.kinetic_energy(u, v_new))
        rebounds = e > 0.0 and -e * v_foot > 0.0
        nc = len(target) - (1 if rebounds else 0)
        hs = HhtState(y.t, u, v_new, y.hs.a.copy(), np.zeros(nc), None)
        out = BeamState(y.t, hs, not rebounds, None, y.w_damp, y.w_num, w_fric=y.w_fric)
        return out, float(loss), rebounds

class BeamStep:
    """An accepted HHT step from y0 (consistent with ``mode``) to y1, with dense output."""

    def __init__(self, y0: BeamState, y1: BeamState, mode: Mode, h_next: float, light=None):
        self.y0, self.y, self.mode = y0, y1, mode
        self.light = light
        self.t_old, self.t, self.h_next = y0.t, y1.t, h_next

    def __call__(self, t: float) -> BeamState:
        if t >= self.t:
            return self.y
        if t <= self.t_old:
            return self.y0
        h = self.t - self.t_old
        s = (t - self.t_old) / h
        a0, a1 = self.y0.hs, self.y.hs
        s2, s3 = s * s, s * s * s
        u = ((2 * s3 - 3 * s2 + 1) * a0.u + (s3 - 2 * s2 + s) * h * a0.v
             + (3 * s2 - 2 * s3) * a1.u + (s3 - s2) * h * a1.v)
        v = ((6 * s2 - 6 * s) / h * (a0.u - a1.u) + (3 * s2 - 4 * s + 1) * a0.v
             + (3 * s2 - 2 * s) * a1.v)
        if self.light is not None:
            # quintic Hermite in (u, v, a) on the dofs with inertia: the cubic's curvature
            # at the step start, (6 du - h (4 v0 + 2 v1)) / h^2, ignores a0; after a liftoff
            # (foot at rest LIFT_GAP up, accelerating upwards) it dipped below the ground
            # within 0.3 us of a 90 us step and located touchdowns there. The massless
            # dofs (a = 0 by construction) keep the cubic.
            s4, s5 = s2 * s2, s2 * s3
            du = a1.u - a0.u
            uq = (a0.u + h * (s - 6 * s3 + 8 * s4 - 3 * s5) * a0.v
                  + h * h * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5) * a0.a
                  + (10 * s3 - 15 * s4 + 6 * s5) * du
                  + h * (-4 * s3 + 7 * s4 - 3 * s5) * a1.v
                  + h * h * (0.5 * s3 - s4 + 0.5 * s5) * a1.a)
            vq = ((30 * s2 - 60 * s3 + 30 * s4) / h * du
                  + (1 - 18 * s2 + 32 * s3 - 15 * s4) * a0.v
                  + h * (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) * a0.a
                  + (-12 * s2 + 28 * s3 - 15 * s4) * a1.v
                  + h * (1.5 * s2 - 4 * s3 + 2.5 * s4) * a1.a)
            f = self.light
            uq[f], vq[f] = u[f], v[f]
            u, v = uq, vq
        hs = HhtState(t, u, v, (1 - s) * a0.a + s * a1.a, (1 - s) * a0.lam + s * a1.lam, None)
        w = self.y0
        out = BeamState(t, hs, self.mode.contact, None,
                        (1 - s) * w.w_damp + s * self.y.w_damp,
                        (1 - s) * w.w_num + s * self.y.w_num, origin=(w, self.mode, t),
                        w_fric=(1 - s) * w.w_fric + s * self.y.w_fric)
        out.cache['span'] = (w, self.y, s)
        return out
