"""The phases of the structure, by name: one home for every producer and reader.

The simulator publishes them on ``/jumper/phase`` and in ``/jumper/sim/sync``; the
sequencer waits for them; the analysis, the recorder's tools and the plots read them.

Typical cycle: ``S1`` (at rest, F1 cold) -> ``SNAPPING`` (from the first tape's unlock, or
the release: the leaves snap through, the feet pushing on the ground) -> ``AIRBORNE`` (in
the air after the tapes have buckled; back to SNAPPING when the feet come down before the
centre of mass turned over) -> ``LANDED`` (from the jump's landing, its later bouts
included, until it settles) -> ``S2`` (at rest in the second stable state) ->
``RESETTING`` (F2 heated: back over the hill) -> ``S1``. The jump's definition is
jumper_sim_node.cycle.flights'.
"""
from __future__ import annotations

S1 = 'S1'
SNAPPING = 'SNAPPING'
AIRBORNE = 'AIRBORNE'
LANDED = 'LANDED'
S2 = 'S2'
RESETTING = 'RESETTING'

#: every phase, in the order of a cycle
PHASES = (S1, SNAPPING, AIRBORNE, LANDED, S2, RESETTING)
#: the phases of a snap's dynamics, from the release until the structure settles in S2
SNAP_PHASES = (SNAPPING, AIRBORNE, LANDED)
#: the stable states at rest
REST_PHASES = (S1, S2)

__all__ = ['AIRBORNE', 'LANDED', 'PHASES', 'RESETTING', 'REST_PHASES', 'S1', 'S2',
           'SNAPPING', 'SNAP_PHASES']
