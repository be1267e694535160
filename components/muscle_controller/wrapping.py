"""Muscle paths over cylindrical obstacles (Garner & Pandy 2000 obstacle-set method).

A single cylinder constrains the path between two points P and S to one side: with the
signed radius R (> 0: the path turns counter-clockwise about the axis, < 0: clockwise) the
straight line is kept if it passes the axis on the allowed side at a distance >= |R|;
otherwise the path wraps: P -> tangent point Q -> helix on the cylinder -> T -> S, the
geodesic (shortest path), found by unrolling the cylinder. An arc beyond three quarters
of a turn is the modulo-2-pi arc flipping past 0 when an end lies on the surface (the
middle deltoid's insertion on its stub): the path has lifted off and is taken straight
(before, its length jumped from 0.14 to 0.25 m under external rotation). The data set's
real wraps stay below 180 deg over the abduction (latissimus around the humerus). A double
cylinder (two obstacles on one segment) is solved by alternating single wraps until the
tangent points stop moving, which converges to the shortest path over both. The data set's "stub" is
treated as its cylinder (its end cap is not modelled).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.vectors import cross

MAX_WRAP_ARC = 1.5 * math.pi


class Cylinder:
    """An obstacle: a point on the axis, the axis, and the signed radius (the sign chooses
    the wrapping direction), all in the frame of the path points."""

    def __init__(self, centre, axis, radius: float):
        self.centre = np.asarray(centre, dtype=float)
        self.radius = float(radius)
        axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = cross(helper, axis)
        first /= math.sqrt(first @ first)
        self.basis = (first, cross(axis, first), axis)      # (e1, e2, axis)


@dataclass(frozen=True)
class Wrap:
    active: bool
    entry: np.ndarray      # Q (= P when inactive)
    exit: np.ndarray       # T (= S when inactive)
    length: float          # P -> S along the path


def wrap_cylinder(start, end, cylinder: Cylinder) -> Wrap:
    """Path from `start` to `end` over `cylinder` (3-vectors in one frame)."""
    e1, e2, axis = cylinder.basis
    radius = abs(cylinder.radius)
    sense = 1.0 if cylinder.radius > 0 else -1.0
    rel_p, rel_s = start - cylinder.centre, end - cylinder.centre
    p = np.array([rel_p @ e1, sense * (rel_p @ e2)])       # mirror: always counter-clockwise
    s = np.array([rel_s @ e1, sense * (rel_s @ e2)])
    zp, zs = rel_p @ axis, rel_s @ axis
    chord_3d = end - start
    straight = math.sqrt(chord_3d @ chord_3d)
    dp, ds = math.hypot(*p), math.hypot(*s)
    chord = s - p
    chord_length = math.hypot(*chord)
    if dp <= radius or ds <= radius or chord_length == 0.0:
        return Wrap(False, start, end, straight)
    # signed distance of the axis to the left of the projected line p -> s
    left = (chord[0] * (-p[1]) - chord[1] * (-p[0])) / chord_length
    if left >= radius:
        return Wrap(False, start, end, straight)
    angle_q = math.atan2(p[1], p[0]) + math.acos(radius / dp)
    angle_t = math.atan2(s[1], s[0]) - math.acos(radius / ds)
    arc = (angle_t - angle_q) % (2.0 * math.pi)
    if arc > MAX_WRAP_ARC:      # an end on the surface, the arc flipped past 0: lifted off
        return Wrap(False, start, end, straight)
    tangent_p = math.sqrt(dp * dp - radius * radius)
    tangent_s = math.sqrt(ds * ds - radius * radius)
    planar = tangent_p + radius * arc + tangent_s
    z_q = zp + (zs - zp) * tangent_p / planar
    z_t = zp + (zs - zp) * (tangent_p + radius * arc) / planar

    def point(angle, height):
        x, y = radius * math.cos(angle), sense * radius * math.sin(angle)
        return cylinder.centre + x * e1 + y * e2 + height * axis

    return Wrap(True, point(angle_q, z_q), point(angle_t, z_t),
                math.hypot(planar, zs - zp))


def wrap_double(start, end, first: Cylinder, second: Cylinder, tolerance=1e-13,
                iterations=200):
    """Shortest path start -> first cylinder -> second cylinder -> end.

    Returns (points between start and end, total length): the tangent points of the
    active cylinders in path order.
    """
    entry_second = end
    for _ in range(iterations):
        one = wrap_cylinder(start, entry_second, first)
        exit_first = one.exit if one.active else start
        two = wrap_cylinder(exit_first, end, second)
        new_entry = two.entry if two.active else end
        moved = float(np.linalg.norm(new_entry - entry_second))
        entry_second = new_entry
        if moved < tolerance:
            break
    one = wrap_cylinder(start, entry_second, first)
    exit_first = one.exit if one.active else start
    two = wrap_cylinder(exit_first, end, second)
    points = ([one.entry, one.exit] if one.active else []) + (
        [two.entry, two.exit] if two.active else [])
    if one.active and two.active:      # the segment T1 -> Q2 is in both lengths
        return points, one.length + two.length - float(np.linalg.norm(two.entry - one.exit))
    if one.active:
        return points, one.length
    return points, two.length
