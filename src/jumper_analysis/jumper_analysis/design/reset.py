"""Quasistatic reset S2 -> S1 (Santer Sec. 5, Eq. 18, Fig. 8), consistent half-model form.

At rest (theta_dot = 0, accelerations 0) the theta equation of prb_dynamics is Q = 0 with

    Q = 2 M_ls - 2 M_tape(theta) - n2 F2 x2' - s1 F1_cold(x1) x1' - m g (x_b' + x_t')

(``prb_dynamics.generalized_force``; n2 = F2 springs per half, s1 = F1 share per half; the
paper's Eq. 18 has g = 0, the default here). Q is the generalised force in the direction of
increasing theta, and the reset drives theta DOWN from S2 to S1, so it needs Q <= 0: each
F2 spring must pull with at least

    F2_req(theta) = Q0(theta) / (n2 x2'(theta))
                  = -(s1 F1_cold x1' + 2 (M_tape - M_ls)) / (n2 x2')      (g = 0)

where Q0 is Q without F2 (computed by generalized_force itself, so the sign convention is the
dynamics'). x2' > 0 on the path, x1' < 0: the cold F1 (Eq. 2) resists the reset. Available:
the hot force of one F2 spring, F_hot(x2) (Eq. 1, ``niti.hot_force``). margin = available -
required; the reset is possible when the minimum margin over [S1, S2] is positive.

``reading='consistent'`` (default): n2 and s1 from the description (1 and 0.5).
``reading='literal'``: the paper's printed Eq. 18, 2 F2 and the whole F1 (n2 = 2, s1 = 1).

:func:`reset_margin_batch` is the same computation vectorised over designs (a Geometry with
array fields), used by the sweep.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from jumper_actuation.laws import niti
from jumper_description.design.description import Description, NitiSpring, TapeLaw
from jumper_sim_node.models.prb import dynamics as prb_dynamics
from jumper_sim_node.models.prb.kinematics import Geometry, kinematics

READINGS = ('consistent', 'literal')


def _counts(desc: Description, reading: str):
    if reading == 'consistent':
        return float(desc.actuation.f2_springs_per_half), float(desc.actuation.f1_share_per_half)
    if reading == 'literal':
        return 2.0, 1.0
    raise ValueError(f'reading must be one of {", ".join(READINGS)}, got {reading!r}')


def _required(geometry: Geometry, tape_law: TapeLaw, spring: NitiSpring, n2, s1, theta,
              gravity=0.0):
    """(required F2 per spring, available hot force per spring, x2) at theta; arrays
    broadcast between the geometry's fields and theta."""
    p = prb_dynamics.PrbParameters(geometry=geometry, tape_law=tape_law, niti=spring,
                                   f2_count=0.0, f1_share=s1, gravity=gravity,
                                   unilateral=False, damping=0.0)
    k = kinematics(geometry, theta)
    q0 = prb_dynamics.generalized_force(p, k, 0.0, 0.0, 0.0, f1_active=True)
    required = q0 / (n2 * k.x2_d)
    return required, niti.hot_force(spring, k.x2), k.x2


@dataclass(frozen=True)
class ResetAnalysis:
    reading: str
    f2_springs_per_half: float
    f1_share_per_half: float
    theta: np.ndarray          # rad, from S2 down to S1 (the reset direction)
    required: np.ndarray       # N per F2 spring
    available: np.ndarray      # N, F_hot(x2)
    x2: np.ndarray             # m
    min_margin: float          # N, min(available - required)
    theta_min_margin: float    # rad, where it occurs
    max_required: float        # N
    theta_max_required: float  # rad

    @property
    def possible(self) -> bool:
        return self.min_margin > 0.0

    def as_dict(self) -> dict:
        return {'reading': self.reading, 'f2_springs_per_half': self.f2_springs_per_half,
                'f1_share_per_half': self.f1_share_per_half,
                'min_margin_n': self.min_margin,
                'theta_min_margin_deg': math.degrees(self.theta_min_margin),
                'max_required_n': self.max_required,
                'theta_max_required_deg': math.degrees(self.theta_max_required),
                'possible': self.possible}


def reset_analysis(desc: Description, *, reading: str = 'consistent', n: int = 2001,
                   gravity: float = 0.0, theta_s1=None, theta_s2=None) -> ResetAnalysis:
    """Required vs available F2 along theta from S2 back to S1 (``n`` points plus the tape
    law's break points inside). S1/S2 default to the Fig. 1a equilibria."""
    from jumper_analysis.design.equilibria import equilibria
    n2, s1 = _counts(desc, reading)
    if theta_s1 is None or theta_s2 is None:
        eq = equilibria(desc)
        theta_s1 = eq.s1.theta if theta_s1 is None else theta_s1
        theta_s2 = eq.s2.theta if theta_s2 is None else theta_s2
    breaks = [r for r in desc.tape_law.rotation if theta_s1 < r < theta_s2]
    # both sides of every break (the law is continuous, its slope is not)
    extra = [r + d for r in breaks for d in (-1e-9, 0.0, 1e-9)]
    theta = np.unique(np.concatenate([np.linspace(theta_s1, theta_s2, n), extra]))[::-1]
    geo = Geometry.from_description(desc)
    req, avail, x2 = _required(geo, desc.tape_law, desc.actuation.niti, n2, s1, theta, gravity)
    margin = avail - req
    i, j = int(np.argmin(margin)), int(np.argmax(req))
    return ResetAnalysis(reading=reading, f2_springs_per_half=n2, f1_share_per_half=s1,
                         theta=theta, required=req, available=avail, x2=x2,
                         min_margin=float(margin[i]), theta_min_margin=float(theta[i]),
                         max_required=float(req[j]), theta_max_required=float(theta[j]))


def reset_margin_batch(geometry: Geometry, tape_law: TapeLaw, spring: NitiSpring, *,
                       theta_s1, theta_s2, f2_count=1.0, f1_share=0.5, n: int = 401,
                       gravity: float = 0.0):
    """(min margin N, theta of the min, max required N) per design, arrays (N,).

    ``geometry`` fields and ``theta_s1``/``theta_s2`` are arrays of N designs; the path is
    sampled at ``n`` points per design plus the tape law's break points (clipped into each
    design's [S1, S2]). NaN where S1 or S2 is NaN."""
    s1 = np.asarray(theta_s1, dtype=float)[:, None]
    s2 = np.asarray(theta_s2, dtype=float)[:, None]
    u = np.linspace(0.0, 1.0, n)[None, :]
    breaks = np.asarray([r + d for r in tape_law.rotation for d in (-1e-9, 0.0, 1e-9)])
    theta = np.concatenate([s1 + (s2 - s1) * u, np.clip(breaks[None, :], s1, s2)], axis=1)
    # every field a column, the point masses of the losses too (with parasitic masses
    # the (N,) extras met the (N, points) path: a broadcast ValueError traceback)
    col = {f: np.asarray(getattr(geometry, f), dtype=float).reshape(-1, 1)
           for f in geometry.__dataclass_fields__}
    geo = replace(geometry, **col)
    with np.errstate(all='ignore'):
        req, avail, _ = _required(geo, tape_law, spring, np.asarray(f2_count, float).reshape(-1, 1)
                                  if np.ndim(f2_count) else float(f2_count),
                                  f1_share, theta, gravity)
        margin = avail - req
        bad = ~np.isfinite(margin).all(axis=1)
        margin_f = np.where(np.isfinite(margin), margin, np.inf)
        i = np.argmin(margin_f, axis=1)
        rows = np.arange(theta.shape[0])
        mm = margin_f[rows, i]
        th = theta[rows, i]
        mr = np.max(np.where(np.isfinite(req), req, -np.inf), axis=1)
    mm = np.where(bad, np.nan, mm)
    th = np.where(bad, np.nan, th)
    mr = np.where(bad, np.nan, mr)
    return mm, th, mr


__all__ = ['READINGS', 'ResetAnalysis', 'reset_analysis', 'reset_margin_batch']
