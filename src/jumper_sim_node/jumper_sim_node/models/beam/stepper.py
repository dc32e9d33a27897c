"""The HHT-alpha steps of the beam cycle model (jumper_sim_node.models.beam.model; no
rclpy): one accepted step with its step-size control (hht.StepControl, the paper-mode
snap's rule; desc.beam.hht_alpha, the engine's ``rtol`` is not used), the refinement of a
dense-output state, the state consistent with a new mode, the ground force.

Steps: HHT-alpha of beam.system with Newton on the consistent tangent from a quadratic
extrapolation of the massless dofs; a step shorter than H_TINY by Taylor expansion; the
massless dofs' rates by a backward difference (HHT's high-frequency limit amplifies under
changing steps). Dense output (:class:`BeamStep`): cubic Hermite in (u, v), quintic on the
dofs with inertia, linear in a and the multipliers, cheap, for events and samples; a state
that a computation must start from (step, impact, energies, equilibrium) is refined by
re-stepping HHT from the step's start to its time (:meth:`BeamStepper.exact`).

Energy: HHT with alpha > 0 dissipates numerically. Per step, the energy defect
E_n - E_{n+1} - damping and friction work (no other non-conservative force acts within a
step) is carried as ``numerical`` work in the state (w_num)."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.integrators.explicit import IntegrationError
from jumper_sim_node.models.beam import kernels, observe
from jumper_sim_node.models.beam.hht import HhtState, StepControl, consistent_state, hht_step
from jumper_sim_node.models.beam.parts import BeamError
from jumper_sim_node.models.beam.rig import BeamRig, BeamState
from jumper_sim_node.models.structure import Mode

H_MAX = 1e-3                        # s, largest HHT step of the cycle
#: Largest step growth. The Newmark recursion of (v, a) on dofs without inertia (the leaf,
#: the end rotations: HHT's high-frequency limit) has spectral radius 0.82 at a constant
#: step, 0.90 when each step is 1.25 x the last, 1.16 at 2 x: steps that kept doubling
#: after rejections grew those velocities without bound (the snap-only run allows 2 x).
GROWTH = 1.25
H_TINY = 1e-6                       # s, shorter steps by Taylor expansion (BeamStepper)


class BeamStepper:
    """The HHT steps of ``rig``'s structure: ``alpha`` HHT's, ``tol`` the step error (leaf
    lengths ``lref``), ``corner_arm`` (L2) the lever of the corner rotations' error."""

    def __init__(self, rig: BeamRig, *, alpha: float, tol: float, h_max: float, lref: float,
                 corner_arm: float):
        self.rig, self.alpha, self.corner_arm = rig, alpha, corner_arm
        self.control = StepControl(alpha, tol, lref, h_max, GROWTH)

    # -- refinement of dense-output states -----------------------------------------------
    def exact(self, y: BeamState) -> BeamState:
        """y itself, or for a dense-output state the HHT step from its step's start to its
        time (computed once, cached in the state)."""
        if y.origin is None:
            return y
        if 'exact' not in y.cache:
            y0, mode, t = y.origin
            y.cache['exact'] = self.try_step(y0, t - y0.t, mode)[0]
        return y.cache['exact']

    def consistent(self, y: BeamState, mode: Mode) -> BeamState:
        """y (exact) with accelerations and multipliers consistent with ``mode``."""
        y = self.exact(y)
        if y.key == mode:
            return y
        if y.cache.get('key') != mode:
            self.rig.set_mode(mode, y)
            hs = consistent_state(self.rig.sys, y.t, y.hs.u, y.hs.v, self.rig.scale,
                                  where=' (mode change)', unchecked=self.rig.light)
            hs.a[self.rig.light] = 0.0
            hs.Fs[self.rig.light] = 0.0     # no stale imbalance of a light dof into HHT's step
            y.cache['key'], y.cache['cons'] = mode, BeamState(
                y.t, hs, mode.contact, mode, y.w_damp, y.w_num, w_fric=y.w_fric)
        return y.cache['cons']

    def try_step(self, y0: BeamState, h: float, mode: Mode):
        """One HHT step of size h from the consistent y0: (BeamState, error) or BeamError."""
        rig = self.rig
        rig.set_mode(mode, y0)
        if h < H_TINY:
            new = self._drift(y0.hs, h)
        else:
            new, its = hht_step(rig.sys, y0.hs, h, self.alpha, scale=rig.scale,
                                guess=self._light_guess(y0))
            if new is None:
                raise BeamError(f'HHT Newton failed at t = {y0.t:.6e} s (h = {h:.3e} s, '
                                f'{its} iterations)')
        # dofs without inertia (leaf, end rotations): their Newmark recursion of (v, a) is
        # HHT's high-frequency limit, which amplifies under changing steps and turns
        # Newton's tolerance into velocities of 1e3 m/s and more over a flight; their rate
        # is the second-order backward difference instead (no memory beyond two steps; they
        # carry no momentum). Those rates, the error's acceleration change, the damping's
        # power and the end's energy: one compiled call (observe.step_books)
        u_p, h_p = y0.prev if y0.prev is not None else (_NO_HISTORY, 0.0)
        c = rig.sys.damp_diag
        da, power, e1 = observe.step_books(
            (new.u, new.v, new.a), (y0.hs.u, y0.hs.v, y0.hs.a), rig.light, u_p, float(h_p),
            float(h), h >= H_TINY, rig.massive, rig.massive_rot, float(self.corner_arm),
            _NO_HISTORY if c is None else c, rig.sys.energy_arguments())
        new.t = y0.t + h
        err = self.control.error(h, da)
        w_d = 0.0 if c is None else rig.copies * 0.5 * h * power
        e0 = y0.cache.get('e')
        if e0 is None:
            e0 = y0.cache['e'] = rig.energy_half(y0.hs.u, y0.hs.v)
        w_f = 0.0
        if rig.sys.friction:          # the same lagged normals as the step's forces
            w_f = rig.copies * 0.5 * h * (rig.sys.friction_power(y0.hs.u, y0.hs.v)
                                          + rig.sys.friction_power(new.u, new.v))
        w_n = rig.copies * (e0 - e1) - w_d - w_f
        out = BeamState(y0.t + h, new, mode.contact, mode, y0.w_damp + w_d, y0.w_num + w_n,
                        prev=(y0.hs.u[rig.light], h) if h >= H_TINY else None,
                        w_fric=y0.w_fric + w_f, prev2=y0.prev if h >= H_TINY else None)
        out.cache['e'] = e1
        return out, err

    def _light_guess(self, y0: BeamState):
        """Newton's start for the dofs without inertia (hht_step's guess: the quadratic
        through their last three values, extrapolated in the compiled step). They follow
        the massive dofs quasi-statically, and HHT's start at a = a_n (0 for them) left them
        the largest first correction (~3e-4 of the leaf length, against ~2e-6 for the
        massive dofs); this start takes the mean Newton iterations of the default cycle from
        2.89 to 2.72 a step. None without two steps of history (the start of a segment)."""
        if y0.prev is None or y0.prev2 is None:
            return None
        (u1, h1), (u2, h2) = y0.prev, y0.prev2
        return self.rig.light, u1, u2, float(h1), float(h2)

    def _drift(self, hs: HhtState, h: float) -> HhtState:
        """A step shorter than H_TINY by Taylor expansion at constant acceleration and
        multipliers (error h^3 x jerk, ~1e-12 m): HHT's a = du / (beta h^2) would turn
        Newton's 1e-11 m tolerance into accelerations of 1e3 m/s^2 and more."""
        u = hs.u + h * hs.v + 0.5 * h * h * hs.a
        v = hs.v + h * hs.a
        Fs = self.rig.sys.assemble(u, hs.lam, scale=self.rig.scale, vel=v, acc=hs.a,
                                   want_k=False)[0]
        Fs[self.rig.light] = 0.0
        return HhtState(hs.t + h, u, v, hs.a.copy(), hs.lam.copy(), Fs)

    def step(self, t: float, y, h: float, t_bound: float, mode: Mode):
        """One accepted HHT step from (t, y) trying h, never past t_bound: BeamStep."""
        y0 = self.consistent(y, mode)
        if y0.t != t:
            y0 = BeamState(t, y0.hs, y0.contact, y0.key, y0.w_damp, y0.w_num,
                           w_fric=y0.w_fric)
            y0.hs.t = t
        span = t_bound - t
        h_try = min(max(h, H_TINY), self.control.h_max)
        h = min(h_try, span)
        if 0.5 * span < h < span:
            h = 0.5 * span               # two halves rather than a sliver at t_bound
        # no HHT step shorter than H_TINY (Newton's tolerance would turn into huge
        # accelerations); the Taylor step only for a remainder below it
        h_floor = min(H_TINY, span)
        ctrl = self.control
        while True:
            try:
                y1, err = self.try_step(y0, h, mode)
            except BeamError:
                if h <= h_floor:          # the engine's integrator failure: CycleError
                    raise IntegrationError(f'beam HHT Newton failed at the shortest step '
                                           f'at t = {t:.6e} s (h = {h:.3e} s)') from None
                h = ctrl.after_failure(h, h_floor)
                continue
            if ctrl.rejects(h, err, h_floor):
                h = ctrl.after_rejection(h, err, h_floor)
                continue
            break
        h_next = ctrl.next_size(h, err)
        if h >= span and h < h_try:          # cut by t_bound: keep the size it tried
            h_next = max(h_next, min(h_try, ctrl.h_max))
        return BeamStep(y0, y1, mode, h_next, self.rig.light)

    def ground_force(self, y, mode: Mode) -> float:
        """Ground force per foot: minus the foot constraint's multiplier (N)."""
        if not mode.contact:
            return 0.0
        if y.origin is None and y.key != mode:
            y = self.consistent(y, mode)
        return -float(y.hs.lam[self.rig.foot_index()]) * self.rig.scale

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
        self.rig.set_mode(mode, y)
        hs = consistent_state(self.rig.sys, y.t, y.hs.u, y.hs.v, self.rig.scale,
                              where=' (contact force)', unchecked=self.rig.light,
                              static_force=False)
        n = -float(hs.lam[self.rig.foot_index()]) * self.rig.scale
        y.cache['n_cons'] = (mode, n)
        return n


_NO_MASK = np.zeros(0, dtype=np.bool_)
_NO_HISTORY = np.zeros(0)
_MASKS: dict = {}


def _inert_mask(n: int, light) -> np.ndarray:
    """The mask of the n dofs but ``light`` (kept per light set: one per structure)."""
    key = (n, light.tobytes())
    m = _MASKS.get(key)
    if m is None:
        m = _MASKS[key] = np.ones(n, dtype=np.bool_)
        m[light] = False
    return m


class BeamStep:
    """An accepted HHT step from y0 (consistent with ``mode``) to y1, with dense output."""

    def __init__(self, y0: BeamState, y1: BeamState, mode: Mode, h_next: float, light=None):
        self.y0, self.y, self.mode = y0, y1, mode
        self.light = light
        #: the dofs with inertia (a mask), or an empty one without ``light`` (all cubic)
        self.inert = _NO_MASK if light is None else _inert_mask(y1.hs.u.size, light)
        self.t_old, self.t, self.h_next = y0.t, y1.t, h_next

    def __call__(self, t: float) -> BeamState:
        if t >= self.t:
            return self.y
        if t <= self.t_old:
            return self.y0
        h = self.t - self.t_old
        s = (t - self.t_old) / h
        a0, a1 = self.y0.hs, self.y.hs
        # cubic Hermite in (u, v); quintic in (u, v, a) on the dofs with inertia: the
        # cubic's curvature at the step start, (6 du - h (4 v0 + 2 v1)) / h^2, ignores a0;
        # after a liftoff (foot at rest LIFT_GAP up, accelerating upwards) it dipped below
        # the ground within 0.3 us of a 90 us step and located touchdowns there. The
        # massless dofs (a = 0 by construction) keep the cubic (kernels.dense_state).
        u, v, a, lam = kernels.dense_state(s, h, (a0.u, a0.v, a0.a, a0.lam),
                                           (a1.u, a1.v, a1.a, a1.lam), self.inert)
        hs = HhtState(t, u, v, a, lam, None)
        w = self.y0
        out = BeamState(t, hs, self.mode.contact, None,
                        (1 - s) * w.w_damp + s * self.y.w_damp,
                        (1 - s) * w.w_num + s * self.y.w_num, origin=(w, self.mode, t),
                        w_fric=(1 - s) * w.w_fric + s * self.y.w_fric)
        out.cache['span'] = (w, self.y, s)
        return out
