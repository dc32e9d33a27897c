"""desc.losses in the beam model: the parasitic masses and the springs' end masses as point
masses (beam.structure's loss masses), the fold damping as viscous moments on the corner rotations,
the feet's Coulomb friction (beam.parts.Friction: regularised, its normal force the ground
force at the start of each step).
Closed form through the pseudo-rigid model: a leaf held circular is the PRB model, so with
the same added masses the lowest mode of the linearised cold S2 equilibrium must have the
PRB's frequency sqrt(K / A), A the generalised mass with the added masses
(prb.kinematics.Geometry.from_description)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from jumper_description import load_description
from jumper_sim_node.cycle.engine import CycleEngine
from jumper_sim_node.models.beam.model import BeamModel
from jumper_sim_node.models.beam.snap import simulate_beam_snap
from jumper_sim_node.models.beam.structure import build_structure
from jumper_sim_node.models.prb.dynamics import PrbParameters
from jumper_sim_node.models.prb.equilibria import equilibrium_angle
from jumper_sim_node.models.prb.model import mode_stiffness_and_mass
from jumper_sim_node.models.prb.snap import simulate_snap

BASE = load_description()


def _prb_omega(desc) -> float:
    p = PrbParameters.from_description(desc)
    k, a = mode_stiffness_and_mass(p, equilibrium_angle(p, 's2'))
    return math.sqrt(k / a)


@pytest.mark.parametrize('losses', [
    {},
    {'losses.parasitic_mass_top_corners_g': 10.0},
    {'losses.parasitic_mass_bottom_tape_midspan_g': 20.0},
    {'losses.actuator_spring_mass_g': 4.0, 'losses.actuator_spring_end_fraction': 0.3},
])
def test_added_masses_shift_the_mode_as_the_prb_one(losses):
    desc = load_description(overrides=losses)
    beam = BeamModel(desc, 'with', circular=True)
    omega = beam.statics.lowest_mode(beam.equilibrium('s2'))[0]
    assert omega == pytest.approx(_prb_omega(desc), rel=1e-4)
    if losses:                                      # and the mass matters (not a no-op)
        assert abs(omega / _prb_omega(BASE) - 1.0) > 1e-3
    st = build_structure(desc, 'with', circular=True)
    assert st.total_mass == pytest.approx(BASE.masses.total + desc.losses.parasitic_total,
                                          rel=1e-12)


def test_fold_damping_gives_the_prb_damping_ratio():
    """Closed form through the PRB: a viscous moment c at each of the two folds of a half
    damps the circular leaf's S2 mode with zeta = phi^T C phi / (2 omega phi^T M phi), the
    PRB's 2 c / (2 sqrt(K A)) (prb.dynamics: 2 folds per half on theta)."""
    desc = load_description(overrides={'losses.fold_damping_Nmm_s_per_rad': 2.0})
    beam = BeamModel(desc, 'with', circular=True)
    omega, phi, M = beam.statics.lowest_mode(beam.equilibrium('s2'))
    c = beam.st.fold_damping
    zeta = float(phi @ (c * phi)) / (2.0 * omega * float(phi @ M @ phi))
    p = PrbParameters.from_description(desc)
    k, a = mode_stiffness_and_mass(p, equilibrium_angle(p, 's2'))
    assert p.damping == pytest.approx(2 * 2.0e-3)
    assert zeta == pytest.approx(p.damping / (2.0 * math.sqrt(k * a)), rel=1e-4)


def test_fold_damping_takes_energy_from_the_beam_snap():
    damped = load_description(overrides={'losses.fold_damping_Nmm_s_per_rad': 2.0})
    ke = [float(np.interp(r.liftoff_time, r.trajectory.t, r.trajectory.ke_vertical))
          for r in (simulate_beam_snap(BASE, 'without'), simulate_beam_snap(damped, 'without'))]
    assert ke[1] < 0.95 * ke[0]


def _ke(result):
    return float(np.interp(result.liftoff_time, result.trajectory.t,
                           result.trajectory.ke_vertical))


def test_friction_takes_from_the_snap_what_it_takes_from_the_prb_snap():
    """Closed form through the PRB (whose friction is tested against a sliding block): the
    circular beam's liftoff KE with mu = 0.3, relative to mu = 0, is the PRB's ratio to
    1 % (measured 0.9125 against 0.9182: the beam's normal force lags by a step)."""
    rough = load_description(overrides={'losses.foot_friction_coefficient': 0.3})
    beam = _ke(simulate_beam_snap(rough, 'without', circular=True)) / \
        _ke(simulate_beam_snap(BASE, 'without', circular=True))
    prb = simulate_snap(rough, 'without').liftoff.ke_vertical / \
        simulate_snap(BASE, 'without').liftoff.ke_vertical
    assert beam < 0.95 and beam == pytest.approx(prb, rel=1e-2)


def test_friction_work_is_booked_and_the_ledger_closes():
    """Paper-mode snap and flight on the cycle engine: the feet's friction books its own
    ledger line, and what the lagged normal force misses (HHT's 'numerical' line) is small
    beside it (measured 0.0134 J of friction, 0.0006 J numerical)."""
    rough = load_description(overrides={'losses.foot_friction_coefficient': 0.3})
    eng = CycleEngine(BeamModel(rough, 'with', circular=True), rough, start='paper')
    eng.release()
    eng.advance(0.05, 0.0, 0.0)
    led = eng.ledger
    assert eng.phase == 'AIRBORNE' and led['friction_dissipated'] > 5e-3
    assert abs(led['numerical_dissipated']) < 0.1 * led['friction_dissipated']
    assert led['relative_residual'] < 1e-9
