"""Event location on an accepted step of the cycle engine: which event functions of the
model (StructureModel.event_values) changed sign across the step, and when, by bisection
on the step's dense output. The crossing rules: tape breakpoints (('kink', i)) and the
actuators' slack points (``breakpoints``) in either direction; 'touchdown' from >= 0 to
< 0; 'turnaround' from > 0 to <= 0; every other event from > 0 to < 0."""
from __future__ import annotations


def crossed(name, a: float, b: float, breakpoints=()) -> bool:
    """The event function ``name`` went from a to b across the event."""
    if isinstance(name, tuple) or name in breakpoints:     # either direction
        return a != 0.0 and b != 0.0 and (a > 0.0) != (b > 0.0)
    if name == 'touchdown':
        return a >= 0.0 and b < 0.0
    return a > 0.0 and b <= 0.0 if name == 'turnaround' else a > 0.0 and b < 0.0


def locate(step, name, ga: float, values) -> float:
    """Bisection on the dense output ``step(t)``: the earliest time after the crossing of
    ``name`` (``values(y)`` -> the event functions at state y; ``ga`` its value at the
    step's start)."""
    lo, hi = step.t_old, step.t
    sa = ga > 0.0
    for _ in range(200):
        if hi - lo <= 1e-14 * max(1.0, abs(hi)):
            break
        mid = 0.5 * (lo + hi)
        g = values(step(mid))[name]
        if name == 'touchdown':
            before = g >= 0.0
        elif name == 'turnaround':
            before = g > 0.0
        else:
            before = (g > 0.0) == sa and g != 0.0
        if before:
            lo = mid
        else:
            hi = mid
    return hi


def first_event(step, g_prev: dict, g_new: dict, values, breakpoints=()):
    """(name, time, rising) of the earliest event crossed in step, or None."""
    hit = None
    for name, gb in g_new.items():
        ga = g_prev.get(name)
        if ga is not None and crossed(name, ga, gb, breakpoints):
            te = locate(step, name, ga, values)
            if hit is None or te < hit[1]:
                hit = (name, te, ga < 0.0)
    return hit
