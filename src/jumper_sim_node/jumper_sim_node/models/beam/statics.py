"""Statics of the beam model (a mixin of :class:`jumper_sim_node.models.beam.model.BeamModel`):
the rest state placed by rotation control, the stable equilibria of S1 and S2 found by a
held mean corner rotation and its holding moment, the equilibrium near a state under
given fractions (the quasistatic phases' projection), and the lowest vibration mode of a
linearised equilibrium, which calibrates the corner damping."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from jumper_sim_node.models.beam.assembly import band_to_dense
from jumper_sim_node.models.beam.parts import BeamError, LinearConstraint
from jumper_sim_node.models.beam.structure import place_structure
from jumper_sim_node.models.structure import KINK_MARGIN, Mode

if TYPE_CHECKING:
    from jumper_sim_node.models.beam.model import BeamState

SCAN_STEP = math.radians(0.5)       # rad, holding-moment scan of the equilibrium search


class BeamStatics:
    """Equilibria, rest states and the lowest mode of a BeamModel (its structure, modes
    and caches)."""

    def _calibrate_damping(self, zeta: float):
        """The corner coefficient of each side from the lowest mode of its cold equilibrium
        (S1's, S2's; S2's for both where there is no S1), and those modes' shapes for the
        calm test, normalised to a unit mean corner rotation (each mode computed once)."""
        s2 = self.equilibrium('s2')
        if s2 is None:
            return
        modes = [(eq, self._lowest_mode(eq)) for eq in (self.equilibrium('s1'), s2)
                 if eq is not None]
        c1, c2 = (self._corner_damping(mode, zeta) for _eq, mode in (modes[0], modes[-1]))
        self._damp_c = (c1, c2)
        self.damping, self.damping_s1 = 2.0 * c2, 2.0 * c1
        for eq, (_omega, phi, _m) in modes:
            phi = phi / (0.5 * (phi[self._rt] - phi[self._rb]))
            self._calm_shapes.append((self.theta(eq), phi))

    def rest_state(self, theta: float) -> BeamState:
        """Placed by rotation control at corner rotation theta (cold F2, F1 slack: the
        paper's snap start) and let go: at rest, not in equilibrium."""
        self._set_mode(Mode(True, True, 0.0, 0.0))
        u, _ = place_structure(self.st, theta)
        for c in self.st.rotation_constraints:
            c.active = False
        nc = self.sys.pattern()['nc']
        return self._rest(0.0, u, np.zeros(nc), True, None)

    def _mean_rotation_constraint(self):
        if 'mean' not in self._eq_cache:
            c = LinearConstraint((self._rb, self._rt), (-0.5, 0.5), 0.0, 'mean rotation',
                                 active=False)
            self.sys.lconstraints.append(c)
            self._eq_cache['mean'] = c
        return self._eq_cache['mean']

    def _held_at(self, th, u0, lam0):
        """Static equilibrium with the mean corner rotation held at th: (u, lam, Q) with Q
        = -dV/dtheta the holding moment (its multiplier)."""
        c = self._mean_rotation_constraint()
        c.value = th - self.st.theta0
        u, lam, _ = self.sys.solve_static(u0, lam0, where=f' (mean rotation held at '
                                                          f'{math.degrees(th):.3f} deg)')
        P = self.sys.pattern()
        j = len(P['pcs']) + P['lcs'].index(c)
        return u, lam, float(lam[j]) * self._scale

    def equilibrium(self, branch: str, xi1: float = 0.0, xi2: float = 0.0):
        """Stable equilibrium in contact on 's1' (tape rising branch, the root nearest the
        peak) or 's2' (beyond the foot of the drop, the first root): the mean rotation is
        held (Q the holding moment) from a symmetric placement on the branch, Q scanned in
        SCAN_STEP for its fall through zero, the root polished (brentq), the hold
        released and Newton run on the free structure."""
        if branch not in ('s1', 's2'):
            raise ValueError(f"branch must be 's1' or 's2', got {branch!r}")
        key = (branch, float(xi1), float(xi2))
        if key not in self._eq_cache:
            self._eq_cache[key] = self._find_equilibrium(branch, Mode(True, False, xi1, xi2))
        return self._eq_cache[key]

    def _find_equilibrium(self, branch, mode):
        self._set_mode(mode)
        law = self.desc.tape_law
        if branch == 's1':
            th, stop, d = law.lock_rotation - 0.5 * SCAN_STEP, law.lock_rotation - 0.35, -1.0
        else:
            th, stop, d = (self.buckled_rotation + 0.5 * SCAN_STEP,
                           min(law.rotation[-1], 1.4), 1.0)
        u, _ = place_structure(self.st, th)
        for c in self.st.rotation_constraints:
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
                    start = (u, lam)
                    root = brentq(lambda x: self._held_at(x, *start)[2], lo, hi, xtol=1e-13)
                    u, lam, _ = self._held_at(root, u, lam)
                    break
                th, u, lam, q = th_n, u_n, lam_n, q_n
            else:
                return None
            P = self.sys.pattern()
            lam = np.delete(lam, len(P['pcs']) + P['lcs'].index(mean))
        except BeamError:
            return None
        finally:
            mean.active = False
        u, lam, _ = self.sys.solve_static(u, lam, where=f' ({branch} equilibrium)')
        return self._rest(0.0, u, lam, True, mode)

    def equilibrium_near(self, y, mode: Mode, max_shift: float):
        y = self._exact(y)
        m = Mode(True, mode.f1_slack, mode.xi1, mode.xi2)
        lam0 = self._to_layout(y.hs.lam, y.contact, True)
        self._set_mode(m)
        try:
            u, lam, _ = self.sys.solve_static(y.hs.u, lam0, where=f' at t = {y.t:.6f} s')
        except BeamError:
            return None
        new = self._rest(y.t, u, lam, True, m, y.w_damp, y.w_num, y.w_fric)
        for a, b in zip(self.corners(y.hs.u), self.corners(u)):
            if abs(b - a) > max_shift:
                return None
            if any(min(a, b) - KINK_MARGIN < r < max(a, b) + KINK_MARGIN for r in self.kinks):
                return None                 # a tape near or past a breakpoint: dynamics
        new.hs.Fs = self.sys.assemble(u, lam, scale=self._scale, want_k=False)[0]
        return new

    def _lowest_mode(self, eq: BeamState):
        """(omega, phi, M) of the lowest vibration mode of the linearised constrained
        structure at the equilibrium eq (generalised eigenproblem of the KKT tangent
        against the mass matrix; massless directions have infinite eigenvalues)."""
        sys, n = self.sys, self.sys.ndof
        self._set_mode(eq.key)
        sys.damp_diag = None
        _, _, _, ab, P = sys.assemble(eq.hs.u, eq.hs.lam, scale=self._scale)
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
        return 2.0 * zeta * omega * mm / (phi[self._rb] ** 2 + phi[self._rt] ** 2)
