"""Upper-bound, perfect-transfer jump height (Santer Sec. 3.3, Eq. 3).

    s_en = (U_eps - U_act) / (M g)

* U_eps: the strain energy released from S1 to S2 (Fig. 1a's areas) over the whole structure
  = 2 halves x [leaf energy (``prb_kinematics.leaf_energy``, one leaf per half) released
  minus the energy taken up by the two tape ends of the half (``jumper_sim_node.laws.tape``)].
  S1 and S2 are the equilibria of Fig. 1a (``equilibria.equilibria`` without actuators).
* U_act: the work to extend the opposing cold F2 springs (``niti.cold_energy``, Eq. 2) over
  the transition; 0 for the "without reset actuation" case (F_cold = 0; their mass stays in
  M). F1 is not counted (Sec. 3.3: it is pushed aside during the snap).

The paper does not say how it counted U_act (which F2 springs, over which part of the
transition), and its figures do not tell. The options, all with an explicit number of F2
springs in the whole structure:

=============  ==========================================================================
``'snap'``     DEFAULT. F2 extension from the snap start (description ``snap.start_angle``)
               to S2: only the dynamic part of the transition is paid for from the strain
               energy; from S1 to the snap start the structure is moved quasi-statically by
               the hot F1, which also does the work on F2 there. 2 F2 springs (one per leaf).
``'transition'`` F2 extension over the whole of S1 -> S2, 2 F2 springs.
``'literal'``  S1 -> S2 with the paper's printed 2 F2 per half model (Eqs. 4, 13, 18),
               i.e. 4 springs.
=============  ==========================================================================

``f2_springs_total`` overrides the spring count of any option. The README compares them with
the paper's 0.319 m (Table 1).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from jumper_actuation.laws import niti
from jumper_analysis.design.equilibria import equilibria
from jumper_description.design.description import Description
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics, leaf_energy

PAPER_S_EN = {'without': 0.556, 'with': 0.319}     # m, Table 1 "Perfect transfer"
PAPER_KE = {'without': 0.382, 'with': 0.219}       # J
COUNTINGS = ('snap', 'transition', 'literal')


@dataclass(frozen=True)
class EnergyBound:
    case: str
    counting: str
    theta_s1: float         # rad
    theta_s2: float         # rad
    theta_from: float       # rad, start of the counted F2 extension
    u_eps: float            # J, whole structure
    u_act: float            # J, whole structure
    f2_springs_total: float
    x2_from: float          # m
    x2_to: float            # m
    mass: float             # kg
    g: float                # m/s^2

    @property
    def energy(self) -> float:
        """U_eps - U_act, J (Table 1 "Vert. KE" of the perfect-transfer row)."""
        return self.u_eps - self.u_act

    @property
    def height(self) -> float:
        """s_en of Eq. 3, m."""
        return self.energy / (self.mass * self.g)

    def as_dict(self) -> dict:
        out = asdict(self)
        out.update(energy_j=self.energy, s_en_m=self.height)
        return out


def strain_energy_released(desc: Description, theta_s1: float, theta_s2: float) -> float:
    """U_eps over the whole structure (2 halves), J."""
    g = Geometry.from_description(desc)
    law = desc.tape_law
    leaf = leaf_energy(g, theta_s1) - leaf_energy(g, theta_s2)
    tape = 2.0 * (tape_spring(law).energy(theta_s2) - tape_spring(law).energy(theta_s1))
    return 2.0 * float(leaf - tape)


def energy_bound(desc: Description, case: str = 'without', *, counting: str = 'snap',
                 f2_springs_total: float | None = None, g: float | None = None
                 ) -> EnergyBound:
    """Eq. 3 for ``case`` 'without' (F_cold = 0) or 'with' (cold F2 springs opposing)."""
    if case not in ('with', 'without'):
        raise ValueError(f"case must be 'with' or 'without', got {case!r}")
    if counting not in COUNTINGS:
        raise ValueError(f'counting must be one of {", ".join(COUNTINGS)}, got {counting!r}')
    eq = equilibria(desc)
    s1, s2 = eq.s1.theta, eq.s2.theta
    if f2_springs_total is None:
        f2_springs_total = (4.0 if counting == 'literal'
                            else 2.0 * desc.actuation.f2_springs_per_half)
    theta_from = desc.snap.start_angle if counting == 'snap' else s1
    geo = Geometry.from_description(desc)
    x_from = float(kinematics(geo, theta_from).x2)
    x_to = float(kinematics(geo, s2).x2)
    u_act = 0.0
    if case == 'with':
        spring = desc.actuation.niti
        u_act = f2_springs_total * float(niti.cold_energy(spring, x_to)
                                         - niti.cold_energy(spring, x_from))
    return EnergyBound(case=case, counting=counting, theta_s1=s1, theta_s2=s2,
                       theta_from=theta_from, u_eps=strain_energy_released(desc, s1, s2),
                       u_act=u_act, f2_springs_total=float(f2_springs_total),
                       x2_from=x_from, x2_to=x_to, mass=desc.masses.total,
                       g=desc.environment.gravity if g is None else g)


def counting_table(desc: Description) -> list[dict]:
    """Every counting option for the 'with' case beside the paper's 0.319 m."""
    rows = []
    for counting in COUNTINGS:
        b = energy_bound(desc, 'with', counting=counting)
        rows.append({'counting': counting, 'f2_springs_total': b.f2_springs_total,
                     'from_deg': math.degrees(b.theta_from), 'u_act_j': b.u_act,
                     'energy_j': b.energy, 's_en_m': b.height,
                     'rel_diff': b.height / PAPER_S_EN['with'] - 1.0})
    return rows


__all__ = [
    'COUNTINGS',
    'PAPER_KE',
    'PAPER_S_EN',
    'EnergyBound',
    'counting_table',
    'energy_bound',
    'strain_energy_released',
]
