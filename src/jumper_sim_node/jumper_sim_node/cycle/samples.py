"""The samples every cycle produces (model-neutral, no rclpy) and their Trajectory.

A :class:`CycleSample` is one instant of the cycle on the sample grid: phase, contact, the
structure model's sample values (models.structure.SAMPLE_VALUES), the fractions and flags.
"""
from __future__ import annotations

import operator
from dataclasses import dataclass, field, fields

import numpy as np

from jumper_description.design.description import Description
from jumper_sim_node.models.structure import SAMPLE_VALUES
from jumper_sim_node.models.trajectory import Trajectory


class Outline:
    """A sample's model outline, computed when first called: ``shape_of(*state)``
    (StructureModel.shape of the sample's state, or of a step's dense output at its time).
    The engine marks every sample of its outline grid; the simulator draws a fraction of
    them (the marker grid: at the default rates every 8th in flight, fewer where the
    markers are thinned), and an outline costs ~40 us of a 40-element beam."""

    __slots__ = ('_args', '_value')

    def __init__(self, shape_of, *state):
        self._args, self._value = (shape_of, *state), None

    def __call__(self) -> tuple:
        if self._args is not None:
            shape_of, *state = self._args
            self._value, self._args = shape_of(*state), None
        return self._value


@dataclass(frozen=True)
class CycleSample:
    """One sample of the cycle. Heights above the ground; per-spring actuator forces;
    ``ke_vertical`` of the whole structure (Eq. 16); lam = ground force per foot."""

    t: float
    phase: str
    contact: bool
    theta: float
    theta_dot: float
    theta_ddot: float
    z: float                  # foot height
    z_dot: float
    z_ddot: float
    z_bottom: float
    v_bottom: float
    a_bottom: float
    z_top: float
    v_top: float
    a_top: float
    z_com: float
    v_com: float
    a_com: float
    ke_vertical: float
    ground_force_per_foot: float
    x1: float
    x1_dot: float
    f1_force: float
    x2: float
    x2_dot: float
    f2_force: float
    m_tape: float             # moment of one tape end, N m
    m_leaf: float             # M_ls, N m
    y_foot: float             # the foot's horizontal distance from the axis, m
    y_foot_dot: float         # its rate (the feet slide as the corners rotate), m/s
    xi1: float = 0.0
    xi2: float = 0.0
    f1_slack: bool = False
    quasistatic: bool = False
    kinetic_energy: float = 0.0   # whole structure, J (all velocity components)
    #: the model's own outline where it has one and the engine was asked for it on this
    #: sample (an :class:`Outline`: StructureModel.shape, the beam's deformed leaf, when
    #: called), else None; not a column
    shape: Outline | None = field(default=None, compare=False)


SAMPLE_FIELDS = tuple(f.name for f in fields(CycleSample) if f.name != 'shape')


def new_sample(values, shape: Outline | None = None) -> CycleSample:
    """CycleSample(*values, shape=shape) without the frozen dataclass's per-field
    __setattr__ (the samples are built at 20 kHz); equal to the constructor's result."""
    s = object.__new__(CycleSample)
    s.__dict__.update(zip(SAMPLE_FIELDS, values))
    s.__dict__['shape'] = shape
    return s


assert SAMPLE_FIELDS[3:3 + len(SAMPLE_VALUES)] == SAMPLE_VALUES


# ------------------------------------------------------------------------------------------
# Trajectory
# ------------------------------------------------------------------------------------------
#: the flag columns and the number columns of a sample (the phase is the one text)
FLAG_FIELDS = ('contact', 'f1_slack', 'quasistatic')
NUMBER_FIELDS = tuple(n for n in SAMPLE_FIELDS if n not in FLAG_FIELDS and n != 'phase')


def sample_arrays(samples) -> dict:
    """The samples' columns {field: array} in SAMPLE_FIELDS' order: the phase as objects,
    the flags as bools, the rest as floats. The numbers and the flags go through one 2-D
    array each (a cycle's 87k samples: 0.5 s instead of 0.8 s for one array per column)."""
    samples = list(samples)
    n = len(samples)
    num = (np.array(list(map(operator.attrgetter(*NUMBER_FIELDS), samples)), dtype=float)
           if n else np.zeros((0, len(NUMBER_FIELDS))))
    flags = (np.array(list(map(operator.attrgetter(*FLAG_FIELDS), samples)), dtype=bool)
             if n else np.zeros((0, len(FLAG_FIELDS)), dtype=bool))
    columns = dict(zip(NUMBER_FIELDS, num.T.copy()))
    columns.update(zip(FLAG_FIELDS, flags.T.copy()))
    columns['phase'] = np.array([s.phase for s in samples], dtype=object)
    return {name: columns[name] for name in SAMPLE_FIELDS}


def history_trajectory(h: dict, desc: Description, model, case, release_time, liftoff_time,
                       buckled_time=float('nan')):
    m = desc.masses.lumped
    extras = {k: h[k] for k in ('theta', 'theta_dot', 'theta_ddot', 'z', 'z_dot',
                                'ground_force_per_foot', 'x1', 'f1_force', 'x2', 'f2_force',
                                'm_tape', 'm_leaf', 'xi1', 'xi2', 'phase')}
    return Trajectory(
        model=model, case=case, t=h['t'], contact=h['contact'],
        z_bottom=h['z_bottom'], v_bottom=h['v_bottom'], a_bottom=h['a_bottom'],
        z_top=h['z_top'], v_top=h['v_top'], a_top=h['a_top'],
        z_com=h['z_com'], v_com=h['v_com'], a_com=h['a_com'], ke_vertical=h['ke_vertical'],
        total_mass=4.0 * m, corner_mass=m, gravity=desc.environment.gravity,
        eq15_factor=desc.eq15_factor, release_time=release_time,
        event_liftoff_time=liftoff_time, buckled_time=buckled_time, extras=extras)


def samples_to_trajectory(samples, desc: Description, model: str = 'prb', case: str = 'with',
                          *, release_time: float | None = None,
                          event_liftoff_time: float | None = None) -> Trajectory:
    """A Trajectory from CycleSamples. ``release_time`` defaults to the first SNAPPING
    sample, ``event_liftoff_time`` to the first AIRBORNE sample (pass the event times of
    the cycle engine for the exact values)."""
    samples = list(samples)
    if not samples:
        raise ValueError('samples_to_trajectory needs at least one sample')
    h = sample_arrays(samples)
    if release_time is None:
        snap = np.nonzero(h['phase'] == 'SNAPPING')[0]
        release_time = float(h['t'][snap[0]]) if len(snap) else 0.0
    if event_liftoff_time is None:
        air = np.nonzero(h['phase'] == 'AIRBORNE')[0]
        event_liftoff_time = float(h['t'][air[0]]) if len(air) else float('nan')
    return history_trajectory(h, desc, model, case, release_time, event_liftoff_time)
