"""The front of an ``optimize`` run and what is read off it (no rclpy): the non-dominated
feasible designs of the whole archive, a spread subset of them written out, the
hypervolume, where the base (paper's) design stands, which bounds and constraints bind,
and for a run without a feasible design the least-violating designs and the binding
constraint.

Objectives are handled as pymoo minimises them (``Objective.minimised``); every figure
given back is in the user's units and sense.
"""
from __future__ import annotations

import numpy as np

from jumper_analysis.design.optimize_search import BUILT_IN_VIOLATION, violations

#: a bound or a constraint binds a design within this share of its range (bound) or of its
#: value's scale (constraint)
BINDING_SHARE = 0.01


def minimised(rows: dict, objectives) -> np.ndarray:
    """(N, n_obj) objective matrix to minimise."""
    return np.column_stack([o.minimised(rows[o.column]) for o in objectives])


def non_dominated(f: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``f`` (minimised; duplicates kept once), in
    the order of the first objective (best first)."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    if f.shape[0] == 0:
        return np.zeros(0, dtype=int)
    if f.shape[1] == 1:
        return np.array([int(np.argmin(f[:, 0]))])
    _, first = np.unique(f, axis=0, return_index=True)
    first = np.sort(first)
    nd = first[NonDominatedSorting().do(f[first], only_non_dominated_front=True)]
    return nd[np.lexsort(f[nd].T[::-1])]


def spread(f: np.ndarray, k: int, keep=()) -> np.ndarray:
    """``k`` rows of ``f`` spread over it: each objective's best first, then the farthest
    point from those chosen (objectives scaled to [0, 1]), ``keep`` always in. Sorted."""
    n = f.shape[0]
    if n <= k:
        return np.arange(n)
    span = np.ptp(f, axis=0)
    z = (f - f.min(axis=0)) / np.where(span > 0, span, 1.0)
    chosen = list(dict.fromkeys([int(i) for i in keep] + [int(np.argmin(f[:, j]))
                                                         for j in range(f.shape[1])]))
    dist = np.min(np.linalg.norm(z[:, None, :] - z[None, chosen, :], axis=2), axis=1)
    while len(chosen) < k:
        i = int(np.argmax(dist))
        chosen.append(i)
        dist = np.minimum(dist, np.linalg.norm(z - z[i], axis=1))
    return np.sort(np.array(chosen[:max(k, len(keep))]))


def reference_point(f_feasible: np.ndarray) -> np.ndarray:
    """The hypervolume's reference point: each objective's worst feasible value (the
    nadir of every feasible design evaluated), minimised."""
    return np.max(f_feasible, axis=0)


def hypervolume(f_front: np.ndarray, ref: np.ndarray) -> float:
    """The objective-space measure dominated by ``f_front`` and bounded by ``ref``
    (minimised; pymoo's HV; for one objective the distance from the best to ref)."""
    from pymoo.indicators.hv import HV
    if f_front.shape[0] == 0:
        return 0.0
    if f_front.shape[1] == 1:
        return float(max(ref[0] - np.min(f_front[:, 0]), 0.0))
    return float(HV(ref_point=np.asarray(ref, dtype=float))(f_front))


def versus_base(f_front: np.ndarray, f_base: np.ndarray) -> dict | None:
    """The front design best in the first objective among those at least as good as the
    base design in every other objective: {'index' (into f_front), 'gain' (its first
    objective over the base's, user sense, relative)}; None if no front design is."""
    if f_front.shape[0] == 0 or not np.all(np.isfinite(f_base)):
        return None
    ok = np.all(f_front[:, 1:] <= f_base[1:], axis=1)
    if not ok.any():
        return None
    i = int(np.flatnonzero(ok)[np.argmin(f_front[ok, 0])])
    base = -f_base[0]                       # the user's sense, up to sign
    gain = (f_base[0] - f_front[i, 0]) / abs(base) if base != 0 else float('nan')
    return {'index': i, 'gain': float(gain)}


def binding(rows: dict, variables, constraints) -> dict:
    """The share of ``rows`` (the front) at each variable's bounds and on each constraint
    (within BINDING_SHARE of the range, or of the constraint's scale), and their number."""
    n = len(rows['reason'])
    out = {'front_designs': n, 'variables': {}, 'constraints': {}}
    for v in variables:
        x = np.asarray(rows[v.name], dtype=float)
        tol = BINDING_SHARE * (v.hi - v.lo)
        out['variables'][v.name] = {'at_lo': float(np.sum(x <= v.lo + tol)) / max(n, 1),
                                    'at_hi': float(np.sum(x >= v.hi - tol)) / max(n, 1)}
    for c in constraints:
        x = np.asarray(rows[c.column], dtype=float)
        out['constraints'][c.text] = float(
            np.sum(np.abs(x - c.value) <= BINDING_SHARE * c.scale)) / max(n, 1)
    return out


def binding_words(b: dict, variables, share: float = 0.25) -> list:
    """Lines naming what binds: the bounds held by at least ``share`` of the front, the
    constraints active on at least one front design."""
    lines = []
    n = b['front_designs']
    by_name = {v.name: v for v in variables}
    for name, at in b['variables'].items():
        for side in ('at_lo', 'at_hi'):
            if at[side] >= share:
                v = by_name[name]
                bound = v.lo if side == 'at_lo' else v.hi
                lines.append(f'{name} at its {"lower" if side == "at_lo" else "upper"} '
                             f'bound {bound:g} in {100 * at[side]:.0f} % of the front')
    for text, active in b['constraints'].items():
        k = round(active * n)
        if k:
            lines.append(f'{text} active in {k} of the {n} front designs '
                         f'({100 * active:.1f} %)')
    return lines


def least_violating(archive, constraints, k: int) -> tuple:
    """(indices of the ``k`` least-violating designs, the binding constraint's text, a
    line saying why) for a run without a feasible design. The binding constraint is the
    one most of them violate (ties: the largest total violation); the built-in one (the
    batch cannot run the design) is named by its most common reason."""
    order = np.argsort(archive.violation, kind='stable')
    _, first = np.unique(archive.violation[order], return_index=True)
    idx = order[np.sort(first)][:k] if order.size else order
    rows = archive.take(idx)
    _, each = violations(rows, constraints)
    failed = rows['reason'] != ''
    counts = {text: (int(np.sum(np.nan_to_num(v) > 0)), float(np.nansum(v)))
              for text, v in each.items()}
    if failed.any():
        reasons, n = np.unique(rows['reason'][failed], return_counts=True)
        text = f'built in: {reasons[int(np.argmax(n))]}'
        counts[text] = (int(failed.sum()), float(failed.sum() * BUILT_IN_VIOLATION))
    name = max(counts, key=lambda t: counts[t]) if counts else 'none'
    count = counts.get(name, (0, 0.0))[0]
    why = f'violated by {count} of the {idx.size} least-violating designs'
    if not name.startswith('built in') and name in each:
        c = next(c for c in constraints if c.text == name)
        best = rows[c.column][np.nanargmin(each[name])] if np.isfinite(each[name]).any() \
            else float('nan')
        why += f'; the closest has {c.column} = {best:.6g}'
    return idx, name, why


__all__ = ['BINDING_SHARE', 'binding', 'binding_words', 'hypervolume', 'least_violating',
           'minimised', 'non_dominated', 'reference_point', 'spread', 'versus_base']
