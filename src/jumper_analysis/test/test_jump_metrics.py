"""Contact force, liftoff and jump metrics (jumper_analysis.metrics.jump): the paper's
liftoff (jump_metrics) and the jump of jumper_sim_node.cycle.flights (JumpDetector, snap_jump)."""

import math

import numpy as np
import pytest

from jumper_analysis.metrics.jump import (
    ZERO_FORCE_TOL_N,
    JumpDetector,
    SnapJump,
    contact_force_eq15,
    contact_force_momentum,
    jump_metrics,
    locate_liftoff,
    plausibility,
    snap_jump,
)
from jumper_description.design.description import load_description
from jumper_sim_node.cycle.runner import run_full_cycle
from jumper_sim_node.models.prb import snap as prb_snap
from jumper_sim_node.models.trajectory import Trajectory


def linear_trajectory(n=101, t_end=0.01, t_cross=0.0061234, gravity=0.0, release=0.0,
                      m_total=0.07):
    """a_com linear in t, crossing -gravity at t_cross; v_com and ke linear in t too."""
    t = np.linspace(release, release + t_end, n)
    a_com = 500.0 * (t_cross - t) - gravity
    v_com = 2.0 + 100.0 * (t - release)
    ke = 0.01 + 30.0 * (t - release)
    z = np.zeros(n)
    return Trajectory(model='synthetic', case='test', t=t, contact=np.ones(n, bool),
                      z_bottom=z, v_bottom=v_com, a_bottom=a_com, z_top=z, v_top=v_com,
                      a_top=a_com, z_com=z, v_com=v_com, a_com=a_com, ke_vertical=ke,
                      total_mass=m_total, corner_mass=m_total / 4.0, gravity=gravity,
                      eq15_factor=120.0 / 170.0, release_time=release)


@pytest.mark.parametrize('gravity', [0.0, 9.81])
def test_liftoff_interpolation_is_exact_for_a_linear_signal(gravity):
    traj = linear_trajectory(gravity=gravity, t_cross=0.0061234)
    t_lo = locate_liftoff(traj)
    assert t_lo == pytest.approx(0.0061234, rel=1e-12)
    r = jump_metrics(traj, g=9.81)
    assert r.liftoff_time_s == pytest.approx(0.0061234, rel=1e-12)
    assert r.transition_time_s == pytest.approx(0.0061234, rel=1e-12)
    ke = 0.01 + 30.0 * 0.0061234
    v = 2.0 + 100.0 * 0.0061234
    assert r.vertical_ke_j == pytest.approx(ke, rel=1e-12)
    assert r.jump_height_eq17_m == pytest.approx(ke / (0.07 * 9.81), rel=1e-12)
    assert r.jump_height_com_m == pytest.approx(v * v / (2 * 9.81), rel=1e-12)
    # peak force: the first sample (a_com largest), m (a + g) / 2
    assert r.peak_contact_force_n == pytest.approx(0.07 * 500.0 * 0.0061234 / 2.0, rel=1e-12)


def test_momentum_force_definition_and_eq15_sign():
    traj = linear_trajectory(gravity=9.81)
    f = contact_force_momentum(traj)
    np.testing.assert_allclose(f, 0.07 * (traj.a_com + 9.81) / 2.0, rtol=1e-15)
    traj = linear_trajectory(gravity=0.0)
    r = contact_force_eq15(traj)
    np.testing.assert_allclose(r, -(120 / 170) * (0.07 / 4) * (traj.a_bottom + traj.a_top))
    assert r[0] < 0.0   # negative at release


def test_g_of_eq17_is_separate_from_the_dynamics_gravity():
    traj = linear_trajectory(gravity=0.0)
    r1, r2 = jump_metrics(traj, g=9.81), jump_metrics(traj, g=1.62)
    assert r1.liftoff_time_s == r2.liftoff_time_s
    assert r1.jump_height_eq17_m * 9.81 == pytest.approx(r2.jump_height_eq17_m * 1.62)


def test_no_crossing_gives_none():
    traj = linear_trajectory(t_cross=1.0)
    assert locate_liftoff(traj) is None
    assert jump_metrics(traj) is None
    det = JumpDetector(total_mass=0.07, gravity=9.81)
    assert det.feed_many(traj.stream_rows()) is None and not det.done


def test_crossings_before_release_are_ignored():
    traj = linear_trajectory(release=0.002, t_cross=0.004)   # crossing at 4 ms is after 2 ms
    r = jump_metrics(traj)
    assert r.liftoff_time_s == pytest.approx(0.004, rel=1e-12)
    assert r.transition_time_s == pytest.approx(0.002, rel=1e-9)
    early = linear_trajectory(release=0.0, t_cross=0.001)
    shifted = Trajectory(**{**early.__dict__, 'release_time': 0.005})
    assert jump_metrics(shifted) is None


@pytest.fixture(scope='module')
def cycle_to_landing():
    """The PRB cycle of the default design up to its landing (its samples carry the
    event-located liftoff and touchdown)."""
    d = load_description()
    return d, run_full_cycle(d, stop_at_phase='LANDED')


def _detector_for(traj, g):
    return JumpDetector(total_mass=traj.total_mass, gravity=traj.gravity,
                        release_time=traj.release_time, buckled_time=traj.buckled_time,
                        g=g, model=traj.model, case=traj.case)


def test_online_detector_equals_snap_jump_and_the_engine(cycle_to_landing):
    """Rows one at a time (the live node) give snap_jump's result (analyze_bag) to the bit,
    and both give the engine's own event-located jump: the stream carries the liftoff's
    sample."""
    d, res = cycle_to_landing
    traj, g = res.trajectory(), d.environment.gravity
    det = _detector_for(traj, g)
    out = None
    for row in traj.stream_rows():
        got = det.feed(list(row))
        out = out or got
    assert isinstance(out, SnapJump)
    assert out == snap_jump(traj, g=g)
    assert det.feed(traj.stream_rows()[0]) is None     # done until reset
    det.reset()
    assert det.feed_many(traj.stream_rows()) == out
    j = res.jump
    assert out.liftoff_time_s == j['liftoff_time']
    assert out.vertical_ke_j == j['ke_vertical']
    assert out.jump_height_eq17_m == pytest.approx(j['eq17_height'], rel=1e-14)
    assert out.landing_time_s == j['touchdown_time']
    assert out.com_rise_m == pytest.approx(j['com_rise'], rel=1e-12)
    # a single flight: the paper's liftoff is the jump's, and the figures are plausible
    assert jump_metrics(traj, g=g).liftoff_time_s == out.liftoff_time_s
    assert out.precursor_flights == 0 and out.warning == ''


def test_without_the_buckling_time_no_landing_is_judged(cycle_to_landing):
    d, res = cycle_to_landing
    traj = res.trajectory()
    det = JumpDetector(total_mass=traj.total_mass, gravity=traj.gravity,
                       release_time=traj.release_time, g=d.environment.gravity,
                       model=traj.model, case=traj.case)
    assert det.feed_many(traj.stream_rows()) is None
    det.reset(buckled_time=traj.buckled_time)
    assert det.feed_many(traj.stream_rows()) == snap_jump(traj, g=d.environment.gravity)


def test_plausibility_flags_a_factor_two():
    assert plausibility(0.20, 0.19) == ''
    assert plausibility(0.20, 0.101) == ''
    assert 'factor 2' in plausibility(0.20, 0.099)
    assert 'factor 2' in plausibility(4.7e-7, 2.8e-8)
    assert plausibility(0.0, 0.0) != ''


def test_as_dict_keys():
    d = jump_metrics(linear_trajectory()).as_dict()
    for key in ('liftoff_time_s', 'transition_time_s', 'vertical_ke_j', 'jump_height_eq17_m',
                'jump_height_com_m', 'peak_contact_force_n', 'model', 'case'):
        assert key in d


# ---------------------------------------------------------------------------------------
# On the PRB snap (jumper_sim_node.models.prb.snap)
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope='module')
def desc():
    return load_description()


@pytest.mark.parametrize('case', ['without', 'with'])
def test_eq15_and_momentum_balance_cross_zero_together_for_the_prb(desc, case):
    res = prb_snap.simulate_snap(desc, case, gravity=0.0, sample_rate_hz=20000.0)
    traj = res.trajectory
    f = contact_force_momentum(traj)
    r = contact_force_eq15(traj)
    c = traj.contact
    # with g = 0 and all mass at the corners, R = -b/(b+2L2) * F exactly
    np.testing.assert_allclose(r[c], -traj.eq15_factor * f[c], rtol=1e-12, atol=1e-12)
    # the first flight sample carries +-1e-16 N of rounding: zero within the analysis' tolerance
    tol = ZERO_FORCE_TOL_N
    i = np.flatnonzero((f[:-1] > tol) & (f[1:] <= tol))[0] + 1
    j = np.flatnonzero((r[:-1] < -tol) & (r[1:] >= -tol))[0] + 1
    assert i == j


@pytest.mark.parametrize('case', ['without', 'with'])
def test_sampled_liftoff_converges_to_the_event_located_one(desc, case):
    ev = None
    errs = []
    for rate in (5000.0, 20000.0, 80000.0):
        res = prb_snap.simulate_snap(desc, case, gravity=desc.environment.gravity,
                                     sample_rate_hz=rate)
        r = jump_metrics(res.trajectory, g=desc.environment.gravity)
        ev = res.liftoff
        errs.append((abs(r.liftoff_time_s - ev.t) / ev.t,
                     abs(r.vertical_ke_j - ev.ke_vertical) / ev.ke_vertical))
    # linear interpolation: error falls at least ~ h^1.5 from 5 to 80 kHz
    assert errs[-1][0] < errs[0][0] / 50 and errs[-1][1] < errs[0][1] / 50
    assert errs[1][0] < 1e-3 and errs[1][1] < 1e-3       # 20 kHz: within 0.1 %


def test_the_paper_mode_snap_lands_for_snap_jump_only_when_its_flight_is_in(desc):
    """simulate_snap stops just after the liftoff: its trajectory has no landing, so the
    jump is not known yet (None); its paper liftoff is."""
    res = prb_snap.simulate_snap(desc, 'with', gravity=9.81, sample_rate_hz=20000.0)
    assert math.isnan(res.trajectory.buckled_time)
    assert snap_jump(res.trajectory) is None
    assert jump_metrics(res.trajectory) is not None
