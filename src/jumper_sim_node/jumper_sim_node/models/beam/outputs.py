"""What a beam model state shows (a mixin of :class:`jumper_sim_node.models.beam.model.BeamModel`):
its energies by part and the works dissipated, the trailing corner theta and the corner
rotations, the actuator springs' extensions, rates and forces, the vertical state, the
outline, and the sample row the cycle engine records (structure_model.StructureModel's
``sample_values``, ``energies``, ``dissipation``, ``f1_energy``, ``theta``, ``shape``)."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.models.beam.hht import inertia_force
from jumper_sim_node.models.beam.parts import Spring
from jumper_sim_node.models.beam.structure import structure_shape, vertical_state
from jumper_sim_node.models.structure import Mode

#: the named points of BeamOutputs.shape after the leaf, in its order
SHAPE_POINTS = ('corner_bottom', 'corner_top', 'mid_bottom', 'mid_top', 'attach_bottom',
                'attach_top', 'foot')


class BeamOutputs:
    """Energies, corner angles, spring values, outline and samples of a BeamModel's states
    (its structure, laws and modes)."""

    def energies(self, y, mode: Mode) -> dict:
        y = self._exact(y)
        self._set_mode(mode)
        u, v, sys, c = y.hs.u, y.hs.v, self.sys, self.st.copies
        rot = sum(float(rs.energy(rs.angle(u))) for rs in sys.rotary)
        act = 0.0
        for sp in sys.springs:
            x = self._extension(u, sp)
            act += sp.count * float(sp.energy(x))
        z_com = self._vertical(u, v, v)['z_com']
        return {'strain': c * (sys.strain_energy(u) + rot), 'actuator_elastic': c * act,
                'kinetic': c * sys.kinetic_energy(u, v),
                'gravity': c * self._m_half * self._g * z_com}

    def _vertical(self, u, v, a) -> dict:
        """beam.vertical_state of one state as floats; without attached masses (the
        simplified model) the same sums written out on the two corner nodes."""
        st, sys = self.st, self.sys
        if sys.attached:
            vs = vertical_state(st, u[None], v[None], a[None])
            return {k: float(x[0]) for k, x in vs.items()}
        b, t, mz = st.bottom, st.top, self._mz_nodes
        Z = sys.X0[:, 1] + u[1::3]
        VZ, AZ = v[1::3], a[1::3]
        m = self._m_half
        return dict(z_bottom=float(Z[b]), v_bottom=float(VZ[b]), a_bottom=float(AZ[b]),
                    z_top=float(Z[t]), v_top=float(VZ[t]), a_top=float(AZ[t]),
                    z_com=float(Z @ mz) / m, v_com=float(VZ @ mz) / m,
                    a_com=float(AZ @ mz) / m,
                    ke_vertical=st.copies * 0.5 * float(mz @ (VZ * VZ)))

    def dissipation(self, y) -> dict:
        """Structural and fold damping, the feet's friction and HHT's numerical
        dissipation (J)."""
        y = self._exact(y)
        return {'damping': y.w_damp, 'friction': y.w_fric, 'numerical': y.w_num}

    def f1_energy(self, y, xi1: float) -> float:
        y = self._exact(y)
        x = self._extension(y.hs.u, self._f1)
        return self.st.copies * self._f1.count * self.actuator.energy_scalar(x, xi1)

    def _extension(self, u, sp: Spring) -> float:
        return self.sys.spring_geometry(u, sp)[0] - sp.l0

    def corners(self, u) -> tuple:
        """(theta_b, theta_t): the bottom and top corner rotations (rad)."""
        return (self.st.theta0 - float(u[self._rb]), self.st.theta0 + float(u[self._rt]))

    def _lead(self, u) -> tuple:
        """(dof, sign) of the trailing corner (theta's): theta = theta0 + sign u[dof]."""
        th_b, th_t = self.corners(u)
        return (self._rt, 1.0) if th_t <= th_b else (self._rb, -1.0)

    def theta(self, y) -> float:
        return min(self.corners(y.hs.u))

    def _spring_values(self, u, v, sp: Spring, active: bool):
        """(extension x, its rate, force per member) of an actuator spring."""
        ln, nx, nz, wax, waz, wbx, wbz = self.sys.spring_geometry(u, sp)
        ia, ib = 3 * sp.a.node, 3 * sp.b.node
        vxa, vza, oa = v[ia:ia + 3].tolist()                  # p' = u' + r' R(r) d_perp
        vxb, vzb, ob = v[ib:ib + 3].tolist()
        rate = nx * (vxb - ob * wbz - vxa + oa * waz) + nz * (vzb + ob * wbx - vza - oa * wax)
        x = ln - sp.l0
        return x, rate, (float(sp.force(x)) if active else 0.0)

    def shape(self, y) -> tuple:
        """The half model's outline (structure_model.StructureModel.shape) at y's
        displacements (a dense-output state's interpolated ones: a picture, not a
        computation)."""
        sh = structure_shape(self.st, y.hs.u)
        leaf = tuple((float(x), float(z)) for x, z in sh['nodes'][sh['leaves'][0]])
        pts = sh['points']
        return (leaf,) + tuple((float(pts[k][0]), float(pts[k][1])) for k in SHAPE_POINTS)

    def sample_values(self, y, mode: Mode, at_rest: bool) -> tuple:
        if not at_rest and y.origin is None and y.key != mode:
            y = self._consistent(y, mode)
        self._set_mode(mode, y)
        sys, st = self.sys, self.st
        u = y.hs.u
        z0 = np.zeros(sys.ndof)
        v, a = (z0, z0) if at_rest else (y.hs.v, y.hs.a)
        th = self.theta(y)
        dof, sign = self._lead(u)
        thd, thdd = sign * float(v[dof]), sign * float(a[dof])
        fp, fv, fa = sys.point_kinematics(u, v, a, st.points['foot'])
        g = self._vertical(u, v, a)
        if at_rest:
            lam = 0.5 * st.total_mass * self._g
        else:
            lam = self.ground_force(y, mode)
        # the centre of mass's acceleration by the momentum balance of the half (gravity and
        # the foot's force are its only external forces): exact, where the nodal sum of
        # HHT's accelerations (alpha-shifted balance, a light leaf) scatters by ~0.5 % of g
        # in flight and would blur the liftoff the analysis locates on it
        g['a_com'] = lam / self._m_half - self._g
        x1, x1d, f1 = self._spring_values(u, v, self._f1, not mode.f1_slack)
        x2, x2d, f2 = self._spring_values(u, v, self._f2, self._f2.count > 0)
        mid = len(sys.n1) // 2
        m_leaf = -float(sys.EI[mid]) * (float(u[3 * sys.n2[mid] + 2])
                                        - float(u[3 * sys.n1[mid] + 2])) / float(sys.L[mid])
        vals = (th, thd, thdd, float(fp[1]), float(fv[1]), float(fa[1]),
                g['z_bottom'], g['v_bottom'], g['a_bottom'], g['z_top'], g['v_top'],
                g['a_top'], g['z_com'], g['v_com'], g['a_com'], g['ke_vertical'], lam,
                x1, x1d, f1, x2, x2d, f2, self.tape.moment(th), m_leaf,
                float(fp[0]), float(fv[0]))
        # inertial generalised force (the calm test): the inertia forces on the lowest
        # mode shape of the nearer cold equilibrium (S1 or S2), normalised to a unit mean
        # corner rotation; with a circular leaf at that equilibrium A thdd + B thd^2
        inertia = 0.0
        if not at_rest and self._calm_shapes:
            phi = min(self._calm_shapes, key=lambda c: abs(c[0] - th))[1]
            inertia = float(phi @ inertia_force(sys, u, v, a))
        ke = 0.0 if at_rest else st.copies * sys.kinetic_energy(u, v)
        return vals, inertia, ke
