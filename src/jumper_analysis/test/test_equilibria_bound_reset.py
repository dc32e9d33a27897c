"""Equilibria (Fig. 1a), upper bound (Eq. 3) and reset (Eq. 18) on the paper's design."""
import math

import numpy as np
import pytest

from jumper_analysis.design import energy_bound as eb
from jumper_analysis.design import equilibria as eqm
from jumper_analysis.design import reset as rs
from jumper_description.design.description import load_description
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb.kinematics import Geometry


@pytest.fixture(scope='module')
def desc():
    return load_description()


def test_s2_matches_closed_form_and_s1_the_linear_branch(desc):
    eq = eqm.equilibria(desc)
    assert eq.s2.theta == pytest.approx(eqm.s2_closed_form(desc), abs=1e-12)
    # closed form of S1 on the first (linear) segment: k0 theta = EI (pi - 2 alpha - 2 theta)/a
    law = desc.tape_law
    k0 = law.moment[1] / law.rotation[1]
    ei_a = desc.leaf.bending_stiffness / desc.leaf.length
    s1 = ei_a * (math.pi - 2 * desc.corner.alpha) / (k0 + 2 * ei_a)
    assert eq.s1.theta == pytest.approx(s1, abs=1e-12)
    assert math.degrees(eq.s2.theta) == pytest.approx(31.343, abs=1e-3)
    assert eq.s1.stable and eq.s2.stable and not eq.u.stable
    assert eq.s1.theta < eq.u.theta < eq.s2.theta
    # U lies on the steep drop after the peak
    assert law.rotation[1] < eq.u.theta < law.rotation[2]
    # stiffness on the plateau = 2 EI / a
    assert eq.s2.stiffness == pytest.approx(2 * ei_a, rel=1e-12)
    assert len(eq.roots) == 3


def test_actuators_shift_the_equilibria_slightly(desc):
    bare, act = eqm.equilibria(desc), eqm.equilibria(desc, actuators=True)
    assert act.s1.theta < bare.s1.theta       # the cold F1 holds the structure back
    assert act.s2.theta > bare.s2.theta       # the stretched F2 pulls S2 further
    assert abs(act.s1.theta - bare.s1.theta) < math.radians(0.2)
    assert abs(act.s2.theta - bare.s2.theta) < math.radians(1.0)
    assert float(eqm.residual(desc, act.s2.theta, actuators=True)) == pytest.approx(0, abs=1e-12)


def test_no_s2_is_a_clear_error(desc):
    # M* above the leaf moment everywhere past the peak: no low-energy state
    weak = desc.with_overrides({'leaf_spring.bending_stiffness_Nmm2': 3000.0})
    with pytest.raises(eqm.EquilibriumError, match=r'no S2|no stable'):
        eqm.equilibria(weak)


def test_one_tape_bent_check_passes_for_the_paper(desc):
    chk = eqm.one_tape_bent_check(desc)
    assert chk.passes
    assert chk.moment_on_straight > desc.tape_law.lock_moment
    # closed form on the plateau: 35 deg - 2 theta_b = M* a / (2 EI)
    ei, a = desc.leaf.bending_stiffness, desc.leaf.length
    q = desc.straight_leaf_angle
    tb = 0.5 * (q - desc.tape_law.post_buckled_moment * a / (2 * ei))
    assert chk.theta_bent == pytest.approx(tb, abs=1e-12)
    assert chk.moment_on_straight == pytest.approx(2 * ei / a * (q + tb), rel=1e-12)
    # a much stiffer tape lock makes it fail
    strong = desc.with_overrides({'tape_law.lock_moment_Nmm': 900.0,
                                  'tape_law.moment_Nmm': [0, 900, 50, 50, 50]})
    assert not eqm.one_tape_bent_check(strong).passes


def test_upper_bound_without_actuation_is_the_papers(desc):
    b = eb.energy_bound(desc, 'without')
    assert b.u_act == 0.0
    assert b.u_eps == pytest.approx(0.382, rel=0.02)
    assert b.height == pytest.approx(0.556, rel=0.02)
    assert b.height == pytest.approx(b.u_eps / (0.07 * 9.81), rel=1e-12)


def test_strain_energy_is_fig1a_area(desc):
    # U_eps = 4 corners x integral_S1^S2 (M_ls - M_tape) dtheta (the area between the curves)
    eq = eqm.equilibria(desc)
    th = np.linspace(eq.s1.theta, eq.s2.theta, 400001)
    f = eqm.leaf_moment(desc, th) - eqm.tape_moment(desc, th)
    area = 4 * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(th))
    assert eb.strain_energy_released(desc, eq.s1.theta, eq.s2.theta) == pytest.approx(
        area, rel=1e-6)


def test_upper_bound_with_actuation_countings(desc):
    rows = {r['counting']: r for r in eb.counting_table(desc)}
    # the default counting (snap start -> S2, 2 F2 springs) lands within 2 % of 0.319 m
    assert abs(rows['snap']['rel_diff']) < 0.02
    assert rows['literal']['s_en_m'] < rows['transition']['s_en_m'] < rows['snap']['s_en_m']
    b = eb.energy_bound(desc, 'with')
    assert b.counting == 'snap' and b.f2_springs_total == 2.0
    assert b.x2_to > b.x2_from > 0


def test_reset_margin_positive_and_formula(desc):
    r = rs.reset_analysis(desc)
    assert r.possible and r.min_margin > 0
    assert r.theta[0] > r.theta[-1]          # S2 -> S1
    # required F2 by the explicit Eq. 18 form
    from jumper_actuation.laws import niti
    from jumper_sim_node.models.prb.kinematics import kinematics
    k = kinematics(Geometry.from_description(desc), r.theta)
    f1 = niti.cold_force(desc.actuation.niti, k.x1)
    m_t = tape_spring(desc.tape_law).moment(r.theta)
    req = -(0.5 * f1 * k.x1_d + 2 * (m_t - k.m_leaf)) / (1.0 * k.x2_d)
    np.testing.assert_allclose(r.required, req, rtol=1e-12, atol=1e-12)
    assert np.all(k.x2_d > 0) and np.all(k.x1_d < 0)
    # at S2 only the cold F1 needs overcoming: required > 0 but small
    assert 0 < r.required[0] < 5.0
    lit = rs.reset_analysis(desc, reading='literal')
    assert lit.possible and lit.f2_springs_per_half == 2.0


def test_reset_margin_batch_equals_scalar(desc):
    eq = eqm.equilibria(desc)
    g = Geometry.from_description(desc)
    geo = Geometry(**{f: np.full(3, getattr(g, f)) for f in g.__dataclass_fields__})
    mm, _th, mr = rs.reset_margin_batch(geo, desc.tape_law, desc.actuation.niti,
                                       theta_s1=np.full(3, eq.s1.theta),
                                       theta_s2=np.full(3, eq.s2.theta))
    r = rs.reset_analysis(desc)
    np.testing.assert_allclose(mm, r.min_margin, rtol=1e-9)
    np.testing.assert_allclose(mr, r.max_required, rtol=1e-9)
