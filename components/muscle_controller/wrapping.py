"""Muscle paths over cylindrical obstacles (Garner & Pandy 2000 obstacle-set method), numba
kernels on 3-tuples.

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

import numpy as np

from ..common.jit import njit
from ..common.vectors import cross

MAX_WRAP_ARC = 1.5 * math.pi
EXTRAPOLATED_RATIO = 0.95      # Aitken only on a contraction clearly below 1 ...
ALIGNED_STEPS = 0.999          # ... whose successive steps are parallel (cosine)
DOUBLE_WRAP_TOLERANCE = 1e-13  # m: the second cylinder's entry point stopped moving
DOUBLE_WRAP_ITERATIONS = 200


class Cylinder:
    """An obstacle in its body's frame: a point on the axis, the frame (rows e1, e2, axis:
    e1 from a helper axis, as the data set's obstacles are built) and the signed radius
    (the sign chooses the wrapping direction)."""

    def __init__(self, centre, axis, radius: float):
        axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = cross(helper, axis)
        first /= math.sqrt(first @ first)
        self.centre = np.asarray(centre, dtype=float)
        self.frame = np.array([first, cross(axis, first), axis])
        self.radius = float(radius)


@njit(inline="always")
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(inline="always")
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(inline="always")
def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(inline="always")
def surface_point(centre, frame, radius, sense, angle, height):
    """The point at `angle` in the (e1, sense e2) plane and `height` along the axis."""
    x, y = radius * math.cos(angle), sense * radius * math.sin(angle)
    return (centre[0] + x * frame[0, 0] + y * frame[1, 0] + height * frame[2, 0],
            centre[1] + x * frame[0, 1] + y * frame[1, 1] + height * frame[2, 1],
            centre[2] + x * frame[0, 2] + y * frame[1, 2] + height * frame[2, 2])


@njit
def wrap_cylinder(start, end, centre, frame, signed_radius):
    """The path from `start` to `end` (3-tuples) over the cylinder through `centre` with
    `frame` (rows e1, e2, axis; one frame for all): (active, entry Q, exit T, length P->S);
    Q = P and T = S when the straight line is kept."""
    radius = abs(signed_radius)
    sense = 1.0 if signed_radius > 0 else -1.0
    rp, rs = sub(start, centre), sub(end, centre)
    # in the cylinder's (e1, e2) plane, mirrored so that the wrap is counter-clockwise
    px, py = dot(rp, frame[0]), sense * dot(rp, frame[1])
    sx, sy = dot(rs, frame[0]), sense * dot(rs, frame[1])
    zp, zs = dot(rp, frame[2]), dot(rs, frame[2])
    straight = norm(sub(end, start))
    dp, ds = math.hypot(px, py), math.hypot(sx, sy)
    chord_x, chord_y = sx - px, sy - py
    chord_length = math.hypot(chord_x, chord_y)
    if dp <= radius or ds <= radius or chord_length == 0.0:
        return False, start, end, straight
    # signed distance of the axis to the left of the projected line p -> s
    left = (chord_x * (-py) - chord_y * (-px)) / chord_length
    if left >= radius:
        return False, start, end, straight
    angle_q = math.atan2(py, px) + math.acos(radius / dp)
    angle_t = math.atan2(sy, sx) - math.acos(radius / ds)
    arc = (angle_t - angle_q) % (2.0 * math.pi)
    if arc > MAX_WRAP_ARC:      # an end on the surface, the arc flipped past 0: lifted off
        return False, start, end, straight
    tangent_p = math.sqrt(dp * dp - radius * radius)
    tangent_s = math.sqrt(ds * ds - radius * radius)
    planar = tangent_p + radius * arc + tangent_s         # the unrolled path's two legs
    z_q = zp + (zs - zp) * tangent_p / planar
    z_t = zp + (zs - zp) * (tangent_p + radius * arc) / planar
    return (True, surface_point(centre, frame, radius, sense, angle_q, z_q),
            surface_point(centre, frame, radius, sense, angle_t, z_t),
            math.hypot(planar, zs - zp))


@njit
def wrap_double(start, end, centre_1, frame_1, radius_1, centre_2, frame_2, radius_2):
    """Shortest path start -> first cylinder -> second cylinder -> end: (active 1, entry 1,
    exit 1, active 2, entry 2, exit 2, length).

    Alternates single wraps; the alternation converges linearly (each step a fixed
    fraction of the last, along one direction), so after two such steps the limit is
    extrapolated (Aitken's delta-squared along that direction): over the paper run's
    controller samples 7.2 alternations on average instead of 12.0, at most 10 instead of
    22."""
    entry_second = end
    last_step = (0.0, 0.0, 0.0)
    have_last = False
    for _ in range(DOUBLE_WRAP_ITERATIONS):
        one_active, _, one_exit, _ = wrap_cylinder(start, entry_second, centre_1, frame_1,
                                                   radius_1)
        exit_first = one_exit if one_active else start
        two_active, two_entry, _, _ = wrap_cylinder(exit_first, end, centre_2, frame_2,
                                                    radius_2)
        new_entry = two_entry if two_active else end
        step = sub(new_entry, entry_second)
        moved = norm(step)
        entry_second = new_entry
        if moved < DOUBLE_WRAP_TOLERANCE:
            break
        keep = True
        if have_last:
            ratio = dot(step, last_step) / dot(last_step, last_step)
            aligned = ratio * norm(last_step) / moved
            if 0.0 < ratio < EXTRAPOLATED_RATIO and aligned > ALIGNED_STEPS:
                factor = ratio / (1.0 - ratio)
                entry_second = (new_entry[0] + factor * step[0],
                                new_entry[1] + factor * step[1],
                                new_entry[2] + factor * step[2])
                keep = False          # two plain steps before the next extrapolation
        last_step, have_last = step, keep
    one_active, one_entry, one_exit, one_length = wrap_cylinder(start, entry_second, centre_1,
                                                                frame_1, radius_1)
    exit_first = one_exit if one_active else start
    two_active, two_entry, two_exit, two_length = wrap_cylinder(exit_first, end, centre_2,
                                                                frame_2, radius_2)
    if one_active and two_active:      # the segment T1 -> Q2 is in both lengths
        length = one_length + two_length - norm(sub(two_entry, one_exit))
    elif one_active:
        length = one_length
    else:
        length = two_length
    return one_active, one_entry, one_exit, two_active, two_entry, two_exit, length
