"""Statics of the beam cycle model (jumper_sim_node.models.beam.model; no rclpy): the rest
state placed by rotation control, the stable equilibria of S1 and S2 found by a held mean
corner rotation and its holding moment (the model's one equilibrium residual), the
equilibrium near a state under given fractions (the quasistatic phases' projection), and
the lowest vibration mode of a linearised equilibrium, which calibrates the corner
damping."""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from jumper_sim_node.models.beam.assembly import band_to_dense
from jumper_sim_node.models.beam.parts import BeamError, LinearConstraint
from jumper_sim_node.models.beam.rig import BeamRig, BeamState
from jumper_sim_node.models.beam.stepper import BeamStepper
from jumper_sim_node.models.beam.structure import place_structure
from jumper_sim_node.models.structure import KINK_MARGIN, Mode

SCAN_STEP = math.radians(0.5)       # rad, holding-moment scan of the equilibrium search


class BeamStatics:
    """Equilibria, rest states and the lowest mode of ``rig``'s structure (a dense-output
    state refined by ``stepper``); ``tape_law`` the description's."""

    def __init__(self, rig: BeamRig, stepper: BeamStepper, tape_law):
        self.rig, self.stepper, self.tape_law = rig, stepper, tape_law
        self._cache: dict = {}

    def calibrate_damping(self, zeta: float):
        """The corner coefficient of each side from the lowest mode of its cold equilibrium
        (S1's, S2's; S2's for both where there is no S1), and those modes' shapes for the
        calm test, normalised to a unit mean corner rotation (each mode computed once):
        ((c_s1, c_s2), [(theta, shape), ...]), or None without an S2."""
        s2 = self.equilibrium('s2')
        if s2 is None:
            return None
        modes = [(eq, self.lowest_mode(eq)) for eq in (self.equilibrium('s1'), s2)
                 if eq is not None]
        c1, c2 = (self._corner_damping(mode, zeta) for _eq, mode in (modes[0], modes[-1]))
        rig, shapes = self.rig, []
        for eq, (_omega, mode, _m) in modes:
            shapes.append((rig.theta(eq.hs.u), mode / (0.5 * (mode[rig.rt] - mode[rig.rb]))))
        return (c1, c2), shapes

    def rest_state(self, theta: float) -> BeamState:
        """Placed by rotation control at corner rotation theta (cold F2, F1 slack: the
        paper's snap start) and let go: at rest, not in equilibrium."""
        rig = self.rig
        rig.set_mode(Mode(True, True, 0.0, 0.0))
        u, _ = place_structure(rig.st, theta)
        for c in rig.st.rotation_constraints:
            c.active = False
        nc = rig.sys.pattern()['nc']
        return rig.rest(0.0, u, np.zeros(nc), True, None)

    def _mean_rotation_constraint(self):
        if 'mean' not in self._cache:
            rig = self.rig
            c = LinearConstraint((rig.rb, rig.rt), (-0.5, 0.5), 0.0, 'mean rotation',
                                 active=False)
            rig.sys.lconstraints.append(c)
            self._cache['mean'] = c
        return self._cache['mean']

    def _held_at(self, th, u0, lam0):
        """Static equilibrium with the mean corner rotation held at th: (u, lam, Q) with Q
        = -dV/dtheta the holding moment (its multiplier)."""
        c = self._mean_rotation_constraint()
        sys = self.rig.sys
        c.value = th - self.rig.st.theta0
        u, lam, _ = sys.solve_static(u0, lam0, where=f' (mean rotation held at '
                                                     f'{math.degrees(th):.3f} deg)')
        P = sys.pattern()
        j = len(P['pcs']) + P['lcs'].index(c)
        return u, lam, float(lam[j]) * self.rig.scale

    def equilibrium(self, branch: str, xi1: float = 0.0, xi2: float = 0.0):
        """Stable equilibrium in contact on 's1' (tape rising branch, the root nearest the
        peak) or 's2' (beyond the foot of the drop, the first root): the mean rotation is
        held (Q the holding moment) from a symmetric placement on the branch, Q scanned in
        SCAN_STEP for its fall through zero, the root polished (brentq), the hold
        released and Newton run on the free structure."""
        if branch not in ('s1', 's2'):
            raise ValueError(f"branch must be 's1' or 's2', got {branch!r}")
        key = (branch, float(xi1), float(xi2))
        if key not in self._cache:
            self._cache[key] = self._find_equilibrium(branch, Mode(True, False, xi1, xi2))
        return self._cache[key]

    def _find_equilibrium(self, branch, mode):
        rig = self.rig
        rig.set_mode(mode)
        law = self.tape_law
        if branch == 's1':
            th, stop, d = law.lock_rotation - 0.5 * SCAN_STEP, law.lock_rotation - 0.35, -1.0
        else:
            th, stop, d = (rig.tape.buckled_rotation + 0.5 * SCAN_STEP,
                           min(law.rotation[-1], 1.4), 1.0)
        u, _ = place_structure(rig.st, th)
        for c in rig.st.rotation_constraints:
            c.active = False
        mean = self._mean_rotation_constraint()
        mean.active = True
        try:
            u, lam, q = self._held_at(th, u, None)
            while d * (stop - th) > 0.0:
                th_n = th + d * SCAN_STEP
                u_n, lam_n, q_n = self._held_at(th_n, u, lam)
                lo, hi = (th_n, th) if d < 0 else (th, th_n)
                q_lo, q_hi = (q_n, q) if d < 0 else (q, q_n)
                if q_lo > 0.0 >= q_hi:
                    root = brentq(lambda x, start=(u, lam): self._held_at(x, *start)[2], lo, hi,
                                  xtol=1e-13)
                    u, lam, _ = self._held_at(root, u, lam)
                    break
                th, u, lam, q = th_n, u_n, lam_n, q_n
            else:
                return None
            P = rig.sys.pattern()
            lam = np.delete(lam, len(P['pcs']) + P['lcs'].index(mean))
        except BeamError:
            return None
        finally:
            mean.active = False
        u, lam, _ = rig.sys.solve_static(u, lam, where=f' ({branch} equilibrium)')
        return rig.rest(0.0, u, lam, True, mode)

    def equilibrium_near(self, y, mode: Mode, max_shift: float):
        """The static equilibrium under ``mode``'s fractions reached from y by Newton, or
        None where it fails, either corner moves by more than max_shift or comes within
        KINK_MARGIN of a tape breakpoint (the dynamics take those)."""
        rig = self.rig
        y = self.stepper.exact(y)
        m = Mode(True, mode.f1_slack, mode.xi1, mode.xi2)
        lam0 = rig.to_layout(y.hs.lam, y.contact, True)
        rig.set_mode(m)
        try:
            u, lam, _ = rig.sys.solve_static(y.hs.u, lam0, where=f' at t = {y.t:.6f} s')
        except BeamError:
            return None
        new = rig.rest(y.t, u, lam, True, m, y.w_damp, y.w_num, y.w_fric)
        kinks = rig.tape.kinks
        for a, b in zip(rig.corners(y.hs.u), rig.corners(u)):
            if abs(b - a) > max_shift:
                return None
            if any(min(a, b) - KINK_MARGIN < r < max(a, b) + KINK_MARGIN for r in kinks):
                return None                 # a tape near or past a breakpoint: dynamics
        new.hs.Fs = rig.sys.assemble(u, lam, scale=rig.scale, want_k=False)[0]
        return new

    def lowest_mode(self, eq: BeamState):
        """(omega, phi, M) of the lowest vibration mode of the linearised constrained
        structure at the equilibrium eq (generalised eigenproblem of the KKT tangent
        against the mass matrix; massless directions have infinite eigenvalues)."""
        sys, n = self.rig.sys, self.rig.sys.ndof
        self.rig.set_mode(eq.key)
        sys.damp_diag = None
        _, _, _, ab, P = sys.assemble(eq.hs.u, eq.hs.lam, scale=self.rig.scale)
        K = band_to_dense(ab, P)
        z = np.zeros(n)
        Mfull = band_to_dense(sys.assemble(eq.hs.u, None, kstat=0.0, vel=z, acc=z, cm=1.0,
                                           cv=0.0, scale=1.0, kcol=1.0)[3], P)
        B = np.zeros_like(K)
        B[:n, :n] = Mfull[:n, :n]
        w, vr = scipy.linalg.eig(K, B, homogeneous_eigvals=True)
        al, be = w
        ok = np.abs(be) > 1e-12 * np.abs(al)
        lam = np.where(ok, (al / np.where(ok, be, 1.0)).real, np.inf)
        lam = np.where(lam > 0.0, lam, np.inf)
        i = int(np.argmin(lam))
        if not math.isfinite(lam[i]):
            raise BeamError('no vibration mode at the equilibrium: no damping reference')
        return math.sqrt(lam[i]), vr[:n, i].real, B[:n, :n]

    def _corner_damping(self, mode: tuple, zeta: float) -> float:
        """The viscous coefficient on both end rotations that gives the lowest mode
        (omega, phi, M) of a linearised cold equilibrium the damping ratio zeta (see the
        module doc)."""
        omega, phi, M = mode
        mm = float(phi @ M @ phi)
        return 2.0 * zeta * omega * mm / (phi[self.rig.rb] ** 2 + phi[self.rig.rt] ** 2)
