"""What a state of the beam cycle model (jumper_sim_node.models.beam.model) shows (no
rclpy): its energies by part and the works dissipated, the trailing corner theta, the
actuator springs' extensions, rates and forces, the vertical state, the outline, and the
sample row the cycle engine records (models.structure.StructureModel's ``sample_values``,
``energies``, ``dissipation``, ``f1_energy``, ``theta``, ``shape``)."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.models.beam.hht import inertia_force
from jumper_sim_node.models.beam.parts import Spring
from jumper_sim_node.models.beam.rig import BeamRig
from jumper_sim_node.models.beam.stepper import BeamStepper
from jumper_sim_node.models.beam.structure import structure_shape, vertical_state
from jumper_sim_node.models.structure import Mode

#: the named points of BeamOutputs.shape after the leaf, in its order
SHAPE_POINTS = ('corner_bottom', 'corner_top', 'mid_bottom', 'mid_top', 'attach_bottom',
                'attach_top', 'foot')


class BeamOutputs:
    """Energies, corner angles, spring values, outline and samples of the states of
    ``rig``'s structure (a dense-output state refined by ``stepper``). ``calm_shapes``:
    the lowest mode shapes of the cold equilibria, [(theta, shape)] (the calm test)."""

    def __init__(self, rig: BeamRig, stepper: BeamStepper):
        self.rig, self.stepper = rig, stepper
        self.calm_shapes: list = []

    def energies(self, y, mode: Mode) -> dict:
        rig = self.rig
        y = self.stepper.exact(y)
        rig.set_mode(mode)
        u, v, sys, c = y.hs.u, y.hs.v, rig.sys, rig.copies
        rot = sum(float(rs.energy(rs.angle(u))) for rs in sys.rotary)
        act = 0.0
        for sp in sys.springs:
            x = rig.extension(u, sp)
            act += sp.count * float(sp.energy(x))
        z_com = self.vertical(u, v, v)['z_com']
        return {'strain': c * (sys.strain_energy(u) + rot), 'actuator_elastic': c * act,
                'kinetic': c * sys.kinetic_energy(u, v),
                'gravity': c * rig.m_half * rig.gravity * z_com}

    def vertical(self, u, v, a) -> dict:
        """beam.structure.vertical_state of one state as floats; without attached masses (the
        simplified model) the same sums written out on the two corner nodes."""
        st, sys = self.rig.st, self.rig.sys
        if sys.attached:
            vs = vertical_state(st, u[None], v[None], a[None])
            return {k: float(x[0]) for k, x in vs.items()}
        b, t, mz = st.bottom, st.top, self.rig.mz_nodes
        Z = sys.X0[:, 1] + u[1::3]
        VZ, AZ = v[1::3], a[1::3]
        m = self.rig.m_half
        return {'z_bottom': float(Z[b]), 'v_bottom': float(VZ[b]), 'a_bottom': float(AZ[b]),
                    'z_top': float(Z[t]), 'v_top': float(VZ[t]), 'a_top': float(AZ[t]),
                    'z_com': float(Z @ mz) / m, 'v_com': float(VZ @ mz) / m,
                    'a_com': float(AZ @ mz) / m,
                    'ke_vertical': st.copies * 0.5 * float(mz @ (VZ * VZ))}

    def dissipation(self, y) -> dict:
        """Structural and fold damping, the feet's friction and HHT's numerical
        dissipation (J)."""
        y = self.stepper.exact(y)
        return {'damping': y.w_damp, 'friction': y.w_fric, 'numerical': y.w_num}

    def f1_energy(self, y, xi1: float) -> float:
        rig = self.rig
        y = self.stepper.exact(y)
        x = rig.extension(y.hs.u, rig.f1)
        return rig.copies * rig.f1.count * rig.actuator.energy_scalar(x, xi1)

    def _spring_values(self, u, v, sp: Spring, active: bool):
        """(extension x, its rate, force per member) of an actuator spring."""
        ln, nx, nz, wax, waz, wbx, wbz = self.rig.sys.spring_geometry(u, sp)
        ia, ib = 3 * sp.a.node, 3 * sp.b.node
        vxa, vza, oa = v[ia:ia + 3].tolist()                  # p' = u' + r' R(r) d_perp
        vxb, vzb, ob = v[ib:ib + 3].tolist()
        rate = nx * (vxb - ob * wbz - vxa + oa * waz) + nz * (vzb + ob * wbx - vza - oa * wax)
        x = ln - sp.l0
        return x, rate, (float(sp.force(x)) if active else 0.0)

    def shape(self, y) -> tuple:
        """The half model's outline (models.structure.StructureModel.shape) at y's
        displacements (a dense-output state's interpolated ones: a picture, not a
        computation)."""
        sh = structure_shape(self.rig.st, y.hs.u)
        leaf = tuple((float(x), float(z)) for x, z in sh['nodes'][sh['leaves'][0]])
        pts = sh['points']
        return (leaf,) + tuple((float(pts[k][0]), float(pts[k][1])) for k in SHAPE_POINTS)

    def sample_values(self, y, mode: Mode, at_rest: bool) -> tuple:
        rig = self.rig
        if not at_rest and y.origin is None and y.key != mode:
            y = self.stepper.consistent(y, mode)
        rig.set_mode(mode, y)
        sys, st = rig.sys, rig.st
        u = y.hs.u
        z0 = np.zeros(sys.ndof)
        v, a = (z0, z0) if at_rest else (y.hs.v, y.hs.a)
        th = rig.theta(u)
        dof, sign = rig.lead(u)
        thd, thdd = sign * float(v[dof]), sign * float(a[dof])
        fp, fv, fa = sys.point_kinematics(u, v, a, st.points['foot'])
        g = self.vertical(u, v, a)
        lam = 0.5 * st.total_mass * rig.gravity if at_rest else self.stepper.ground_force(y, mode)
        # the centre of mass's acceleration by the momentum balance of the half (gravity and
        # the foot's force are its only external forces): exact, where the nodal sum of
        # HHT's accelerations (alpha-shifted balance, a light leaf) scatters by ~0.5 % of g
        # in flight and would blur the liftoff the analysis locates on it
        g['a_com'] = lam / rig.m_half - rig.gravity
        x1, x1d, f1 = self._spring_values(u, v, rig.f1, not mode.f1_slack)
        x2, x2d, f2 = self._spring_values(u, v, rig.f2, rig.f2.count > 0)
        mid = len(sys.n1) // 2
        m_leaf = -float(sys.EI[mid]) * (float(u[3 * sys.n2[mid] + 2])
                                        - float(u[3 * sys.n1[mid] + 2])) / float(sys.L[mid])
        vals = (th, thd, thdd, float(fp[1]), float(fv[1]), float(fa[1]),
                g['z_bottom'], g['v_bottom'], g['a_bottom'], g['z_top'], g['v_top'],
                g['a_top'], g['z_com'], g['v_com'], g['a_com'], g['ke_vertical'], lam,
                x1, x1d, f1, x2, x2d, f2, rig.tape.moment(th), m_leaf,
                float(fp[0]), float(fv[0]))
        # inertial generalised force (the calm test): the inertia forces on the lowest
        # mode shape of the nearer cold equilibrium (S1 or S2), normalised to a unit mean
        # corner rotation; with a circular leaf at that equilibrium A thdd + B thd^2
        inertia = 0.0
        if not at_rest and self.calm_shapes:
            phi = min(self.calm_shapes, key=lambda c: abs(c[0] - th))[1]
            inertia = float(phi @ inertia_force(sys, u, v, a))
        ke = 0.0 if at_rest else st.copies * sys.kinetic_energy(u, v)
        return vals, inertia, ke
