"""Which designs of a batch can be run, and why not: one validation for the PRB batch
(``sweep.evaluate``, hence ``sweep --model prb`` and ``optimize``) and the beam sweep
(``sweep --model beam``, ``optimize --confirm``), vectorised over designs, no rclpy.

A design is the base description with some sweep keys replaced (``values``: {short name:
(N,) array in YAML units}; ``keys``: sweep.KEYS). :func:`reasons` gives each design the
first reason it cannot be run, '' where it can, in this order:

1. the key's domain (the description's schema: ``key: must be >= 1``), for values that did
   not come through ``sweep --vary``'s own check (optimize's populations, a caller's
   arrays);
2. the description's checks between keys (jumper_description.design.rules: ``key: rule``,
   the words ``describe`` prints for that design);
3. Fig. 1a's equilibria of the bare structure ('no S1 ...', 'no S2 ...');
4. the cycle engine's test, S1 and S2 with the case's cold actuators and the description's
   gravity ('not bistable with the cold actuators ...'), for the case and any other in
   ``bistable_in``.

The beam sweep runs only the designs with an empty reason: a design one model refuses, the
other refuses too, with the same reason.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumper_description.design.description import Description
from jumper_description.design.rules import broken
from jumper_description.design.tree import bound_text, field_of, out_of_domain
from jumper_sim_node.laws.tape import tape_spring
from jumper_sim_node.models.prb import equilibria as prb_equilibria
from jumper_sim_node.models.prb.dynamics import PrbParameters
from jumper_sim_node.models.prb.equilibria import equilibria_batch
from jumper_sim_node.models.prb.kinematics import Geometry

#: designs per slice of the cold-bistability test (its arrays are designs x GRID_POINTS)
BISTABLE_SLICE = 1000


@dataclass(frozen=True)
class Designs:
    """The designs of a batch in SI (a Geometry with (N,) fields, start angles, F2 counts),
    their Fig. 1a equilibria (NaN where none) and the reason each cannot be run ('')."""

    geometry: Geometry
    start: np.ndarray
    f2: np.ndarray
    theta_s1: np.ndarray
    theta_s2: np.ndarray
    reason: np.ndarray

    @property
    def n(self) -> int:
        return int(self.reason.size)


def design_arrays(desc: Description, values: dict, keys: dict, n: int):
    """(Geometry with (n,) fields, start angles, F2 counts) of the base description with
    the sweep keys in ``values`` replaced."""
    base = Geometry.from_description(desc)
    fields = {f: np.full(n, float(getattr(base, f))) for f in base.__dataclass_fields__}
    start = np.full(n, float(desc.snap.start_angle))
    f2 = np.full(n, float(desc.actuation.f2_springs_per_half))
    for name, vals in values.items():
        target, factor = keys[name][1], keys[name][2]
        if target == 'start':
            start = vals * factor
        elif target == 'f2':
            f2 = vals * factor
        else:
            fields[target] = vals * factor
    return Geometry(**fields), start, f2


def domain_reasons(values: dict, keys: dict, n: int) -> np.ndarray:
    """'key: must be ...' where a value lies outside its key's domain (or is no integer for
    an integer key, or not finite), '' elsewhere."""
    reason = np.full(n, '', dtype=object)
    for name, vals in values.items():
        key = keys[name][0]
        spec = field_of(key)
        x = np.asarray(vals, dtype=float)
        below, above = out_of_domain(spec, x)
        low, high = bound_text(spec)
        for mask, text in ((~np.isfinite(x), 'must be finite'), (below, low), (above, high),
                           ((x != np.round(x)) if spec.kind == 'int' else None,
                            'must be an integer')):
            if mask is not None:
                reason[(reason == '') & mask] = f'{key}: {text}'
    return reason


def _take(geo: Geometry, idx) -> Geometry:
    return Geometry(**{f: getattr(geo, f)[idx] for f in geo.__dataclass_fields__})


def cold_bistable_batch(desc: Description, geo: Geometry, f2, case: str, reason,
                        label: str = '') -> None:
    """Mark (in place in ``reason``) the designs that are not bistable with their cold
    actuators attached: the cycle engine's test, which the twin and the live graph start
    from (``prb_equilibria.equilibrium_angle``: a stable root of the generalised force at
    rest, Q falling through zero between neighbours of its grid of GRID_POINTS angles, on
    the tape's rising branch for S1 and past the foot of its drop for S2; the case's cold
    actuators and the description's gravity). The same predicate on the same grid, in
    stages that cannot change its answer: a fall-through between two points of a subset of
    the grid implies one between neighbours of the grid, so only designs without one at
    the branch's ends, then on every 21st point, are evaluated on the whole grid; in
    slices of BISTABLE_SLICE designs, so that its memory does not grow with the batch.
    ``label`` is added to the reason (the case, where it is not the sweep's)."""
    law = desc.tape_law
    branches = (('S1', "the tape's rising branch", law.lock_rotation - 0.35,
                 law.lock_rotation),
                ('S2', 'the post-buckled branch', tape_spring(law).buckled_rotation,
                 min(float(law.rotation[-1]), 1.4)))
    todo = np.flatnonzero(reason == '')
    for name, where, lo, hi in branches:
        grid = np.linspace(lo, hi, prb_equilibria.GRID_POINTS)
        found = np.zeros(todo.size, dtype=bool)
        for sub in (grid[[0, -1]], grid[::21], grid):
            for j0 in range(0, todo.size, BISTABLE_SLICE):
                part = np.arange(j0, min(j0 + BISTABLE_SLICE, todo.size))
                part = part[~found[part]]
                if not part.size:
                    continue
                rest = todo[part]
                p = PrbParameters(geometry=_take(geo, rest[:, None]), tape_law=law,
                                  niti=desc.actuation.niti, f2_count=f2[rest, None],
                                  f1_share=desc.actuation.f1_share_per_half,
                                  gravity=desc.environment.gravity,
                                  unilateral=(case == 'without'))
                with np.errstate(all='ignore'):
                    q = prb_equilibria.generalized_force_at_rest(
                        p, np.broadcast_to(sub, (rest.size, sub.size)))
                found[part] = np.any((q[:, :-1] > 0.0) & (q[:, 1:] <= 0.0), axis=1)
        reason[todo[~found]] = (f'not bistable with the cold actuators{label}: no cold '
                                f'{name} equilibrium on {where}')
        todo = todo[found]


def reasons(desc: Description, values: dict, keys: dict, case: str,
            bistable_in=()) -> Designs:
    """The designs of ``values`` and the first reason each cannot be run (module doc)."""
    values = {name: np.asarray(v, dtype=float).ravel() for name, v in values.items()}
    n = next(iter(values.values())).size if values else 1
    reason = domain_reasons(values, keys, n)
    yaml_values = dict(desc.raw) | {keys[name][0]: vals for name, vals in values.items()}
    rules = broken(yaml_values, n, varied={keys[name][0] for name in values})
    reason = np.where(reason == '', rules, reason)
    geo, start, f2 = design_arrays(desc, values, keys, n)
    ok = reason == ''
    s1, s2, eq_reason = equilibria_batch(_take(geo, ok), desc.tape_law)
    theta_s1, theta_s2 = np.full(n, np.nan), np.full(n, np.nan)
    theta_s1[ok], theta_s2[ok] = s1, s2
    reason[ok] = eq_reason
    cold_bistable_batch(desc, geo, f2, case, reason)
    for other in bistable_in:
        if other != case:
            cold_bistable_batch(desc, geo, f2, other, reason, f" (the '{other}' case)")
    return Designs(geo, start, f2, theta_s1, theta_s2, reason)


def reason_of(desc: Description, case: str, bistable_in=()) -> str:
    """The reason the one design ``desc`` cannot be run ('' if it can): :func:`reasons`
    of a batch of one."""
    return str(reasons(desc, {}, {}, case, bistable_in).reason[0])


__all__ = ['BISTABLE_SLICE', 'Designs', 'cold_bistable_batch', 'design_arrays',
           'domain_reasons', 'reason_of', 'reasons']
