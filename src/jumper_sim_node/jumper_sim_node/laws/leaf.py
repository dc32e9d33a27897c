"""The leaf spring law of the pseudo-rigid-body reading (Santer Eq. 12; no rclpy): a leaf
of length a and bending stiffness EI bent into a circular arc of turning angle phi carries
the moment M_ls = EI phi / a at each end and stores EI phi^2 / (2 a). Floats or arrays."""
from __future__ import annotations


def leaf_moment(ei, a, phi):
    """M_ls = EI phi / a, N m (Eq. 12)."""
    return ei * phi / a


def leaf_energy(ei, a, phi):
    """EI phi^2 / (2 a), J: its phi-derivative is M_ls."""
    return ei * phi * phi / (2.0 * a)
