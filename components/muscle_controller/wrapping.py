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
cylinder (two obstacles on one segment) is solved by alternating single wraps (with
Aitken extrapolation) until the tangent points stop moving, which converges to the
shortest path over both. The data set's "stub" is treated as its cylinder (its end cap is
not modelled).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.vectors import cross

MAX_WRAP_ARC = 1.5 * math.pi
EXTRAPOLATED_RATIO = 0.95      # Aitken only on a contraction clearly below 1 ...
ALIGNED_STEPS = 0.999          # ... whose successive steps are parallel (cosine)


class Cylinder:
    """An obstacle: a point on the axis, the axis, and the signed radius (the sign chooses
    the wrapping direction), all in the frame of the path points."""

    def __init__(self, centre, axis, radius: float):
        axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = cross(helper, axis)
        first /= math.sqrt(first @ first)
        self._set(np.asarray(centre, dtype=float), np.array([first, cross(axis, first), axis]),
                  float(radius))

    def _set(self, centre, frame, radius):
        self.centre, self.frame, self.radius = centre, frame, radius  # rows: e1, e2, axis
        self.basis_lists = tuple(frame.tolist())
        self.centre_list = centre.tolist()

    def placed(self, rotation, origin) -> "Cylinder":
        """The same obstacle after the rigid motion x -> origin + rotation x (its body's
        pose: the cross-section basis is rotated, not rebuilt)."""
        moved = object.__new__(Cylinder)
        moved._set(origin + rotation @ self.centre, self.frame @ rotation.T, self.radius)
        return moved


@dataclass(frozen=True)
class Wrap:
    active: bool
    entry: np.ndarray      # Q (= P when inactive)
    exit: np.ndarray       # T (= S when inactive)
    length: float          # P -> S along the path


def wrap_cylinder(start, end, cylinder: Cylinder) -> Wrap:
    """Path from `start` to `end` over `cylinder` (3-vectors in one frame). The planar
    geometry runs on Python floats (a numpy call per 2-vector cost 3x as much)."""
    e1, e2, axis = cylinder.basis_lists
    radius = abs(cylinder.radius)
    sense = 1.0 if cylinder.radius > 0 else -1.0
    cx, cy, cz = cylinder.centre_list
    start_x, start_y, start_z = start.tolist()
    end_x, end_y, end_z = end.tolist()
    rp = (start_x - cx, start_y - cy, start_z - cz)
    rs = (end_x - cx, end_y - cy, end_z - cz)
    # in the cylinder's (e1, e2) plane, mirrored so that the wrap is counter-clockwise
    px = rp[0] * e1[0] + rp[1] * e1[1] + rp[2] * e1[2]
    py = sense * (rp[0] * e2[0] + rp[1] * e2[1] + rp[2] * e2[2])
    sx = rs[0] * e1[0] + rs[1] * e1[1] + rs[2] * e1[2]
    sy = sense * (rs[0] * e2[0] + rs[1] * e2[1] + rs[2] * e2[2])
    zp = rp[0] * axis[0] + rp[1] * axis[1] + rp[2] * axis[2]
    zs = rs[0] * axis[0] + rs[1] * axis[1] + rs[2] * axis[2]
    straight = math.sqrt((end_x - start_x) ** 2 + (end_y - start_y) ** 2
                         + (end_z - start_z) ** 2)
    dp, ds = math.hypot(px, py), math.hypot(sx, sy)
    chord_x, chord_y = sx - px, sy - py
    chord_length = math.hypot(chord_x, chord_y)
    if dp <= radius or ds <= radius or chord_length == 0.0:
        return Wrap(False, start, end, straight)
    # signed distance of the axis to the left of the projected line p -> s
    left = (chord_x * (-py) - chord_y * (-px)) / chord_length
    if left >= radius:
        return Wrap(False, start, end, straight)
    angle_q = math.atan2(py, px) + math.acos(radius / dp)
    angle_t = math.atan2(sy, sx) - math.acos(radius / ds)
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
        return np.array([centre + x * u + y * v + height * w
                         for centre, u, v, w in zip(cylinder.centre_list, e1, e2, axis)])

    return Wrap(True, point(angle_q, z_q), point(angle_t, z_t),
                math.hypot(planar, zs - zp))


def wrap_double(start, end, first: Cylinder, second: Cylinder, tolerance=1e-13,
                iterations=200):
    """Shortest path start -> first cylinder -> second cylinder -> end.

    Alternates single wraps; the alternation converges linearly (each step a fixed
    fraction of the last, along one direction), so after two such steps the limit is
    extrapolated (Aitken's delta-squared along that direction): over the paper run's
    controller samples 7.2 alternations on average instead of 12.0, at most 10 instead of
    22. Returns (points between start and end, total length): the tangent points of the
    active cylinders in path order.
    """
    entry_second, last_step = end, None
    for _ in range(iterations):
        one = wrap_cylinder(start, entry_second, first)
        exit_first = one.exit if one.active else start
        two = wrap_cylinder(exit_first, end, second)
        new_entry = two.entry if two.active else end
        step = new_entry - entry_second
        moved = math.sqrt(step @ step)
        entry_second = new_entry
        if moved < tolerance:
            break
        if last_step is not None:
            ratio = (step @ last_step) / (last_step @ last_step)
            aligned = ratio * math.sqrt(last_step @ last_step) / moved
            if 0.0 < ratio < EXTRAPOLATED_RATIO and aligned > ALIGNED_STEPS:
                entry_second = new_entry + (ratio / (1.0 - ratio)) * step
                step = None           # two plain steps before the next extrapolation
        last_step = step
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
