"""The full actuation cycle of the pseudo-rigid-body (PRB) model.

:class:`PrbCycle` is the model-neutral :class:`jumper_sim_node.cycle.engine.CycleEngine`
running :class:`jumper_sim_node.models.prb.model.PrbModel` (phases, events, ledger: see
cycle_engine; equations, damping and impact law: see prb_model). The whole cycle under the
sequencer's schedule: :func:`jumper_sim_node.cycle.runner.run_full_cycle`.
"""
from __future__ import annotations

from jumper_description.design.description import Description
from jumper_sim_node.cycle.engine import RTOL, CycleEngine
from jumper_sim_node.models.prb.model import PrbModel

__all__ = ['PrbCycle']


class PrbCycle(CycleEngine):
    """The cycle engine on the PRB model of ``desc`` (``case`` 'with' | 'without')."""

    def __init__(self, desc: Description, *, start: str = 's1', case: str = 'with',
                 sample_rate_hz: float = 20000.0, quasistatic_rate_hz: float = 200.0,
                 rtol: float = RTOL):
        """``rtol``: DOP853 relative tolerance. In 1 ms calls the call, not the tolerance,
        bounds most steps (1.20 steps/ms at 1e-10, 1.07 at 1e-8 over snap, flight and 1 s of
        landing), so the default costs little."""
        if case not in ('with', 'without'):
            raise ValueError(f"case must be 'with' or 'without', got {case!r}")
        super().__init__(PrbModel(desc, case), desc, start=start,
                         sample_rate_hz=sample_rate_hz,
                         quasistatic_rate_hz=quasistatic_rate_hz, rtol=rtol)
