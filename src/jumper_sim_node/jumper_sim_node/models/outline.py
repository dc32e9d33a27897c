"""Line strips of the structure for /jumper/markers and the bag animation (pure: no rclpy).

The shapes are the structure model's own: the pseudo-rigid model's (``prb.kinematics``:
:func:`structure_lines` of theta, circular leaves) or, for the beam, its half model's
deformed leaf and rigid points (:func:`beam_lines` of ``BeamModel.shape``, mirrored on the
axis). Parts: tapes, feet, the two leaves, F1 on the axis and the two F2 springs beside the
leaves, coloured by their thermal fraction (:func:`heat_colour`); the ground line and the
centre of mass are added by the callers.
"""
from __future__ import annotations

import math

from jumper_sim_node.models.prb.kinematics import kinematics

TAPE, LEAF, FEET, GROUND = (0.2, 0.4, 0.9), (0.9, 0.5, 0.1), (0.3, 0.3, 0.3), (0.5, 0.5, 0.5)
COM = (0.1, 0.7, 0.2)


def heat_colour(xi: float):
    """Teal (cold, xi = 0) to red (hot, xi = 1); grey where no fraction is known."""
    if not math.isfinite(xi):
        return (0.6, 0.6, 0.6)
    xi = min(1.0, max(0.0, xi))
    return (0.9 * xi, 0.6 * (1.0 - xi) + 0.1, 0.6 * (1.0 - xi) + 0.1)


def ground_line(g, margin: float = 0.01) -> list:
    """[(y, z)] of the ground under the structure, ``margin`` beyond the feet."""
    half = g.foot_arm + margin
    return [(-half, 0.0), (half, 0.0)]


def leaf_arc(y, z0, z1, chord, phi, inward, n=9):
    """Points (y, z) of a circular leaf of chord ``chord`` and turning angle phi between
    (y, z0) and (y, z1); it bows towards ``inward`` (-1/+1) for phi > 0."""
    pts = []
    for k in range(n):
        u = -0.5 * phi + phi * k / (n - 1)
        if abs(phi) < 1e-9:
            along, lateral = (k / (n - 1) - 0.5) * chord, 0.0
        else:
            r = chord / (2.0 * math.sin(0.5 * phi))
            along, lateral = r * math.sin(u), r * (math.cos(u) - math.cos(0.5 * phi))
        pts.append((y + inward * lateral, 0.5 * (z0 + z1) + along))
    return pts


def structure_lines(g, theta: float, z: float, xi1: float = math.nan,
                    xi2: float = math.nan) -> list:
    """[(part, [(y, z), ...], rgb, width)] of the frame at rotation theta, feet at z; part
    in 'tape', 'leaf', 'feet', 'f1' (the actuator on the axis, between the tape midpoints,
    coloured by fraction xi1) and 'f2' (the two beside the leaves, by xi2; grey: unknown)."""
    k = kinematics(g, float(theta))
    cs, sn = math.cos(theta), math.sin(theta)
    yc = 0.5 * g.b * cs
    zb, zt = z + float(k.xb), z + float(k.xt)
    foot = g.foot_arm
    out = [('tape', [(-foot * cs, z), (-yc, zb), (0.0, zb + 0.5 * g.b * sn), (yc, zb),
                     (foot * cs, z)], TAPE, 0.002),
           ('tape', [(-yc, zt), (0.0, zt - 0.5 * g.b * sn), (yc, zt)], TAPE, 0.002)]
    for side in (-1.0, 1.0):
        out.append(('leaf', leaf_arc(side * yc, zb, zt, float(k.c), float(k.phi), -side),
                    LEAF, 0.002))
        out.append(('feet', [(side * yc, zb), (side * foot * cs, z)], FEET, 0.004))
        ya = side * (0.5 * g.b + g.l1) * cs
        out.append(('f2', [(ya, zb - g.l1 * sn), (ya, zt + g.l1 * sn)], heat_colour(xi2),
                    0.003))
    out.append(('f1', [(0.0, zb + 0.5 * g.b * sn), (0.0, zt - 0.5 * g.b * sn)],
                heat_colour(xi1), 0.003))
    return out


def beam_lines(shape: tuple, xi1: float = math.nan, xi2: float = math.nan) -> list:
    """The parts of :func:`structure_lines` from a beam outline (``BeamModel.shape``: leaf
    nodes, then the corners, tape midpoints, F2 attachment points and the foot of the half
    model, (x, z) with x from the axis), mirrored on the axis."""
    leaf, cb, ct, mb, mt, ab, at, foot = shape

    def m(p):
        return (-p[0], p[1])
    out = [('tape', [m(foot), m(cb), mb, cb, foot], TAPE, 0.002),
           ('tape', [m(ct), mt, ct], TAPE, 0.002)]
    for f in (m, lambda p: p):               # left, then right: as structure_lines
        out.append(('leaf', [f(p) for p in leaf], LEAF, 0.002))
        out.append(('feet', [f(cb), f(foot)], FEET, 0.004))
        out.append(('f2', [f(ab), f(at)], heat_colour(xi2), 0.003))
    out.append(('f1', [mb, mt], heat_colour(xi1), 0.003))
    return out
