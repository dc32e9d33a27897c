"""What a state of the beam cycle model (jumper_sim_node.models.beam.model) shows (no
rclpy): its energies by part and the works dissipated, the trailing corner theta, the
actuator springs' extensions, rates and forces, the vertical state, the outline, and the
sample row the cycle engine records (models.structure.StructureModel's ``sample_values``,
``energies``, ``dissipation``, ``f1_energy``, ``theta``, ``shape``)."""
from __future__ import annotations

import numpy as np

from jumper_sim_node.laws.actuator import SLACK
from jumper_sim_node.models.beam import observe
from jumper_sim_node.models.beam.hht import inertia_force
from jumper_sim_node.models.beam.rig import BeamRig
from jumper_sim_node.models.beam.stepper import BeamStepper
from jumper_sim_node.models.beam.structure import vertical_state
from jumper_sim_node.models.structure import Mode

#: the named points of BeamOutputs.shape after the leaf, in its order
SHAPE_POINTS = ('corner_bottom', 'corner_top', 'mid_bottom', 'mid_top', 'attach_bottom',
                'attach_top', 'foot')
#: BeamOutputs.vertical's values but ke_vertical, in observe.lumped_vertical's order
VERTICAL = ('z_bottom', 'v_bottom', 'a_bottom', 'z_top', 'v_top', 'a_top', 'z_com', 'v_com',
            'a_com')
_NONE = np.zeros(0)


class BeamOutputs:
    """Energies, corner angles, spring values, outline and samples of the states of
    ``rig``'s structure (a dense-output state refined by ``stepper``). ``calm_shapes``:
    the lowest mode shapes of the cold equilibria, [(theta, shape)] (the calm test).
    A sample and the energies are one compiled call each (models.beam.observe) on the
    arrays set here."""

    def __init__(self, rig: BeamRig, stepper: BeamStepper):
        self.rig, self.stepper = rig, stepper
        st, sys = rig.st, rig.sys
        foot, mid = st.points['foot'], len(sys.n1) // 2
        #: observe.sample_row's rig, vertical, springs (F1, F2) and tape table
        self._rig = (np.array([rig.rb, rig.rt, foot.node, st.bottom, st.top, sys.n1[mid],
                               sys.n2[mid]], dtype=np.int64),
                     np.array([st.theta0, *foot.d, rig.m_half, rig.copies, rig.gravity,
                               sys.EI[mid], sys.L[mid]], dtype=float))
        self._vertical = (np.ascontiguousarray(sys.X0), np.ascontiguousarray(rig.mz_nodes),
                          rig.m_half)
        self._springs = observe.spring_arrays([rig.f1, rig.f2], sys.x0_list)
        self._kind, self._xi = np.zeros(2, dtype=np.int64), np.zeros(2)
        self._table = np.array(rig.tape.table[:3])         # (r, mo, k)
        self._rest = np.zeros(sys.ndof)                 # v and a of a state at rest
        self.calm_shapes = []

    @property
    def calm_shapes(self) -> list:
        return self._calm_shapes

    @calm_shapes.setter
    def calm_shapes(self, shapes: list):
        self._calm_shapes = shapes
        self._calm = (np.array([th for th, _ in shapes], dtype=float),
                      np.array([phi for _, phi in shapes], dtype=float).reshape(
                          len(shapes), self.rig.sys.ndof))

    def energies(self, y, mode: Mode) -> dict:
        rig = self.rig
        y = self.stepper.exact(y)
        rig.set_mode(mode)
        u, v, sys, c = y.hs.u, y.hs.v, rig.sys, rig.copies
        p = sys.observed()
        kind, xi = p.laws(sys.springs)
        strain, act, ke, z_com = observe.energy_parts(u, v, p.elements, p.springs, kind, xi,
                                                      p.rotary, p.table, sys.mass_diag,
                                                      p.attached, self._vertical)
        if sys.attached:
            z_com = self.vertical(u, v, v)['z_com']
        return {'strain': c * strain, 'actuator_elastic': c * act, 'kinetic': c * ke,
                'gravity': c * rig.m_half * rig.gravity * z_com}

    def event_geometry(self, u) -> tuple:
        """(theta_b, theta_t, x1, x2, foot height) at u: one compiled call
        (observe.event_geometry)."""
        return observe.event_geometry(u, self._rig, self._vertical[0], self._springs)

    def vertical(self, u, v, a) -> dict:
        """beam.structure.vertical_state of one state as floats; without attached masses (the
        simplified model) the same sums on the nodes, compiled (observe.lumped_vertical)."""
        st, sys = self.rig.st, self.rig.sys
        if sys.attached:
            vs = vertical_state(st, u[None], v[None], a[None])
            return {k: float(x[0]) for k, x in vs.items()}
        out = np.empty(10)
        observe.lumped_vertical(u, v, a, *self._vertical[:2], st.bottom, st.top,
                                self._vertical[2], out)
        vals = dict(zip(VERTICAL, out[:9].tolist()))
        vals['ke_vertical'] = st.copies * 0.5 * float(out[9])
        return vals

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

    def shape(self, y) -> tuple:
        """The half model's outline (models.structure.StructureModel.shape) at y's
        displacements (a dense-output state's interpolated ones: a picture, not a
        computation): the leaf's nodes X0 + u and the named points (structure_shape's
        values; the simulator node asks it on every marker sample, so without the arrays
        structure_shape builds for every point)."""
        st, sys = self.rig.st, self.rig.sys
        u = y.hs.u
        leaf = st.leaf_nodes[0]
        xz = sys.X0[leaf] + np.column_stack([u[0::3][leaf], u[1::3][leaf]])
        return (tuple(map(tuple, xz.tolist())),) + tuple(
            sys.point_position(u, st.points[k]) for k in SHAPE_POINTS)

    def samples_in(self, step, times, mode: Mode, at_rest: bool) -> list:
        """:meth:`sample_values` of ``step(t)`` (a stepper.BeamStep) for each t of
        ``times``: those inside the step, in motion and with lumped masses, by one compiled
        call for them all (observe.dense_sample_rows: the dense output and its sample,
        without the states)."""
        rig, sys = self.rig, self.rig.sys
        inside = [t for t in times if step.t_old < t < step.t]
        if at_rest or sys.attached or not inside:
            return [self.sample_values(step(t), mode, at_rest) for t in times]
        rig.set_laws(mode)
        a0, a1 = step.y0.hs, step.y.hs
        h = step.t - step.t_old
        kind, xi = self._springs_now()
        rows = observe.dense_sample_rows(
            np.array([(t - step.t_old) / h for t in inside]), h,
            (a0.u, a0.v, a0.a, a0.lam), (a1.u, a1.v, a1.a, a1.lam), step.inert,
            rig.foot_index() if mode.contact else -1, rig.scale,
            sys.pattern()['kernel_plan'][3], self._rig, self._vertical, self._springs, kind,
            xi, self._table, self._calm, sys.mass_diag, sys.observed().attached).tolist()
        rows.reverse()
        out = []
        for t in times:
            if step.t_old < t < step.t:
                out.append(_point(rows.pop()))
            else:
                out.append(self.sample_values(step(t), mode, at_rest))
        return out

    def sample_values(self, y, mode: Mode, at_rest: bool) -> tuple:
        """(values in the order of observe.SAMPLE but the last two, the calm test's
        inertia, the kinetic energy) of the state y in ``mode`` (at rest: v = a = 0, the
        ground force the weight's share) by one compiled call (observe.sample_row)."""
        rig = self.rig
        if not at_rest and y.origin is None and y.key != mode:
            y = self.stepper.consistent(y, mode)
        rig.set_mode(mode, y)
        sys, st = rig.sys, rig.st
        u = y.hs.u
        if at_rest:
            v = a = self._rest
            lam = 0.5 * st.total_mass * rig.gravity
        else:
            v, a = y.hs.v, y.hs.a
            lam = self.stepper.ground_force(y, mode)
        # the calm test's inertial generalised force: the inertia forces on the lowest mode
        # shape of the nearer cold equilibrium (S1 or S2), normalised to a unit mean corner
        # rotation; with a circular leaf at that equilibrium A thdd + B thd^2
        fi = inertia_force(sys, u, v, a) if not at_rest and self._calm_shapes else _NONE
        kind, xi = self._springs_now()
        p = sys.observed()
        row = observe.sample_row(u, v, a, lam, fi, self._rig, self._vertical, self._springs,
                                 kind, xi, self._table, self._calm, sys.mass_diag,
                                 p.attached)
        if sys.attached:
            g = self.vertical(u, v, a)
            row[6:14] = [g[k] for k in VERTICAL[:8]]
            row[15] = g['ke_vertical']
        return _point(row.tolist())

    def _springs_now(self) -> tuple:
        """F1's and F2's law kinds and fractions now (observe.sample_row's kind, xi)."""
        rig, kind, xi = self.rig, self._kind, self._xi
        kind[0], xi[0] = rig.f1.state()
        kind[1], xi[1] = rig.f2.state() if rig.f2.count > 0 else (SLACK, 0.0)
        return kind, xi


def _point(vals: list) -> tuple:
    """A sample row (observe.SAMPLE) as StructureModel.sample_values' (values, calm test's
    inertia, kinetic energy)."""
    return tuple(vals[:-2]), vals[-2], vals[-1]
