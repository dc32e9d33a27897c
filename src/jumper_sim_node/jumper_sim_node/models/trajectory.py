"""The sampled vertical kinematics every model produces and every analysis reads.

A :class:`Trajectory` is model-neutral: the PRB snap, the full cycle and the beam model all
fill it, the analysis functions (contact force, liftoff, jump height: jumper_analysis) read
it, and the simulator node streams exactly these fields on ``/jumper/kinematics`` so the live
analysis node, the offline bag analysis and the report run one function on one kind of data.

Heights are measured upwards from the ground, for the whole structure (both halves). The
"bottom" and "top" corner series are those of one bottom and one top corner mass (the
lumped masses m of the 1-DOF model, Eq. 15); ``ke_vertical`` is the kinetic energy of the
vertical velocities of ALL masses of the structure (Eq. 16 for the PRB model), so Eq. 17's
height is ``ke_vertical / (total_mass * g)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Field order of the kinematic stream (/jumper/kinematics, std_msgs/Float64MultiArray).
STREAM_FIELDS = (
    't', 'contact',
    'z_bottom', 'v_bottom', 'a_bottom',
    'z_top', 'v_top', 'a_top',
    'z_com', 'v_com', 'a_com',
    'ke_vertical',
)


def vertical_kinetic_energy(masses, vz):
    """Sum of 1/2 m v_z^2 over masses (last axis), J. ``masses`` already counts every copy
    of a point in the full structure (a half-model point stands for two)."""
    vz = np.asarray(vz, dtype=float)
    return 0.5 * np.sum(np.asarray(masses, dtype=float) * vz * vz, axis=-1)


def eq15_contact_force(eq15_factor: float, corner_mass: float, a_bottom, a_top):
    """Eq. 15 with its sign, R = -b/(b + 2 L2) m (a_b + a_t), N (negative at release)."""
    return -eq15_factor * corner_mass * (np.asarray(a_bottom, dtype=float)
                                         + np.asarray(a_top, dtype=float))


def eq17_height(ke_vertical, total_mass: float, g: float):
    """Eq. 17: all the vertical kinetic energy at liftoff into height, U_KE / (4 m g), m."""
    return ke_vertical / (total_mass * g)


def com_ballistic_height(v_com, g: float):
    """Ballistic rise of the centre of mass from its liftoff velocity, v^2 / (2 g), m."""
    return v_com * v_com / (2.0 * g)


@dataclass(frozen=True)
class Trajectory:
    model: str                  # 'prb', 'beam-simplified', 'beam-distributed', ...
    case: str                   # 'without' | 'with' (reset actuation) | free text
    t: np.ndarray               # s
    contact: np.ndarray         # bool, feet on the ground
    z_bottom: np.ndarray        # m
    v_bottom: np.ndarray        # m/s
    a_bottom: np.ndarray        # m/s^2
    z_top: np.ndarray
    v_top: np.ndarray
    a_top: np.ndarray
    z_com: np.ndarray
    v_com: np.ndarray
    a_com: np.ndarray
    ke_vertical: np.ndarray     # J, whole structure
    total_mass: float           # kg, whole structure
    corner_mass: float          # kg, m of Eq. 15 (one corner's lumped mass)
    gravity: float              # m/s^2 that acted in the dynamics (0: the paper's Eq. 4)
    eq15_factor: float          # b / (b + 2 L2)
    release_time: float = 0.0   # s, start of the snap on this time axis
    event_liftoff_time: float = float('nan')   # s, located by the integrator itself
    buckled_time: float = float('nan')  # s, the tapes buckled (NaN: at the release)
    extras: dict = field(default_factory=dict)  # model-specific series (theta, ...)

    def __len__(self) -> int:
        return len(self.t)

    def stream_rows(self) -> np.ndarray:
        """(n, len(STREAM_FIELDS)) array in stream field order."""
        cols = [np.asarray(getattr(self, f), dtype=float) for f in STREAM_FIELDS]
        return np.column_stack(cols)

    @classmethod
    def from_stream_rows(cls, rows, *, model: str, case: str, total_mass: float,
                         corner_mass: float, gravity: float, eq15_factor: float,
                         release_time: float = 0.0,
                         buckled_time: float = float('nan')) -> Trajectory:
        """Rebuild from streamed rows (live topic or bag)."""
        rows = np.asarray(rows, dtype=float).reshape(-1, len(STREAM_FIELDS))
        cols = {f: rows[:, i] for i, f in enumerate(STREAM_FIELDS)}
        cols['contact'] = cols['contact'] > 0.5
        return cls(model=model, case=case, total_mass=total_mass, corner_mass=corner_mass,
                   gravity=gravity, eq15_factor=eq15_factor, release_time=release_time,
                   buckled_time=buckled_time, **cols)
