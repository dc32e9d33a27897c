"""The energy ledger of the cycle engine (whole structure, J; no rclpy).

Closed up to integration error: strain + actuator elastic + kinetic + gravity = initial +
actuator_work + f1_slack_exchange - dissipated - quasistatic_relaxation - impact_loss,
where dissipated sums the model's losses (StructureModel.dissipation: damping, friction
and any model-specific key), each also booked as its own line ``<loss>_dissipated``.
actuator_work is the non-conservative work of changing fractions: at each change of
(xi1, xi2) at fixed configuration, V(new) - V(old) (exact for fractions that are piecewise
constant in time, as the engine holds them). f1_slack_exchange books the F1 elastic energy
that leaves with the actuator when it goes slack and comes back when it is taut;
quasistatic_relaxation the potential energy a projection on the equilibrium releases;
impact_loss the kinetic energy the touchdowns take."""
from __future__ import annotations

from jumper_sim_node.models.structure import ENERGY_PARTS, LOSS_PARTS, Mode, StructureModel

#: The engine's own lines, booked with :meth:`EnergyLedger.book`.
WORKS = ('actuator_work', 'f1_slack_exchange', 'quasistatic_relaxation', 'impact_loss')


class EnergyLedger:
    """The books of one run of ``model`` from the initial mechanical energy ``initial``;
    ``scale`` (J, the strain energy at S1) makes the residual relative."""

    def __init__(self, model: StructureModel, initial: float, scale: float):
        self.model = model
        self.initial = initial
        self.scale = scale
        self.work = dict.fromkeys(WORKS, 0.0)

    def book(self, key: str, amount: float) -> None:
        """Add ``amount`` (J) to the engine's line ``key`` (one of WORKS)."""
        self.work[key] += amount

    def report(self, y, mode: Mode) -> dict:
        """Energies of the whole structure at y (J), every line and the closure residual."""
        out = dict(self.model.energies(y, mode))
        out['mechanical'] = sum(out[k] for k in ENERGY_PARTS)
        lost = dict(self.model.dissipation(y))
        for key in LOSS_PARTS:
            lost.setdefault(key, 0.0)
        for key, work in lost.items():        # one line per loss, the model's keys included
            out[f'{key}_dissipated'] = float(work)
        out['dissipated'] = float(sum(lost.values()))
        out['initial_mechanical'] = self.initial
        out.update(self.work)
        w = self.work
        res = (out['mechanical'] - self.initial - w['actuator_work'] - w['f1_slack_exchange']
               + out['dissipated'] + w['quasistatic_relaxation'] + w['impact_loss'])
        out['residual'] = res
        out['scale'] = self.scale
        out['relative_residual'] = abs(res) / self.scale
        return out


def mechanical_energy(model: StructureModel, y, mode: Mode) -> float:
    """strain + actuator elastic + kinetic + gravity of y at mode's fractions (J)."""
    e = model.energies(y, mode)
    return sum(e[k] for k in ENERGY_PARTS)
