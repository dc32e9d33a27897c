"""The feet's impact law of both structure models (no rclpy): a touchdown is an impulse on
the feet that reverses their vertical velocity times the restitution e; a touchdown slower
than V_STICK is plastic whatever e (the feet stay down: no endless micro-bounces)."""
from __future__ import annotations

V_STICK = 1e-4                             # m/s, touchdown slower than this is plastic


def restitution(e: float, v_feet: float) -> float:
    """The restitution that acts at a touchdown with vertical foot velocity v_feet (m/s)."""
    return e if abs(v_feet) >= V_STICK else 0.0
