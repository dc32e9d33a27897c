"""The time series a bag holds for the plots and the animation, read from a
:class:`jumper_analysis.bags.read.Bag` (opened with the topics they need): the simulator's
named scalars of /jumper/samples, the heaters' fractions, the recorded phases and the
beam's marker outlines. The drawing itself (``jumper_analysis.plots``) takes these series
and never reads a bag."""
from __future__ import annotations

import numpy as np

from jumper_actuation.protocol.sync import DRIVERS
from jumper_analysis.bags.read import SAMPLES_TOPIC, Bag

PHASE_TOPIC = '/jumper/phase'
MARKERS_TOPIC = '/jumper/markers'    # the beam's own outlines for the animation


def sample_series(bag: Bag, names, field: str = 'position') -> dict:
    """name -> (times s, values) of quantities of /jumper/samples (the simulator's named
    scalars at their sample stamps; ``field`` 'velocity': their rates), for the ``names``
    the bag has; {} without the topic."""
    msgs = bag.decoded(SAMPLES_TOPIC)
    if not msgs:
        return {}
    have = list(msgs[0][1].name)
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in msgs])
    return {n: (t, np.array([getattr(m, field)[have.index(n)] for _, m in msgs],
                            dtype=float))
            for n in names if n in have}


def fractions_of(bag, drivers=DRIVERS) -> dict:
    """driver -> (times s, fractions): the simulator's own fractions (xi_f1, xi_f2 of
    /jumper/samples at their sample stamps) where the bag has them, else the drivers'
    /jumper/<driver>/fraction (stamped by the recorder with its latest /clock: up to a
    tick late, and 10 Hz of sim time)."""
    sim_xi = sample_series(bag, ('xi_f1', 'xi_f2'))
    if len(sim_xi) == 2:
        return {'f1': sim_xi['xi_f1'], 'f2_left': sim_xi['xi_f2'],
                'f2_right': sim_xi['xi_f2']}
    out = {}
    for d in drivers:
        msgs = bag.decoded(f'/jumper/{d}/fraction')
        if msgs:
            out[d] = (np.array([t for t, _ in msgs]) * 1e-9,
                      np.array([float(m.data) for _, m in msgs]))
    return out


def outlines_of(bag, topic=MARKERS_TOPIC) -> list:
    """[(t s, [(part, (n, 2) points)])] of the recorded marker frames, by their sim-time
    stamps: each LINE_LIST part as one polyline with NaN rows between its segments (the
    ground and the centre of mass are drawn by the Drawer)."""
    out = []
    for _t, msg in bag.decoded(topic):
        parts = []
        for m in msg.markers:
            if m.ns in ('ground', 'com') or not m.points:
                continue
            seg = np.array([(p.y, p.z) for p in m.points], dtype=float).reshape(-1, 2, 2)
            gap = np.full((len(seg), 1, 2), np.nan)
            parts.append((m.ns, np.concatenate([seg, gap], axis=1).reshape(-1, 2)))
        if parts:
            st = msg.markers[0].header.stamp
            out.append((st.sec + 1e-9 * st.nanosec, parts))
    out.sort(key=lambda x: x[0])
    return out


def phases_of(bag, topic=PHASE_TOPIC) -> list:
    """[(t s, phase)] of /jumper/phase as recorded (stamped with the recorder's clock)."""
    return [(t * 1e-9, str(m.data)) for t, m in bag.decoded(topic)]
