"""Wrapping of one straight path segment over one OpenSim wrap object, as OpenSim 4.6 does it.

Our own implementation of the algorithms of OpenSim's WrapSphere, WrapCylinder and
WrapEllipsoid (opensim-core, OpenSim/Simulation/Wrap/*.cpp, Apache-2.0; learnt from, not
copied), so that an imported .osim muscle set gives the paths OpenSim gives
(tests/test_osim_oracle.py compares with OpenSim itself). The points are in the wrap
object's own frame (sphere and ellipsoid centred at the origin, cylinder along z); the
quadrant is (axis 0/1/2, sign -1/0/+1: 0 = all). Every kernel returns
(code, r1, r2, surface length) with OpenSim's codes:

* NO_WRAP, INSIDE: the segment stays straight (INSIDE: an end point is in the object);
* WRAPPED: a wrap that the path may still reject for a shorter one (sphere, constrained
  cylinder);
* MANDATORY: the segment crosses the object and must wrap.

These are not geodesics in general: the sphere's arc lies in the plane of the centre and
the two tangent points, the cylinder's is a helix between tangent lines slid along the axis
to within 0.1 deg of tangency, and the ellipsoid's is the section of the ellipsoid by a
plane through both end points and a point c1 found by OpenSim's "hybrid" (Frans + fan),
"midpoint" or "axial" rule, its length summed over 1-mm chords. Known departure: OpenSim's
sphere falls back on the previous call's tangent points when the line passes within
1e-5 of the centre; here that segment is left straight (NO_WRAP).

Functions on float64 arrays and floats only, compiled with `common.jit.njit`.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.jit import njit

NO_WRAP, INSIDE, WRAPPED, MANDATORY = 0, 1, 2, 3
HYBRID, MIDPOINT, AXIAL = 0, 1, 2
ROUNDOFF = 2e-13                     # OpenSim's EQUAL_WITHIN_ERROR
EPSILON = 2.220446049250313e-16      # SimTK::Eps, for normalisations
TANGENCY = 0.1 * math.pi / 180.0     # cylinder: tangency within 0.1 deg
CYLINDER_ITERATIONS = 100
MU_BLEND_MIN, MU_BLEND_MAX = 0.7073, 0.9
FAN_SAMPLES = 300
SV_BOUNDARY_BLEND = 0.3
ELLIPSOID_TINY = 1e-8
CHORD = 0.001                        # ellipsoid surface path: 1-mm chords (model in metres)


@njit
def acos_or_nan(x):
    """acos as C evaluates it (NaN outside [-1, 1]) instead of raising."""
    if x > 1.0 or x < -1.0:
        return math.nan
    return math.acos(x)


@njit
def unit_or_zero(v):
    norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if norm >= EPSILON:
        return v / norm, norm
    return np.zeros(3), norm


@njit
def cross3(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit
def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit
def sign_of(x):
    return 1 if x >= 0.0 else -1


@njit
def closest_on_line(point, line_point, line):
    """Closest point to `point` on the line through `line_point` along `line`, and the
    parameter along `line` (OpenSim's GetClosestPointOnLineToPoint)."""
    v1, mag = unit_or_zero(point - line_point)
    v2, mag2 = unit_or_zero(line)
    t = dot3(v1, v2) * mag
    return line_point + t * v2, t / mag2


@njit
def intersect_lines(p1, p2, p3, p4):
    """Closest points of the lines p1-p2 and p3-p4, and their parameters (s, t)."""
    vec1, mag1 = unit_or_zero(p2 - p1)
    vec2, mag2 = unit_or_zero(p4 - p3)
    normal = cross3(vec1, vec2)
    denom = dot3(normal, normal)
    if abs(denom) <= ROUNDOFF:
        return p1.copy(), math.nan, p3.copy(), math.nan
    d = p3 - p1
    t = dot3(d, cross3(vec1, normal)) / denom          # det of the rows d, vec1, normal
    s = dot3(d, cross3(vec2, normal)) / denom
    return p1 + s * vec1, s / mag1, p3 + t * vec2, t / mag2


@njit
def distance_squared_to_axis(point, line_point, line):
    to_line = line_point - point
    n = line / math.sqrt(dot3(line, line))
    off = to_line - dot3(to_line, n) * n
    return dot3(off, off)


@njit
def segment_meets_plane(a, b, normal, d):
    """Where the segment a-b meets the plane normal.x + d = 0 (OpenSim's
    IntersectLineSegPlane, with its 1e-5 tolerances)."""
    vec = b - a
    along = dot3(vec, normal)
    if abs(along) < 1e-5:
        return False, a
    t = (-d - dot3(normal, a)) / along
    if t < -1e-5 or t > 1.0 + 1e-5:
        return False, a
    return True, a + t * vec


# ------------------------------------------------------------------------------- sphere
@njit
def wrap_sphere(p1, p2, radius, axis, sign):
    """Segment p1-p2 over a sphere of `radius` at the origin (WrapSphere::wrapLine)."""
    zero = np.zeros(3)
    if math.sqrt(dot3(p1, p1)) < radius or math.sqrt(dot3(p2, p2)) < radius:
        return INSIDE, p1, p2, 0.0
    ri = p1 - p2
    mp = -p2
    a = dot3(ri, ri)
    b = -2.0 * dot3(mp, ri)
    c = dot3(mp, mp) - radius * radius
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return NO_WRAP, p1, p2, 0.0
    l1 = (-b + math.sqrt(disc)) / (2.0 * a)
    l2 = (-b - math.sqrt(disc)) / (2.0 * a)
    if not (0.0 < l1 < 1.0) or not (0.0 < l2 < 1.0) or l1 < l2:
        return NO_WRAP, p1, p2, 0.0
    p1p2, _ = unit_or_zero(p1 - p2)
    np2, _ = unit_or_zero(p2)
    hp2 = cross3(p1p2, np2)
    if math.sqrt(dot3(hp2, hp2)) < 1e-5:
        return NO_WRAP, p1, p2, 0.0          # see the module docstring
    n, _ = unit_or_zero(hp2)
    candidates = np.empty((4, 3))
    for k in range(2):
        end = p1 if k == 0 else p2
        y, _ = unit_or_zero(zero - end)
        z = cross3(n, y)
        distance = math.sqrt(dot3(end, end))
        angle = math.asin(radius / distance)
        reach = distance * math.cos(angle)
        candidates[2 * k] = end + reach * (math.cos(angle) * y - math.sin(angle) * z)
        candidates[2 * k + 1] = end + reach * (math.cos(angle) * y + math.sin(angle) * z)
    r1a, r1b, r2a, r2b = candidates[0], candidates[1], candidates[2], candidates[3]
    r1am, _ = unit_or_zero(r1a)
    r1bm, _ = unit_or_zero(r1b)
    r2am, _ = unit_or_zero(r2a)
    r2bm, _ = unit_or_zero(r2b)
    j1, j2, j3, j4 = dot3(r1am, r2am), dot3(r1am, r2bm), dot3(r1bm, r2am), dot3(r1bm, r2bm)
    if j1 > j2 and j1 > j3 and j1 > j4:
        r1, r2, r11, r22 = r1a, r2a, r1b, r2b
    elif j2 > j3 and j2 > j4:
        r1, r2, r11, r22 = r1a, r2b, r1b, r2a
    elif j3 > j4:
        r1, r2, r11, r22 = r1b, r2a, r1a, r2b
    else:
        r1, r2, r11, r22 = r1b, r2b, r1a, r2a
    code = WRAPPED
    far_side = False
    if sign != 0:
        if sign_of(p1[axis]) == sign or sign_of(p2[axis]) == sign:
            mm, tt = closest_on_line(zero, p1, p1p2)
            tt = -tt
            if dot3(mm, mm) < radius * radius and 0.0 < tt < 1.0:
                code = MANDATORY
            elif sign_of(p1[axis]) != sign_of(p2[axis]) and sign_of(mm[axis]) != sign:
                code = WRAPPED
            else:
                return NO_WRAP, p1, p2, 0.0
        if sign_of(p1[axis]) != sign or sign_of(p2[axis]) != sign:
            wrap_axis = np.zeros(3)
            wrap_axis[axis] = float(sign)
            sum_muscle, _ = unit_or_zero(-p1 - p2)
            if dot3(r1am, sum_muscle) > dot3(r1bm, sum_muscle):
                r1, r11 = r1a, r1b
            else:
                r1, r11 = r1b, r1a
            if dot3(r2am, sum_muscle) > dot3(r2bm, sum_muscle):
                r2, r22 = r2a, r2b
            else:
                r2, r22 = r2b, r2a
            sum_muscle, _ = unit_or_zero((r1 - p1) + (r2 - p2))
            if dot3(sum_muscle, wrap_axis) < 0.0:
                r1, r2 = r11, r22
            if dot3(r1 + r2, (r1 - p1) + (r2 - p2)) < 0.0:
                far_side = True
    r1n, _ = unit_or_zero(r1)
    r2n, _ = unit_or_zero(r2)
    angle = acos_or_nan(dot3(r1n, r2n))
    if far_side:
        angle = -(2.0 * math.pi - angle)
    return code, r1, r2, radius * angle


# ----------------------------------------------------------------------------- cylinder
@njit
def rotated_about_z(v, angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


@njit
def adjust_tangent_point(end, axis, r, w):
    """Slide the tangent point r along the axis so that end-r and r-w make the same angle
    with the axis (within 0.1 deg); returns (adjusted?, r)."""
    pr, _ = unit_or_zero(r - end)
    rw, _ = unit_or_zero(w - r)
    alpha = acos_or_nan(dot3(pr, axis))
    omega = acos_or_nan(dot3(rw, axis))
    if abs(alpha - omega) > TANGENCY:
        p1a, _ = closest_on_line(end, r, axis)
        w1a, _ = closest_on_line(w, r, axis)
        _, _, meet, _ = intersect_lines(end, w, p1a, w1a)
        return True, r + 1.5 * (meet - r)
    return False, r


@njit
def spiral_length(p1, p2, r1, r2, radius, far_side, single):
    """Helix r1 -> r2 on the cylinder (WrapCylinder::_make_spiral_path): its length and the
    tangent points, slid until the lines end-r are tangent to it (paths with several
    wrap objects only, as in OpenSim)."""
    axis = np.array([0.0, 0.0, 1.0])
    sense = -1.0 if far_side else 1.0
    iterations = 0
    while True:
        axial = r2[2] - r1[2]
        u = np.array([r1[0], r1[1], 0.0])
        v = np.array([r2[0], r2[1], 0.0])
        theta = math.atan2(dot3(cross3(u, v), axis), dot3(u, v))
        if far_side:
            theta = 2.0 * math.pi - theta
        length = math.sqrt((radius * theta) ** 2 + axial * axial)
        segments = max(int(length / 0.002), 1)
        if single or segments < 2 or iterations >= CYLINDER_ITERATIONS:
            return length, r1, r2
        t = 1.0 / segments
        w1 = rotated_about_z(r1, sense * t * theta) + axis * (t * axial)
        moved1, r1 = adjust_tangent_point(p1, axis, r1, w1)
        w2 = rotated_about_z(r1, sense * (1.0 - t) * theta) + axis * ((1.0 - t) * axial)
        moved2, r2 = adjust_tangent_point(p2, axis, r2, w2)
        if not (moved1 or moved2):
            return length, r1, r2
        iterations += 1


@njit
def wrap_cylinder(p1, p2, radius, length, axis, sign, single):
    """Segment p1-p2 over a cylinder of `radius` along z, centred, of `length`
    (WrapCylinder::wrapLine); `single`: the path has no other wrap object."""
    p0 = np.array([0.0, 0.0, -1.0])
    dn = np.array([0.0, 0.0, 1.0])
    r_squared = radius * radius
    constrained = sign != 0
    code = WRAPPED
    if (distance_squared_to_axis(p1, p0, dn) < r_squared
            or distance_squared_to_axis(p2, p0, dn) < r_squared):
        return INSIDE, p1, p2, 0.0
    near12, t12, near00, _ = intersect_lines(p1, p2, np.array([0.0, 0.0, -0.5 * length]),
                                             np.array([0.0, 0.0, 0.5 * length]))
    gap = near12 - near00
    crosses = dot3(gap, gap) < r_squared and 0.0 < t12 < 1.0
    if not constrained:
        if crosses:
            code = MANDATORY
        else:
            return NO_WRAP, p1, p2, 0.0
    p11, _ = closest_on_line(p1, p0, dn)
    p22, _ = closest_on_line(p2, p0, dn)
    candidates = np.empty((4, 3))
    distances = np.empty(2)
    for k in range(2):
        end = p1 if k == 0 else p2
        foot = p11 if k == 0 else p22
        vv, distance = unit_or_zero(end - foot)
        distances[k] = distance
        along = radius * radius / distance
        pp = foot + along * vv
        half = math.sqrt(r_squared - along * along)
        uu = cross3(dn, vv)
        candidates[2 * k] = pp + half * uu
        candidates[2 * k + 1] = pp - half * uu
    r1a, r1b, r2a, r2b = candidates[0], candidates[1], candidates[2], candidates[3]
    p11_dist, p22_dist = distances[0], distances[1]
    far_side = False
    long_wrap = False
    if constrained:
        if sign_of(p1[axis]) == sign or sign_of(p2[axis]) == sign:
            if crosses:
                code = MANDATORY
            elif sign_of(p1[axis]) != sign_of(p2[axis]) and sign_of(near12[axis]) != sign:
                code = WRAPPED
            else:
                return NO_WRAP, p1, p2, 0.0
        r1am, r1bm, r2am, r2bm = r1a - p11, r1b - p11, r2a - p22, r2b - p22
        alpha = acos_or_nan(dot3(r1am, r2bm) / (math.sqrt(dot3(r1am, r1am))
                                                * math.sqrt(dot3(r2bm, r2bm))))
        beta = acos_or_nan(dot3(r1bm, r2am) / (math.sqrt(dot3(r1bm, r1bm))
                                               * math.sqrt(dot3(r2am, r2am))))
        on_1a = sign_of(r1a[axis]) == sign
        on_1b = sign_of(r1b[axis]) == sign
        if on_1a == on_1b:
            if sign_of(r2a[axis]) == sign:
                r1, r2, far_side = r1b, r2a, not alpha > beta
            elif on_1a or sign_of(r2b[axis]) == sign:
                r1, r2, far_side = r1a, r2b, alpha > beta
            elif alpha > beta:      # none of the four on the active side
                r1, r2, far_side = r1a, r2b, True
            else:
                r1, r2, far_side = r1b, r2a, True
        elif on_1a:
            r1, r2, far_side = r1a, r2b, alpha > beta
        else:
            r1, r2, far_side = r1b, r2a, not alpha > beta
        if dot3((r1 - p11) + (r2 - p22), (r1 - p1) + (r2 - p2)) < 0.0:
            long_wrap = True
    else:
        r1am, _ = unit_or_zero(r1a - p11)
        r1bm, _ = unit_or_zero(r1b - p11)
        r2am, _ = unit_or_zero(r2a - p22)
        r2bm, _ = unit_or_zero(r2b - p22)
        d1, d2 = dot3(r1am, r2am), dot3(r1am, r2bm)
        d3, d4 = dot3(r1bm, r2am), dot3(r1bm, r2bm)
        if d1 > d2 and d1 > d3 and d1 > d4:
            r1, r2 = r1a, r2a
        elif d2 > d3 and d2 > d4:
            r1, r2 = r1a, r2b
        elif d3 > d4:
            r1, r2 = r1b, r2a
        else:
            r1, r2 = r1b, r2b
    # the apex: where the plane through p1, p2 touches the cylinder between them
    t = p11_dist / (p11_dist + p22_dist)
    mpt = p1 + t * (p2 - p1)
    axispt, _ = closest_on_line(mpt, p0, dn)
    l1, _ = unit_or_zero(p1 - axispt)
    l2, _ = unit_or_zero(p2 - axispt)
    normal, _ = unit_or_zero(cross3(l1, l2))
    vert1, _ = unit_or_zero(cross3(dn, normal))
    vert2, _ = unit_or_zero(cross3(normal, dn))
    apex1 = axispt + radius * vert1
    apex2 = axispt + radius * vert2
    g1, g2 = mpt - apex1, mpt - apex2
    nearer_first = dot3(g1, g1) < dot3(g2, g2)
    apex = (apex2 if nearer_first else apex1) if far_side else (
        apex1 if nearer_first else apex2)
    # slide r1, r2 along the axis onto the plane through p1, p2 and the apex
    uu, _ = unit_or_zero(p1 - apex)
    vv, _ = unit_or_zero(p2 - apex)
    plane, _ = unit_or_zero(cross3(uu, vv))
    d = -dot3(p1, plane)
    hit1, r1p = segment_meets_plane(r1 - 10.0 * dn, r1 + 10.0 * dn, plane, d)
    hit2, r2p = segment_meets_plane(r2 - 10.0 * dn, r2 + 10.0 * dn, plane, d)
    if hit1:
        foot, _ = closest_on_line(r1p, p11, p22)     # OpenSim passes p22 as the direction
        if dot3(foot - p22, foot - p22) < dot3(p11 - p22, p11 - p22):
            r1 = r1p
    if hit2:
        foot, _ = closest_on_line(r2p, p11, p22)
        if dot3(foot - p11, foot - p11) < dot3(p22 - p11, p22 - p11):
            r2 = r2p
    half = 0.5 * length
    if (r1[2] < -half or r1[2] > half) and (r2[2] < -half or r2[2] > half):
        return NO_WRAP, p1, p2, 0.0
    arc, r1, r2 = spiral_length(p1, p2, r1, r2, radius, long_wrap, single)
    return code, r1, r2, arc


# ---------------------------------------------------------------------------- ellipsoid
@njit
def closest_on_ellipse(a, b, u, v):
    """Closest point (x, y) of the ellipse (x/a)^2 + (y/b)^2 = 1 to (u, v) (Eberly)."""
    a2, b2 = a * a, b * b
    a2u2, b2v2 = a2 * u * u, b2 * v * v
    near_x = abs(u) <= ROUNDOFF
    near_y = abs(v) <= ROUNDOFF
    if near_x and near_y:
        if a < b:
            return (-a if u < 0.0 else a), v
        return u, (-b if v < 0.0 else b)
    if near_x:
        if a >= b or abs(v) >= b - a2 / b:
            return u, (b if v >= 0 else -b)
        y = b2 * v / (b2 - a2)
        ydb = y / b
        return a * math.sqrt(abs(1.0 - ydb * ydb)), y
    if near_y:
        if b >= a or abs(u) >= a - b2 / a:
            return (a if u >= 0 else -a), v
        x = a2 * u / (a2 - b2)
        xda = x / a
        return x, b * math.sqrt(abs(1.0 - xda * xda))
    if (u / a) ** 2 + (v / b) ** 2 < 1.0:
        t = 0.0
    else:
        t = max(a, b) * math.sqrt(u * u + v * v)
    p = t + a2
    q = t + b2
    for _ in range(64):
        p = t + a2
        q = t + b2
        f = p * p * q * q - a2u2 * q * q - b2v2 * p * p
        if abs(f) < 1e-9:
            break
        t -= f / (2.0 * (p * q * (p + q) - a2u2 * q - b2v2 * p))
    return a2 * u / p, b2 * v / q


@njit
def closest_on_ellipsoid(a, point, special, radii):
    """Closest point of the ellipsoid with semi-axes `a` to `point` (Eberly), reduced to an
    ellipse near a coordinate plane (`special` axis, -1: detect it; `radii`, the unscaled
    semi-axes, choose among several planes as OpenSim does)."""
    u, v, w = point[0], point[1], point[2]
    if special < 0:
        smallest = math.inf
        for i in range(3):
            if abs(point[i]) <= ROUNDOFF:
                total = radii[0] + radii[1] + radii[2] - radii[i]
                if smallest > total:
                    special, smallest = i, total
    if special == 0:
        y, z = closest_on_ellipse(a[1], a[2], v, w)
        return np.array([u, y, z])
    if special == 1:
        z, x = closest_on_ellipse(a[2], a[0], w, u)
        return np.array([x, v, z])
    if special == 2:
        x, y = closest_on_ellipse(a[0], a[1], u, v)
        return np.array([x, y, w])
    a2, b2, c2 = a[0] ** 2, a[1] ** 2, a[2] ** 2
    a2u2, b2v2, c2w2 = a2 * u * u, b2 * v * v, c2 * w * w
    if (u / a[0]) ** 2 + (v / a[1]) ** 2 + (w / a[2]) ** 2 < 1.0:
        t = 0.0
    else:
        t = max(a[0], max(a[1], a[2])) * math.sqrt(u * u + v * v + w * w)
    for _ in range(64):
        p, q, r = t + a2, t + b2, t + c2
        f = p * p * q * q * r * r - a2u2 * q * q * r * r - b2v2 * p * p * r * r \
            - c2w2 * p * p * q * q
        if abs(f) < 1e-9:
            return np.array([a2 * u / p, b2 * v / q, c2 * w / r])
        fp = 2.0 * (p * q * r * (q * r + p * r + p * q) - a2u2 * q * r * (q + r)
                    - b2v2 * p * r * (p + r) - c2w2 * p * q * (p + q))
        t -= f / fp
    return np.array([math.nan, math.nan, math.nan])   # OpenSim leaves the output unset


@njit
def tangent_residual(r, d, p, a, vs, vs4):
    normal = 2.0 * r / (a * a)
    e = np.empty(4)
    e[0] = dot3(vs, r) + vs4
    e[1] = (r[0] / a[0]) ** 2 + (r[1] / a[1]) ** 2 + (r[2] / a[2]) ** 2 - 1.0
    e[2] = dot3(normal, r) + d
    e[3] = dot3(normal, p) + d
    return e, dot3(e[:3], e[:3]) + e[3] * e[3]


@njit
def solve4(matrix, rhs):
    """x of matrix x = rhs (4 x 4, Gaussian elimination with partial pivoting)."""
    m = matrix.copy()
    x = rhs.copy()
    for column in range(4):
        pivot = column
        for row in range(column + 1, 4):
            if abs(m[row, column]) > abs(m[pivot, column]):
                pivot = row
        for k in range(4):
            m[column, k], m[pivot, k] = m[pivot, k], m[column, k]
        x[column], x[pivot] = x[pivot], x[column]
        for row in range(column + 1, 4):
            factor = m[row, column] / m[column, column]
            for k in range(column, 4):
                m[row, k] -= factor * m[column, k]
            x[row] -= factor * x[column]
    for row in range(3, -1, -1):
        total = x[row]
        for k in range(row + 1, 4):
            total -= m[row, k] * x[k]
        x[row] = total / m[row, row]
    return x


@njit
def tangent_point(pe, r, p, a, vs, vs4):
    """The point r on the ellipsoid, in the plane (vs, vs4), whose tangent plane holds p
    (WrapEllipsoid::calcTangentPoint: damped Gauss-Newton from the start r)."""
    r = r.copy()
    if abs(pe) < 1e-4:
        return p.copy()
    d = -dot3(2.0 * r / (a * a), r)
    e, ssq = tangent_residual(r, d, p, a, vs, vs4)
    ssqo = ssq
    alpha = 0.01
    jac = np.zeros((4, 4))
    vt = np.zeros(4)
    for _ in range(50):
        if not ssq > ELLIPSOID_TINY:
            break
        for i in range(3):
            jac[i, 0] = vs[i]
            jac[i, 1] = 2.0 * r[i] / a[i] ** 2
            jac[i, 2] = 2.0 * (2.0 * r[i]) / a[i] ** 2
            jac[i, 3] = 2.0 * p[i] / a[i] ** 2
        jac[3, 0], jac[3, 1], jac[3, 2], jac[3, 3] = 0.0, 0.0, 1.0, 1.0
        pr, _ = unit_or_zero(p - r)
        pm, _ = unit_or_zero(p)
        pcos = dot3(pr, pm)
        damping = 1.0 - pcos ** 100 if pcos > 0.1 else 1.0
        v = np.empty(4)
        normal_matrix = np.empty((4, 4))              # J J^T
        for i in range(4):
            v[i] = -(jac[i, 0] * e[0] + jac[i, 1] * e[1] + jac[i, 2] * e[2] + jac[i, 3] * e[3])
            for j in range(4):
                normal_matrix[i, j] = (jac[i, 0] * jac[j, 0] + jac[i, 1] * jac[j, 1]
                                       + jac[i, 2] * jac[j, 2] + jac[i, 3] * jac[j, 3])
        diagonal = np.diag(normal_matrix).copy()
        inner = 0
        while ssq >= ssqo and inner < 1000:
            for i in range(4):
                normal_matrix[i, i] = diagonal[i] * (1.0 + alpha)
            vt = damping * solve4(normal_matrix, v) / 16.0
            r = r + vt[:3]
            d += vt[3]
            ssqo = ssq
            e, ssq = tangent_residual(r, d, p, a, vs, vs4)
            alpha *= 4.0
            inner += 1
        alpha /= 8.0
        factor = 0.5
        inner = 0
        while ssq <= ssqo and inner < 1000:
            factor *= 2.0
            r = r + vt[:3] * factor
            d += vt[3] * factor
            ssqo = ssq
            e, ssq = tangent_residual(r, d, p, a, vs, vs4)
            inner += 1
        r = r - vt[:3] * factor
        d -= vt[3] * factor
        e, ssq = tangent_residual(r, d, p, a, vs, vs4)
        ssqo = ssq
    return r


@njit
def ellipsoid_arc(r1, r2, a, vs, vs4, far_side, factor):
    """Length of the plane section r1 -> r2 of the ellipsoid (scaled coordinates), summed
    over chords of about 1 mm (WrapEllipsoid::CalcDistanceOnEllipsoid), and the second and
    second-to-last points of that polyline."""
    chord = math.sqrt(dot3(r1 - r2, r1 - r2))
    length = chord / factor
    if length < CHORD:
        return chord, 2, r2, r1
    segments = min(int(length / CHORD), 499)
    largest = 0
    for i in range(1, 3):
        if abs(vs[i]) > abs(vs[largest]):
            largest = i
    mu = -vs4 / vs[largest]
    a0 = np.zeros(3)
    a0[largest] = mu
    ar1, _ = unit_or_zero(r1 - a0)
    ar2, _ = unit_or_zero(r2 - a0)
    phi0 = acos_or_nan(dot3(ar1, ar2))
    dphi = -(2.0 * math.pi - phi0) / segments if far_side else phi0 / segments
    vsz, _ = unit_or_zero(cross3(ar1, ar2))
    vsy = cross3(vsz, ar1)
    total = 0.0
    previous = r1
    first, before_last = r2, r1
    for i in range(segments - 1):
        phi = (i + 1) * dphi
        ray = math.cos(phi) * ar1 + math.sin(phi) * vsy
        f1 = ray / a
        f2 = a0 / a
        aa, bb, cc = dot3(f1, f1), 2.0 * dot3(f1, f2), dot3(f2, f2) - 1.0
        point = a0 + (-bb + math.sqrt(bb * bb - 4.0 * aa * cc)) / (2.0 * aa) * ray
        total += math.sqrt(dot3(point - previous, point - previous))
        if i == 0:
            first = point
        before_last = point
        previous = point
    total += math.sqrt(dot3(r2 - previous, r2 - previous))
    return total, segments + 1, first, before_last


@njit
def wrap_ellipsoid(point1, point2, radii, axis, sign, method):
    """Segment over an ellipsoid with semi-axes `radii` at the origin
    (WrapEllipsoid::wrapLine), `method` HYBRID, MIDPOINT or AXIAL."""
    factor = 3.0 / (radii[0] + radii[1] + radii[2])
    p1, p2, a = point1 * factor, point2 * factor, radii * factor
    p1e = (p1[0] / a[0]) ** 2 + (p1[1] / a[1]) ** 2 + (p1[2] / a[2]) ** 2 - 1.0
    p2e = (p2[0] / a[0]) ** 2 + (p2[1] / a[1]) ** 2 + (p2[2] / a[2]) ** 2 - 1.0
    if p1e < -1e-4 or p2e < -1e-4:
        return INSIDE, point1, point2, 0.0
    p1p2 = p1 - p2
    p1m, _ = unit_or_zero(p1)
    p2m, _ = unit_or_zero(p2)
    if abs(dot3(p1m, p2m) - 1.0) < 1e-4:
        return NO_WRAP, point1, point2, 0.0
    f1, f2 = p1p2 / a, p2 / a
    aa, bb, cc = dot3(f1, f1), 2.0 * dot3(f1, f2), dot3(f2, f2) - 1.0
    disc = bb * bb - 4.0 * aa * cc
    if disc < 0.0:
        return NO_WRAP, point1, point2, 0.0
    l1 = (-bb + math.sqrt(disc)) / (2.0 * aa)
    l2 = (-bb - math.sqrt(disc)) / (2.0 * aa)
    if not (0.0 < l1 < 1.0) or not (0.0 < l2 < 1.0):
        return NO_WRAP, point1, point2, 0.0
    r1 = p2 + l1 * p1p2
    r2 = p2 + l2 * p1p2
    r1r2 = r2 - r1
    # the wrapping plane: through p1, p2 and c1 (Frans technique and/or the fan)
    mu, _ = unit_or_zero(p1p2)
    mu = np.abs(mu)
    t = np.empty(3)
    t_sv = np.empty((3, 3))
    t_c1 = np.empty((3, 3))
    for i in range(3):
        t[i] = -r1[i] / r1r2[i] if r1r2[i] != 0.0 else math.copysign(math.inf, -r1[i])
        t_sv[i] = r1 + t[i] * r1r2
        t_c1[i] = closest_on_ellipsoid(a, t_sv[i], i, radii)
    best = 0
    for i in range(1, 3):
        if mu[i] > mu[best]:
            best = i
    c1 = np.zeros(3)
    fan_weight = -math.inf
    if method == HYBRID or method == AXIAL:
        weight = mu[best]
        if method == HYBRID and weight > MU_BLEND_MIN:
            s = 1.0
            if t[best] < 0.0 or t[best] > 1.0:
                s = 0.0
            elif t[best] < SV_BOUNDARY_BLEND:
                s = t[best] / SV_BOUNDARY_BLEND
            elif t[best] > 1.0 - SV_BOUNDARY_BLEND:
                s = (1.0 - t[best]) / SV_BOUNDARY_BLEND
            if s < 1.0:
                weight = MU_BLEND_MIN + s * (weight - MU_BLEND_MIN)
        if method == AXIAL or weight > MU_BLEND_MIN:
            c1 = t_c1[best].copy()
        if method == HYBRID and weight < MU_BLEND_MAX:
            blades = np.zeros(3)
            middle = r1 + 0.5 * r1r2
            for i in range(1, FAN_SAMPLES - 1):
                sample = r1 + (i / FAN_SAMPLES) * r1r2
                blade, _ = unit_or_zero(closest_on_ellipsoid(a, sample, -1, radii) - sample)
                blades += blade
            blades, _ = unit_or_zero(blades)
            fan_c1 = middle + blades
            if weight <= MU_BLEND_MIN:
                c1 = closest_on_ellipsoid(a, fan_c1, -1, radii)
                fan_weight = 1.0
            else:
                tt = (weight - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN)
                fan_point = closest_on_ellipsoid(a, fan_c1, -1, radii)
                c1 = closest_on_ellipsoid(a, tt * c1 + (1.0 - tt) * fan_point, -1, radii)
                fan_weight = 1.0 - tt
        mu[best] = weight
    else:
        c1 = closest_on_ellipsoid(a, r1 + 0.5 * (r2 - r1), -1, radii)
    if method != AXIAL or (0.0 < t[best] < 1.0):
        r1 = c1.copy()
        r2 = c1.copy()
    if sign != 0 and sign_of(c1[axis]) != sign:
        original = c1[axis]
        c1[axis] = -c1[axis]
        r1 = c1.copy()
        r2 = c1.copy()
        # OpenSim's test for an unset fan weight (EQUAL_WITHIN_ERROR(w, -inf)) is never true
        fan_weight = min(fan_weight, 1.0)
        if fan_weight > 0.0:
            bisection = 0.5 * (original + c1[axis])
            c1[axis] = c1[axis] + fan_weight * (bisection - c1[axis])
            c1 = closest_on_ellipsoid(a, c1, -1, radii)
    vs, _ = unit_or_zero(cross3(p1p2, p1 - c1))
    vs4 = -dot3(vs, c1)
    r1 = tangent_point(p1e, r1, p1, a, vs, vs4)
    r2 = tangent_point(p2e, r2, p2, a, vs, vs4)
    far_side = False
    arc, count, w1, w2 = ellipsoid_arc(r1, r2, a, vs, vs4, far_side, factor)
    if sign != 0 and count > 2:
        r1p1, _ = unit_or_zero(p1 - r1)
        r1w1, _ = unit_or_zero(w1 - r1)
        r2p2, _ = unit_or_zero(p2 - r2)
        r2w2, _ = unit_or_zero(w2 - r2)
        if dot3(r1p1, r1w1) > 0.0 or dot3(r2p2, r2w2) > 0.0:
            arc, count, w1, w2 = ellipsoid_arc(r1, r2, a, vs, vs4, True, factor)
    return MANDATORY, r1 / factor, r2 / factor, arc / factor
