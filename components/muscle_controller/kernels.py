"""The controller's sample compiled: feedforward torque (eqs. 9-10) and the muscle paths
(eq. 7: body poses, the 15 lines over their single and double cylinder wraps, the lines of
action), numba kernels; DAQP stays as it is. The desired motion and the scapula's are
inputs (the MotionProfile FMU's).

The same arithmetic as the numpy reference (`common.rigid_body`, `muscles.BodyPoses`,
`muscles.line_path`, `wrapping`), which stays the
readable definition and the tests' oracle; results agree to rounding. `CompiledMuscles`
packs the data set's lines once (points and cylinders in their bodies' frames) and returns
`muscles.MuscleGeometry` without the paths' point lists (the controller needs only the
maps); `CompiledFeedforward` packs the arm model (`common.arm_equations`).
"""
from __future__ import annotations

import math

import numpy as np

from ..common import arm_equations
from ..common.arm_equations import LINEAR_FORCE, LINEAR_MOMENT, LOADS_SIZE, dynamics
from ..common.jit import njit
from ..common.rigid_body import humerus_orientation
from ..common.shoulder import T_FROM_DATA_THORAX, ShoulderGeometry, shoulder_data
from .muscles import MuscleGeometry, muscle_lines
from .wrapping import ALIGNED_STEPS, EXTRAPOLATED_RATIO, MAX_WRAP_ARC

BODIES = ("scapula", "humerus", "thorax", "clavicle")
SCAPULA, HUMERUS, THORAX, CLAVICLE = range(4)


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
def transform(rotation, origin, local):
    """origin + rotation @ local (tuples out)."""
    return (origin[0] + (rotation[0, 0] * local[0] + rotation[0, 1] * local[1]
                         + rotation[0, 2] * local[2]),
            origin[1] + (rotation[1, 0] * local[0] + rotation[1, 1] * local[1]
                         + rotation[1, 2] * local[2]),
            origin[2] + (rotation[2, 0] * local[0] + rotation[2, 1] * local[1]
                         + rotation[2, 2] * local[2]))


@njit
def wrap_cylinder(start, end, centre, frame, signed_radius):
    """`wrapping.wrap_cylinder`: (active, entry, exit, length); frame rows e1, e2, axis."""
    radius = abs(signed_radius)
    sense = 1.0 if signed_radius > 0 else -1.0
    rp = sub(start, centre)
    rs = sub(end, centre)
    px = rp[0] * frame[0, 0] + rp[1] * frame[0, 1] + rp[2] * frame[0, 2]
    py = sense * (rp[0] * frame[1, 0] + rp[1] * frame[1, 1] + rp[2] * frame[1, 2])
    sx = rs[0] * frame[0, 0] + rs[1] * frame[0, 1] + rs[2] * frame[0, 2]
    sy = sense * (rs[0] * frame[1, 0] + rs[1] * frame[1, 1] + rs[2] * frame[1, 2])
    zp = rp[0] * frame[2, 0] + rp[1] * frame[2, 1] + rp[2] * frame[2, 2]
    zs = rs[0] * frame[2, 0] + rs[1] * frame[2, 1] + rs[2] * frame[2, 2]
    straight = math.sqrt((end[0] - start[0]) ** 2 + (end[1] - start[1]) ** 2
                         + (end[2] - start[2]) ** 2)
    dp, ds = math.hypot(px, py), math.hypot(sx, sy)
    chord_x, chord_y = sx - px, sy - py
    chord_length = math.hypot(chord_x, chord_y)
    if dp <= radius or ds <= radius or chord_length == 0.0:
        return False, start, end, straight
    left = (chord_x * (-py) - chord_y * (-px)) / chord_length
    if left >= radius:
        return False, start, end, straight
    angle_q = math.atan2(py, px) + math.acos(radius / dp)
    angle_t = math.atan2(sy, sx) - math.acos(radius / ds)
    arc = (angle_t - angle_q) % (2.0 * math.pi)
    if arc > MAX_WRAP_ARC:
        return False, start, end, straight
    tangent_p = math.sqrt(dp * dp - radius * radius)
    tangent_s = math.sqrt(ds * ds - radius * radius)
    planar = tangent_p + radius * arc + tangent_s
    z_q = zp + (zs - zp) * tangent_p / planar
    z_t = zp + (zs - zp) * (tangent_p + radius * arc) / planar
    entry = surface_point(centre, frame, radius, sense, angle_q, z_q)
    exit_ = surface_point(centre, frame, radius, sense, angle_t, z_t)
    return True, entry, exit_, math.hypot(planar, zs - zp)


@njit(inline="always")
def surface_point(centre, frame, radius, sense, angle, height):
    x, y = radius * math.cos(angle), sense * radius * math.sin(angle)
    return (centre[0] + x * frame[0, 0] + y * frame[1, 0] + height * frame[2, 0],
            centre[1] + x * frame[0, 1] + y * frame[1, 1] + height * frame[2, 1],
            centre[2] + x * frame[0, 2] + y * frame[1, 2] + height * frame[2, 2])


@njit
def wrap_double(start, end, centre_1, frame_1, radius_1, centre_2, frame_2, radius_2,
                tolerance=1e-13, iterations=200):
    """`wrapping.wrap_double`: (active 1, entry 1, exit 1, active 2, entry 2, exit 2,
    length)."""
    entry_second = end
    last_step = (0.0, 0.0, 0.0)
    have_last = False
    for _ in range(iterations):
        one_active, _, one_exit, _ = wrap_cylinder(start, entry_second, centre_1, frame_1,
                                                   radius_1)
        exit_first = one_exit if one_active else start
        two_active, two_entry, _, _ = wrap_cylinder(exit_first, end, centre_2, frame_2,
                                                    radius_2)
        new_entry = two_entry if two_active else end
        step = sub(new_entry, entry_second)
        moved = math.sqrt(dot(step, step))
        entry_second = new_entry
        if moved < tolerance:
            break
        keep = True
        if have_last:
            ratio = dot(step, last_step) / dot(last_step, last_step)
            aligned = ratio * math.sqrt(dot(last_step, last_step)) / moved
            if 0.0 < ratio < EXTRAPOLATED_RATIO and aligned > ALIGNED_STEPS:
                factor = ratio / (1.0 - ratio)
                entry_second = (new_entry[0] + factor * step[0],
                                new_entry[1] + factor * step[1],
                                new_entry[2] + factor * step[2])
                keep = False
        last_step, have_last = step, keep
    one_active, one_entry, one_exit, one_length = wrap_cylinder(start, entry_second, centre_1,
                                                                frame_1, radius_1)
    exit_first = one_exit if one_active else start
    two_active, two_entry, two_exit, two_length = wrap_cylinder(exit_first, end, centre_2,
                                                                frame_2, radius_2)
    if one_active and two_active:
        length = one_length + two_length - norm(sub(two_entry, one_exit))
    elif one_active:
        length = one_length
    else:
        length = two_length
    return one_active, one_entry, one_exit, two_active, two_entry, two_exit, length


@njit
def line_geometry(rotations, origins, point_body, point_local, point_count, obstacle_count,
                  obstacle_body, obstacle_centre, obstacle_frame, obstacle_radius, lengths,
                  applications, directions, paths, path_sizes):
    """`muscles.line_path` of every line: lengths, force application points, unit
    directions (towards the origin) and the paths' points (origin first), in S, into the
    output arrays."""
    bodies = np.empty(point_count.max() + 4, dtype=np.int64)
    for line in range(point_count.size):
        path = paths[line]
        count = point_count[line]
        crossing = 0
        for i in range(count):
            if point_body[line, i] != HUMERUS:
                crossing = i
        placed = [transform(rotations[point_body[line, i]], origins[point_body[line, i]],
                            point_local[line, i]) for i in range(count)]
        start, end = placed[crossing], placed[crossing + 1]
        centres, frames = [], []
        for k in range(obstacle_count[line]):
            body = obstacle_body[line, k]
            centres.append(transform(rotations[body], origins[body], obstacle_centre[line, k]))
            frames.append(obstacle_frame[line, k] @ rotations[body].T)
        inserted = 0
        inserted_points = [start, start, start, start]
        inserted_bodies = [0, 0, 0, 0]
        wrapped = norm(sub(end, start))
        if obstacle_count[line] == 1:
            active, entry, exit_, length = wrap_cylinder(start, end, centres[0], frames[0],
                                                         obstacle_radius[line, 0])
            if active:
                inserted = 2
                inserted_points[0], inserted_points[1] = entry, exit_
                inserted_bodies[0] = inserted_bodies[1] = obstacle_body[line, 0]
                wrapped = length
        elif obstacle_count[line] == 2:
            one, entry_1, exit_1, two, entry_2, exit_2, wrapped = wrap_double(
                start, end, centres[0], frames[0], obstacle_radius[line, 0], centres[1],
                frames[1], obstacle_radius[line, 1])
            if one:
                inserted_points[inserted], inserted_points[inserted + 1] = entry_1, exit_1
                inserted += 2
            if two:
                inserted_points[inserted], inserted_points[inserted + 1] = entry_2, exit_2
                inserted += 2
            if inserted == 4:
                inserted_bodies = [obstacle_body[line, 0], obstacle_body[line, 0],
                                   obstacle_body[line, 1], obstacle_body[line, 1]]
            elif inserted == 2:
                first_active = wrap_cylinder(start, end, centres[0], frames[0],
                                             obstacle_radius[line, 0])[0]
                body = obstacle_body[line, 0] if first_active else obstacle_body[line, 1]
                inserted_bodies = [body, body, body, body]
        before = after = 0.0
        for i in range(crossing):
            before += norm(sub(placed[i + 1], placed[i]))
        for i in range(crossing + 1, count - 1):
            after += norm(sub(placed[i + 1], placed[i]))
        lengths[line] = before + wrapped + after
        size = 0
        for i in range(crossing + 1 + inserted + count - crossing - 1):
            if i <= crossing:
                point, body = placed[i], point_body[line, i]
            elif i <= crossing + inserted:
                point, body = inserted_points[i - crossing - 1], inserted_bodies[i - crossing - 1]
            else:
                point, body = placed[i - inserted], point_body[line, i - inserted]
            path[size, 0], path[size, 1], path[size, 2] = point
            bodies[size] = body
            size += 1
        path_sizes[line] = size
        first = 0
        while bodies[first] != HUMERUS:
            first += 1
        towards = (path[first - 1, 0] - path[first, 0], path[first - 1, 1] - path[first, 1],
                   path[first - 1, 2] - path[first, 2])
        distance = norm(towards)
        for axis in range(3):
            applications[line, axis] = path[first, axis]
            directions[line, axis] = towards[axis] / distance


class CompiledMuscles:
    """`muscles.muscle_geometry` for one geometry through `line_geometry`."""

    def __init__(self, geometry: ShoulderGeometry, share):
        self.geometry, self.share = geometry, np.asarray(share, dtype=float)
        lines = muscle_lines()
        count = len(lines)
        most_points = max(len(line.points) for line in lines)
        self.point_count = np.array([len(line.points) for line in lines])
        self.point_body = np.zeros((count, most_points), dtype=np.int64)
        self.point_local = np.zeros((count, most_points, 3))
        self.obstacle_count = np.array([len(line.obstacles) for line in lines])
        self.obstacle_body = np.zeros((count, 2), dtype=np.int64)
        self.obstacle_centre = np.zeros((count, 2, 3))
        self.obstacle_frame = np.zeros((count, 2, 3, 3))
        self.obstacle_radius = np.zeros((count, 2))
        for i, line in enumerate(lines):
            for j, (body, local) in enumerate(line.points):
                self.point_body[i, j], self.point_local[i, j] = BODIES.index(body), local
            for k, (_, body, cylinder) in enumerate(line.obstacles):
                self.obstacle_body[i, k] = BODIES.index(body)
                self.obstacle_centre[i, k] = cylinder.centre
                self.obstacle_frame[i, k] = cylinder.frame
                self.obstacle_radius[i, k] = cylinder.radius
        frames = shoulder_data()["frames"]
        self.sternoclavicular = T_FROM_DATA_THORAX @ np.array(
            frames["landmarks_thorax_m"]["SC"])
        self.clavicle = T_FROM_DATA_THORAX @ np.array(frames["rest_pose_R_thorax_from_clavicle"])
        self.lengths = np.zeros(count)
        self.applications, self.directions = np.zeros((count, 3)), np.zeros((count, 3))
        self.paths = np.zeros((count, most_points + 4, 3))
        self.path_sizes = np.zeros(count, dtype=np.int64)

    def poses(self, upward_rotation, angles, translation):
        """(rotations, origins, head) of `muscles.BodyPoses`, bodies in BODIES order."""
        geometry = self.geometry
        scapula = geometry.scapula_orientation(upward_rotation)
        origin = geometry.scapula_point_in_thorax(np.zeros(3), upward_rotation)
        head = (geometry.joint_origin_in_scapula
                + geometry.joint_axes_in_scapula @ np.asarray(translation, dtype=float))
        thorax_to_s = scapula.T
        rotations = np.array([np.eye(3), humerus_orientation(geometry, angles)[0],
                              thorax_to_s @ T_FROM_DATA_THORAX, thorax_to_s @ self.clavicle])
        origins = np.array([np.zeros(3), head, -thorax_to_s @ origin,
                            thorax_to_s @ (self.sternoclavicular - origin)])
        return rotations, origins, head

    def evaluate(self, upward_rotation, angles, translation):
        """Run `line_geometry` for a pose; the head centre in S."""
        rotations, origins, head = self.poses(upward_rotation, angles, translation)
        line_geometry(rotations, origins, self.point_body, self.point_local, self.point_count,
                      self.obstacle_count, self.obstacle_body, self.obstacle_centre,
                      self.obstacle_frame, self.obstacle_radius, self.lengths,
                      self.applications, self.directions, self.paths, self.path_sizes)
        return head

    def path_points(self, upward_rotation, angles, translation) -> list:
        """Every line's path (origin, via and tangent points, insertion) in S, as
        `muscles.LinePath.points` without the bodies."""
        self.evaluate(upward_rotation, angles, translation)
        return [self.paths[line, :size].copy() for line, size in enumerate(self.path_sizes)]

    def __call__(self, upward_rotation, angles, translation) -> MuscleGeometry:
        head = self.evaluate(upward_rotation, angles, translation)
        to_joint = self.geometry.joint_axes_in_scapula.T
        directions = to_joint @ self.directions.T
        moments = to_joint @ np.cross(self.applications - head, self.directions).T
        return MuscleGeometry(self.lengths.copy(), directions, moments,
                              directions @ self.share, moments @ self.share, [])


@njit
def feedforward(model, loads, time, state, command):
    """Eqs. 9-10: tau_r = [M (v, 0) + h - Q_contact]_r for the command v and the rotation
    map E_T^T R_TJ (the contact wrench in `loads`, no muscle load, the scapula's motion
    in `model`)."""
    mass_matrix, contact, bias, _, _, rotation_jacobian, joint = dynamics(model, loads, time,
                                                                          state)
    acceleration = np.zeros(6)
    acceleration[:3] = command
    torque = (mass_matrix @ acceleration + bias - contact)[:3]
    rotation_map = np.ascontiguousarray(rotation_jacobian[:, :3]).T @ joint
    return torque, rotation_map


class CompiledFeedforward:
    """The feedforward of `ComputedTorqueController.command` for one arm model, through
    `feedforward`."""

    def __init__(self, settings):
        self.model = arm_equations.pack(settings.geometry, settings.inertia)
        self.loads = np.zeros(LOADS_SIZE)

    def torque(self, time, q, q_rate, contact_force, contact_moment, command, scapula):
        """(rotation torque of eqs. 9-10, E_T^T R_TJ) with the scapula's (beta, beta',
        beta'') at `time`."""
        self.loads[LINEAR_FORCE:LINEAR_FORCE + 3] = contact_force
        self.loads[LINEAR_MOMENT:LINEAR_MOMENT + 3] = contact_moment
        arm_equations.set_scapula(self.model, time, (*scapula, *(0.0,) * (
            arm_equations.SCAPULA_ORDER - 2)))
        return feedforward(self.model, self.loads, time, np.concatenate([q, q_rate]),
                           np.asarray(command, dtype=float))
