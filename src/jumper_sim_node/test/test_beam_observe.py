"""The compiled observation of beam states (models.beam.observe) against its definitions:
numpy's sums (the kernels add in its order: the same bits), the energies of the parts
written out with the laws' Python forms (the lumped and the full mass model, attached
masses and all), and a sample row against the rig's own functions, the point kinematics
and a finite difference of the springs' extensions along the velocities."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from jumper_description import load_description
from jumper_sim_node.models.beam import observe
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.beam.structure import build_structure, vertical_state
from jumper_sim_node.models.structure import SAMPLE_VALUES, Mode

D = load_description()
FLOATS = st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=False)


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float64, st.integers(0, 700), elements=FLOATS))
def test_pairwise_sum_is_numpys_sum_to_the_bit(x):
    assert observe.pairwise_sum(x, 0, x.size) == np.sum(x)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 60).flatmap(lambda n: st.tuples(
    hnp.arrays(np.float64, 3 * n, elements=FLOATS),
    hnp.arrays(np.float64, 3 * n, elements=FLOATS))))
def test_strided_dot_is_the_dot_of_the_strided_rows(xy):
    x, y = xy[0][1::3], xy[1][1::3]
    ref = float(x @ y)
    scale = float(np.abs(x) @ np.abs(y))
    assert abs(observe.strided_dot(np.ascontiguousarray(x), np.ascontiguousarray(y)) - ref) \
        <= 4e-16 * x.size * scale


@pytest.fixture(scope='module')
def beam():
    return BeamModel(D, 'with')


def _state(sys, seed):
    rng = np.random.default_rng(seed)
    return rng.normal(size=sys.ndof) * 1e-3, rng.normal(size=sys.ndof), \
        rng.normal(size=sys.ndof) * 50.0


def _potential_written_out(sys, u):
    """System.potential_energy's sum with the parts' own Python laws."""
    v = sys.strain_energy(u) - float(u @ sys.f_ext)
    for sp in sys.springs:
        v += sp.count * float(sp.energy(sys.spring_geometry(u, sp)[0] - sp.l0))
    for am in sys.attached:
        v += am.m * sys.gravity * float(sys.point_state(u, am.point)[0][1])
    for rs in sys.rotary:
        v += float(rs.energy(float(rs.angle(u))))
    return v


def _kinetic_written_out(sys, u, vel):
    t = 0.5 * float(np.sum(sys.mass_diag * vel * vel))
    for am in sys.attached:
        _, pv, _ = sys.point_kinematics(u, vel, vel, am.point)
        om = float(vel[3 * am.point.node + 2])
        t += 0.5 * am.m * float(pv @ pv) + 0.5 * am.J * om * om
    return t


@pytest.mark.parametrize('mass_model', ['simplified', 'distributed'])
def test_energies_equal_the_parts_written_out(mass_model):
    """Potential and kinetic energy of one state and of a batch of states (the snap's
    series) equal the sums over the parts with their Python laws: elements, cold F2
    springs, the paper's M* loads, gravity on nodes and (distributed masses) on attached
    ones, their inertia."""
    sys = build_structure(D, 'with', mass_model=mass_model, gravity=9.81).system
    assert bool(sys.attached) == (mass_model == 'distributed')
    states = [_state(sys, seed) for seed in range(4)]
    for u, v, _ in states:
        assert sys.potential_energy(u) == pytest.approx(_potential_written_out(sys, u),
                                                        rel=1e-13, abs=1e-15)
        assert sys.kinetic_energy(u, v) == pytest.approx(_kinetic_written_out(sys, u, v),
                                                         rel=1e-13)
        assert sys.mechanical_energy(u, v) == sys.potential_energy(u) + sys.kinetic_energy(u, v)
    U, V = np.array([s[0] for s in states]), np.array([s[1] for s in states])
    assert sys.potential_energy(U).tolist() == [sys.potential_energy(u) for u in U]
    assert sys.kinetic_energy(U, V).tolist() == [sys.kinetic_energy(u, v) for u, v in zip(U, V)]


def test_the_cycle_rigs_energies_equal_the_parts_written_out(beam):
    """The cycle model's half (tape laws on the end rotations, F1 and F2 at the mode's
    fractions, F1 slack or taut): energy_half and the energies by part."""
    rig, sys = beam.rig, beam.sys
    u, v, _ = _state(sys, 7)
    for mode in (Mode(True, False, 0.4, 0.6), Mode(False, True, 0.0, 0.3)):
        rig.set_mode(mode)
        ref = _potential_written_out(sys, u) + _kinetic_written_out(sys, u, v)
        assert rig.energy_half(u, v) == pytest.approx(ref, rel=1e-13)
        y = rig.rest(0.0, u, np.zeros(sys.pattern()['nc']), True, mode)
        y.hs.v = v
        e, c = beam.energies(y, mode), rig.copies
        tapes = sum(float(rs.energy(float(rs.angle(u)))) for rs in sys.rotary)
        springs = sum(sp.count * float(sp.energy(rig.extension(u, sp))) for sp in sys.springs)
        z_com = float(vertical_state(beam.st, u[None], v[None], v[None])['z_com'][0])
        assert e['strain'] == pytest.approx(c * (sys.strain_energy(u) + tapes), rel=1e-13)
        assert e['actuator_elastic'] == pytest.approx(c * springs, rel=1e-13, abs=1e-18)
        assert e['kinetic'] == pytest.approx(c * _kinetic_written_out(sys, u, v), rel=1e-13)
        assert e['gravity'] == pytest.approx(c * rig.m_half * rig.gravity * z_com, rel=1e-13)


def test_a_sample_row_equals_its_definitions(beam):
    """Every column of sample_values against the rig's functions, the foot's point
    kinematics, structure.vertical_state, the laws, and the springs' rates against a
    central difference of their extensions along v."""
    rig, sys, st_ = beam.rig, beam.sys, beam.st
    mode = Mode(True, False, 0.4, 0.6)
    y = beam.equilibrium('s2', 0.4, 0.6)
    u0, v, a = _state(sys, 3)
    u = y.hs.u + 1e-2 * u0
    y.hs.u, y.hs.v, y.hs.a = u, v, a
    vals, inertia, ke = beam.sample_values(y, mode, False)
    got = dict(zip(SAMPLE_VALUES, vals))
    th = rig.theta(u)
    dof, sign = rig.lead(u)
    fp, fv, fa = sys.point_kinematics(u, v, a, st_.points['foot'])
    vs = {k: float(x[0]) for k, x in vertical_state(st_, u[None], v[None], a[None]).items()}
    lam = beam.ground_force(y, mode)
    ref = {'theta': th, 'theta_dot': sign * v[dof], 'theta_ddot': sign * a[dof],
           'z': fp[1], 'z_dot': fv[1], 'z_ddot': fa[1], 'y_foot': fp[0], 'y_foot_dot': fv[0],
           'ground_force_per_foot': lam, 'a_com': lam / rig.m_half - rig.gravity,
           'm_tape': rig.tape.moment(th),
           'x1': rig.extension(u, rig.f1), 'x2': rig.extension(u, rig.f2)}
    ref |= {k: vs[k] for k in ('z_bottom', 'v_bottom', 'a_bottom', 'z_top', 'v_top', 'a_top',
                               'z_com', 'v_com', 'ke_vertical')}
    ref['f1_force'] = rig.f1.force(ref['x1'])
    ref['f2_force'] = rig.f2.force(ref['x2'])
    h = 1e-7
    for k, sp in (('x1_dot', rig.f1), ('x2_dot', rig.f2)):
        ref[k] = (rig.extension(u + h * v, sp) - rig.extension(u - h * v, sp)) / (2 * h)
    for key, val in ref.items():
        tol = 1e-6 if key.endswith('_dot') and key[0] == 'x' else 1e-12
        assert got[key] == pytest.approx(float(val), rel=tol, abs=1e-15), key
    # the foot's velocity and acceleration: derivatives of its position along the motion
    foot, h2 = st_.points['foot'], 1e-4
    def pos(t):
        return sys.point_state(u + t * v + 0.5 * t * t * a, foot)[0]
    assert np.allclose(fv, (pos(h2) - pos(-h2)) / (2 * h2), rtol=1e-6, atol=1e-9)
    assert np.allclose(fa, (pos(h2) - 2 * pos(0.0) + pos(-h2)) / h2 ** 2, rtol=1e-5, atol=1e-4)
    mid = len(sys.n1) // 2
    assert got['m_leaf'] == pytest.approx(
        -sys.EI[mid] * (u[3 * sys.n2[mid] + 2] - u[3 * sys.n1[mid] + 2]) / sys.L[mid],
        rel=1e-12)
    assert ke == pytest.approx(rig.copies * _kinetic_written_out(sys, u, v), rel=1e-13)
    calm = beam.outputs.calm_shapes
    phi = min(calm, key=lambda c: abs(c[0] - th))[1]
    assert inertia == pytest.approx(float(phi @ (sys.mass_diag * a)), rel=1e-12)
    rest, inertia0, ke0 = beam.sample_values(y, mode, True)
    assert (inertia0, ke0) == (0.0, 0.0)
    assert dict(zip(SAMPLE_VALUES, rest))['ground_force_per_foot'] == pytest.approx(
        0.5 * st_.total_mass * rig.gravity)


@pytest.mark.parametrize('contact', [True, False])
def test_a_steps_samples_are_those_of_its_dense_states_to_the_bit(beam, contact):
    """samples_in (the engine's samples of a step in one compiled call, no state built)
    equals sample_values of step(t) for every t, inside the step and at its ends, in
    contact and in flight, moving and at rest."""
    mode = Mode(contact, False, 0.4, 0.2)
    y = beam.equilibrium('s1')     # cold: the step starts from its state consistent with mode
    step = beam.step(0.0, y, 2e-5, 1e-3, mode, 1e-6)
    step = beam.step(step.t, step.y, step.h_next, 1e-3, mode, 1e-6)
    assert step.t > step.t_old
    times = [step.t_old + f * (step.t - step.t_old) for f in (0.0, 0.1, 0.5, 0.9, 1.0)]
    for at_rest in (False, True):
        got = beam.samples_in(step, times, mode, at_rest)
        ref = [beam.sample_values(step(t), mode, at_rest) for t in times]
        assert got == ref, at_rest


def test_the_outline_is_structure_shapes(beam):
    """BeamOutputs.shape (the marker samples' outline) has structure_shape's floats."""
    from jumper_sim_node.models.beam.outputs import SHAPE_POINTS
    from jumper_sim_node.models.beam.structure import structure_shape
    y = beam.equilibrium('s1')
    u0, _, _ = _state(beam.sys, 5)
    y.hs.u = y.hs.u + u0
    sh = structure_shape(beam.st, y.hs.u)
    leaf = tuple((float(x), float(z)) for x, z in sh['nodes'][sh['leaves'][0]])
    pts = sh['points']
    assert beam.shape(y) == (leaf,) + tuple((float(pts[k][0]), float(pts[k][1]))
                                            for k in SHAPE_POINTS)
