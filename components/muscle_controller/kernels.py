"""The controller's sample compiled (numba kernels): `sample` takes the packed inputs
(`controller.ANGLES` ...) to the low-passed rates, v of eq. 12, the feedforward torque of
eqs. 9-10, the body poses, the 15 muscle lines over their single and double cylinder
wraps and the maps of eq. 7 and 13 in one call; DAQP stays as it is; `resultant` takes its
activations to the forces, B f, W f and the correctly rounded |W_g f - tau|. The desired
motion and the scapula's are inputs (the MotionProfile FMU's).

The same arithmetic as the numpy reference (`controller.ComputedTorqueController` with
compiled False, `common.rigid_body`, `muscles.BodyPoses`, `muscles.line_path`, `wrapping`,
`static_optimization.residual_norm`), which stays the readable definition and the tests'
oracle; results agree to rounding (the small products are rounded as OpenBLAS rounds the
reference's, `blas_order`). `CompiledMuscles` packs the data set's lines once (points and
cylinders in their bodies' frames) and returns `muscles.MuscleGeometry` without the paths'
point lists (the paths stay in its arrays: `evaluate`, `paths`, `path_sizes`);
`CompiledFeedforward` packs the arm model (`common.arm_equations`) for the imported sets'
feedforward; `CompiledSample` holds one controller's packed model and sample arrays.
"""
from __future__ import annotations

import math

import numpy as np

from ..common import arm_equations
from ..common.arm_equations import (LINEAR_FORCE, LINEAR_MOMENT, LOADS_SIZE, SCAPULA_DERIVATIVES,
                                    SCAPULA_ORDER, SCAPULA_START, dynamics, humerus_in_scapula,
                                    matrix3, rotation_y)
from ..common.blas_order import column_major_product, dot_product, product, row_major_product
from ..common.jit import njit
from ..common.shoulder import T_FROM_DATA_THORAX, ShoulderGeometry, shoulder_data
from .controller import (ANGLE_RATES, ANGLES, CONTACT_FORCE, CONTACT_MOMENT, DESIRED_ACCELERATIONS,
                         DESIRED_ANGLES, DESIRED_RATES, EXTERNAL_FORCE, EXTERNAL_MOMENT,
                         HEAD_POSITION, HEAD_VELOCITY, SCAPULA_MOTION)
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


@njit(inline="always")
def store(rows, row, point):
    rows[row, 0], rows[row, 1], rows[row, 2] = point[0], point[1], point[2]


@njit(inline="always")
def row_point(rows, row):
    return (rows[row, 0], rows[row, 1], rows[row, 2])


@njit
def line_geometry(rotations, origins, point_body, point_local, point_count, obstacle_count,
                  obstacle_body, obstacle_centre, obstacle_frame, obstacle_radius, lengths,
                  applications, directions, paths, path_sizes):
    """`muscles.line_path` of every line: lengths, force application points, unit
    directions (towards the origin) and the paths' points (origin first), in S, into the
    output arrays."""
    placed = np.empty((point_count.max(), 3))
    bodies = np.empty(point_count.max() + 4, dtype=np.int64)
    inserted_points = np.empty((4, 3))
    inserted_bodies = np.zeros(4, dtype=np.int64)
    for line in range(point_count.size):
        path = paths[line]
        count = point_count[line]
        crossing = 0
        for i in range(count):
            body = point_body[line, i]
            if body != HUMERUS:
                crossing = i
            store(placed, i, transform(rotations[body], origins[body], point_local[line, i]))
        start, end = row_point(placed, crossing), row_point(placed, crossing + 1)
        centre_1 = centre_2 = start
        frame_1 = frame_2 = rotations[SCAPULA]
        if obstacle_count[line] >= 1:
            body = obstacle_body[line, 0]
            centre_1 = transform(rotations[body], origins[body], obstacle_centre[line, 0])
            frame_1 = product(obstacle_frame[line, 0], rotations[body].T)
        if obstacle_count[line] == 2:
            body = obstacle_body[line, 1]
            centre_2 = transform(rotations[body], origins[body], obstacle_centre[line, 1])
            frame_2 = product(obstacle_frame[line, 1], rotations[body].T)
        inserted = 0
        wrapped = norm(sub(end, start))
        if obstacle_count[line] == 1:
            active, entry, exit_, length = wrap_cylinder(start, end, centre_1, frame_1,
                                                         obstacle_radius[line, 0])
            if active:
                inserted = 2
                store(inserted_points, 0, entry)
                store(inserted_points, 1, exit_)
                inserted_bodies[0] = inserted_bodies[1] = obstacle_body[line, 0]
                wrapped = length
        elif obstacle_count[line] == 2:
            one, entry_1, exit_1, two, entry_2, exit_2, wrapped = wrap_double(
                start, end, centre_1, frame_1, obstacle_radius[line, 0], centre_2, frame_2,
                obstacle_radius[line, 1])
            if one:
                store(inserted_points, inserted, entry_1)
                store(inserted_points, inserted + 1, exit_1)
                inserted += 2
            if two:
                store(inserted_points, inserted, entry_2)
                store(inserted_points, inserted + 1, exit_2)
                inserted += 2
            if inserted == 4:
                inserted_bodies[0] = inserted_bodies[1] = obstacle_body[line, 0]
                inserted_bodies[2] = inserted_bodies[3] = obstacle_body[line, 1]
            elif inserted == 2:
                first_active = wrap_cylinder(start, end, centre_1, frame_1,
                                             obstacle_radius[line, 0])[0]
                body = obstacle_body[line, 0] if first_active else obstacle_body[line, 1]
                inserted_bodies[0] = inserted_bodies[1] = body
        before = after = 0.0
        for i in range(crossing):
            before += norm(sub(row_point(placed, i + 1), row_point(placed, i)))
        for i in range(crossing + 1, count - 1):
            after += norm(sub(row_point(placed, i + 1), row_point(placed, i)))
        lengths[line] = before + wrapped + after
        size = count + inserted
        for i in range(size):
            if i <= crossing:
                source, row, body = placed, i, point_body[line, i]
            elif i <= crossing + inserted:
                row = i - crossing - 1
                source, body = inserted_points, inserted_bodies[row]
            else:
                source, row, body = placed, i - inserted, point_body[line, i - inserted]
            for axis in range(3):
                path[i, axis] = source[row, axis]
            bodies[i] = body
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


# packed poses (`muscles.BodyPoses`): R_TS0, R_SH0, R_SJ, the data-set thorax axes in T,
# R_T,clavicle (row-major 3 x 3), the glenoid sphere centre o_J and the AC pivot in S, the
# pivot and SC in T
(SCAPULA_REST, HUMERUS_REST, JOINT_AXES, DATA_THORAX, CLAVICLE_REST, JOINT_ORIGIN, PIVOT_S,
 PIVOT_T, STERNOCLAVICULAR, POSE_SIZE) = 0, 9, 18, 27, 36, 45, 48, 51, 54, 57


def pack_poses(geometry: ShoulderGeometry) -> np.ndarray:
    """The geometry `muscles.BodyPoses` reads, as `body_poses`' pose array."""
    frames = shoulder_data()["frames"]
    pose = np.zeros(POSE_SIZE)
    for start, value in (
            (SCAPULA_REST, geometry.scapula_rest_in_thorax),
            (HUMERUS_REST, geometry.humerus_rest_in_scapula),
            (JOINT_AXES, geometry.joint_axes_in_scapula), (DATA_THORAX, T_FROM_DATA_THORAX),
            (CLAVICLE_REST, T_FROM_DATA_THORAX @ np.array(
                frames["rest_pose_R_thorax_from_clavicle"])),
            (JOINT_ORIGIN, geometry.joint_origin_in_scapula),
            (PIVOT_S, geometry.pivot_in_scapula), (PIVOT_T, geometry.pivot_in_thorax),
            (STERNOCLAVICULAR, T_FROM_DATA_THORAX @ np.array(
                frames["landmarks_thorax_m"]["SC"]))):
        pose[start:start + np.size(value)] = np.ravel(value)
    return pose


@njit
def body_poses(pose, upward_rotation, angles, translation):
    """`muscles.BodyPoses`: (rotations, origins) of the bodies in BODIES order and the head
    centre HH, in S; its products rounded as the reference's (`blas_order`)."""
    scapula = product(matrix3(pose, SCAPULA_REST), rotation_y(-upward_rotation))  # R_TS
    from_pivot = np.empty(3)                 # S's origin from the AC pivot, in S
    for k in range(3):
        from_pivot[k] = 0.0 - pose[PIVOT_S + k]
    swung = row_major_product(scapula, from_pivot)
    shifted = row_major_product(matrix3(pose, JOINT_AXES), translation)
    origin, head, to_sternoclavicular = np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):                       # S's origin in T, HH in S, SC from S's origin
        origin[k] = pose[PIVOT_T + k] + swung[k]
        head[k] = pose[JOINT_ORIGIN + k] + shifted[k]
        to_sternoclavicular[k] = pose[STERNOCLAVICULAR + k] - origin[k]
    thorax_to_s = scapula.T
    rotations = np.zeros((4, 3, 3))
    for k in range(3):
        rotations[SCAPULA, k, k] = 1.0
    rotations[HUMERUS] = humerus_in_scapula(matrix3(pose, HUMERUS_REST), angles)[1]
    rotations[THORAX] = product(thorax_to_s, matrix3(pose, DATA_THORAX))
    rotations[CLAVICLE] = product(thorax_to_s, matrix3(pose, CLAVICLE_REST))
    origins = np.zeros((4, 3))
    thorax_origin = column_major_product(thorax_to_s, origin)
    clavicle_origin = column_major_product(thorax_to_s, to_sternoclavicular)
    for k in range(3):
        origins[HUMERUS, k] = head[k]
        origins[THORAX, k] = -thorax_origin[k]
        origins[CLAVICLE, k] = clavicle_origin[k]
    return rotations, origins, head


@njit
def muscle_maps(pose, head, applications, directions, share, force_map, moment_map):
    """`muscles.muscle_geometry`'s maps of eq. 7 in J from the lines' application points
    and directions in S: (directions, moments per unit tension), B and W into `force_map`
    and `moment_map`."""
    to_joint = matrix3(pose, JOINT_AXES).T
    crossed = np.empty(applications.shape)
    for line in range(applications.shape[0]):
        lever = (applications[line, 0] - head[0], applications[line, 1] - head[1],
                 applications[line, 2] - head[2])
        direction = directions[line]
        crossed[line, 0] = lever[1] * direction[2] - lever[2] * direction[1]
        crossed[line, 1] = lever[2] * direction[0] - lever[0] * direction[2]
        crossed[line, 2] = lever[0] * direction[1] - lever[1] * direction[0]
    line_directions = product(to_joint, directions.T)
    line_moments = product(to_joint, crossed.T)
    force_map[:] = product(line_directions, share)
    moment_map[:] = product(line_moments, share)
    return line_directions, line_moments


class CompiledMuscles:
    """`muscles.muscle_geometry` for one geometry through `body_poses` and
    `line_geometry` (`evaluate`: the paths into `paths`, `path_sizes`)."""

    def __init__(self, geometry: ShoulderGeometry, share):
        self.geometry, self.share = geometry, np.ascontiguousarray(share, dtype=float)
        self.pose = pack_poses(geometry)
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
        self.lengths = np.zeros(count)
        self.applications, self.directions = np.zeros((count, 3)), np.zeros((count, 3))
        self.paths = np.zeros((count, most_points + 4, 3))
        self.path_sizes = np.zeros(count, dtype=np.int64)

    def lines(self) -> tuple:
        """The packed lines and the arrays `line_geometry` writes, in its order."""
        return (self.point_body, self.point_local, self.point_count, self.obstacle_count,
                self.obstacle_body, self.obstacle_centre, self.obstacle_frame,
                self.obstacle_radius, self.lengths, self.applications, self.directions,
                self.paths, self.path_sizes)

    def evaluate(self, upward_rotation, angles, translation):
        """Run `line_geometry` for a pose; the head centre in S."""
        return muscle_paths(self.pose, float(upward_rotation),
                            np.ascontiguousarray(angles, dtype=float),
                            np.ascontiguousarray(translation, dtype=float), *self.lines())

    def path_points(self, upward_rotation, angles, translation) -> list:
        """Every line's path (origin, via and tangent points, insertion) in S, as
        `muscles.LinePath.points` without the bodies."""
        self.evaluate(upward_rotation, angles, translation)
        return [self.paths[line, :size].copy() for line, size in enumerate(self.path_sizes)]

    def __call__(self, upward_rotation, angles, translation) -> MuscleGeometry:
        head = self.evaluate(upward_rotation, angles, translation)
        force_map, moment_map = (np.empty((3, self.share.shape[1])) for _ in range(2))
        directions, moments = muscle_maps(self.pose, head, self.applications, self.directions,
                                          self.share, force_map, moment_map)
        return MuscleGeometry(self.lengths.copy(), directions, moments, force_map,
                              moment_map, [])


@njit
def muscle_paths(pose, upward_rotation, angles, translation, point_body, point_local,
                 point_count, obstacle_count, obstacle_body, obstacle_centre, obstacle_frame,
                 obstacle_radius, lengths, applications, directions, paths, path_sizes):
    """`body_poses` then `line_geometry`; the head centre in S."""
    rotations, origins, head = body_poses(pose, upward_rotation, angles, translation)
    line_geometry(rotations, origins, point_body, point_local, point_count, obstacle_count,
                  obstacle_body, obstacle_centre, obstacle_frame, obstacle_radius, lengths,
                  applications, directions, paths, path_sizes)
    return head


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


@njit
def sample(model, pose, gains, inputs, time, filtered_rates, filter_weight, filtering,
           point_body, point_local, point_count, obstacle_count, obstacle_body,
           obstacle_centre, obstacle_frame, obstacle_radius, lengths, applications,
           directions, paths, path_sizes, share, max_force, torque, torque_map,
           constraint_map, force_map, moment_map):
    """One sample of `ComputedTorqueController.command` up to the static optimisation,
    from the packed `inputs` (`controller.ANGLES` ...): the low-passed rates (into
    `filtered_rates`; `filter_weight` = 1 - exp(-dt / T) when `filtering`, else the
    measured rates), v of eq. 12, the rotation torque of eqs. 9-10 (into `torque`), the
    muscle paths (into the line arrays) and the maps of eq. 7: B and W about HH in J
    (`force_map`, `moment_map`), W_g = E_T^T R_TJ W of eq. 13 (`torque_map`) and
    W_g diag(f_max), its map of the activations (`constraint_map`, DAQP's).
    `gains` = (2 lambda, lambda^2). Returns |q_r - q_rd|."""
    angles = inputs[ANGLES:ANGLES + 3]
    rates = inputs[ANGLE_RATES:ANGLE_RATES + 3]
    desired = inputs[DESIRED_ANGLES:DESIRED_ANGLES + 3]
    for k in range(3):
        if filtering:
            filtered_rates[k] = filtered_rates[k] + filter_weight * (rates[k]
                                                                     - filtered_rates[k])
        else:
            filtered_rates[k] = rates[k]
    command = np.empty(3)
    for k in range(3):                                                          # eq. 12
        command[k] = (inputs[DESIRED_ACCELERATIONS + k]
                      - gains[0] * (filtered_rates[k] - inputs[DESIRED_RATES + k])
                      - gains[1] * (angles[k] - desired[k]))
    # eqs. 9-10 (CompiledFeedforward.torque)
    model[SCAPULA_START] = time
    for k in range(SCAPULA_ORDER + 1):
        model[SCAPULA_DERIVATIVES + k] = inputs[SCAPULA_MOTION + k] if k < 3 else 0.0
    loads = np.zeros(LOADS_SIZE)
    for k in range(3):
        loads[LINEAR_FORCE + k] = inputs[CONTACT_FORCE + k] + inputs[EXTERNAL_FORCE + k]
        loads[LINEAR_MOMENT + k] = inputs[CONTACT_MOMENT + k] + inputs[EXTERNAL_MOMENT + k]
    state = np.empty(12)
    state[0:3], state[3:6] = angles, inputs[HEAD_POSITION:HEAD_POSITION + 3]
    state[6:9], state[9:12] = rates, inputs[HEAD_VELOCITY:HEAD_VELOCITY + 3]
    rotation_torque, rotation_map = feedforward(model, loads, time, state, command)
    torque[:] = rotation_torque
    # eq. 7 (CompiledMuscles)
    head = muscle_paths(pose, inputs[SCAPULA_MOTION], state[0:3], state[3:6], point_body,
                        point_local, point_count, obstacle_count, obstacle_body,
                        obstacle_centre, obstacle_frame, obstacle_radius, lengths,
                        applications, directions, paths, path_sizes)
    muscle_maps(pose, head, applications, directions, share, force_map, moment_map)
    torque_map[:] = product(rotation_map, moment_map)                           # eq. 13
    error = np.empty(3)
    for k in range(3):
        error[k] = angles[k] - desired[k]
    for row in range(3):
        for k in range(max_force.size):
            constraint_map[row, k] = torque_map[row, k] * max_force[k]
    return math.sqrt(dot_product(error, error))


@njit
def correctly_rounded_sum(values):
    """The sum of `values` rounded once (CPython's `math.fsum`, Shewchuk's partials with its
    half-even correction); finite values only."""
    partials = np.empty(values.size + 1)
    count = 0
    for value in values:
        x = value
        kept = 0
        for j in range(count):
            y = partials[j]
            if abs(x) < abs(y):
                x, y = y, x
            high = x + y
            low = y - (high - x)
            if low != 0.0:
                partials[kept] = low
                kept += 1
            x = high
        count = kept
        if x != 0.0:
            partials[count] = x
            count += 1
    if count == 0:
        return 0.0
    count -= 1
    high = partials[count]
    low = 0.0
    while count > 0:
        x = high
        count -= 1
        y = partials[count]
        high = x + y
        low = y - (high - x)
        if low != 0.0:
            break
    if count > 0 and ((low < 0.0 and partials[count - 1] < 0.0)
                      or (low > 0.0 and partials[count - 1] > 0.0)):
        y = low * 2.0
        x = high + y
        if y == x - high:
            high = x
    return high


@njit
def residual_norm(torque_map, forces, torque):
    """`static_optimization.residual_norm`: |W_g f - tau| from correctly rounded sums."""
    count = forces.size
    terms = np.empty(count + 1)
    squares = np.empty(torque.size)
    for row in range(torque.size):
        for k in range(count):
            terms[k] = torque_map[row, k] * forces[k]
        terms[count] = -torque[row]
        residual = correctly_rounded_sum(terms)
        squares[row] = residual * residual
    return math.sqrt(correctly_rounded_sum(squares))


@njit
def resultant(activations, max_force, force_map, moment_map, torque_map, torque, held):
    """The muscle forces f = a f_max of DAQP's activations, B f and W f (eq. 7) into
    `held` (the forces, then the force and the moment); returns |W_g f - tau|."""
    count = max_force.size
    forces = np.empty(count)
    for k in range(count):
        forces[k] = activations[k] * max_force[k]
    held[:count] = forces
    held[count:count + 3] = force_map @ forces
    held[count + 3:count + 6] = moment_map @ forces
    return residual_norm(torque_map, forces, torque)


class CompiledSample:
    """`ComputedTorqueController.command` of the default muscle set without the stability
    cone through `sample` (one call up to DAQP) and `resultant` (one after it)."""

    def __init__(self, settings, muscles: CompiledMuscles, max_force):
        self.model = arm_equations.pack(settings.geometry, settings.inertia)
        self.muscles, self.max_force = muscles, max_force
        self.gains = np.array([2.0 * settings.gain_lambda, settings.gain_lambda ** 2])
        count = muscles.share.shape[1]
        self.torque = np.zeros(3)
        self.torque_map, self.constraint_map, self.force_map, self.moment_map = (
            np.zeros((3, count)) for _ in range(4))
        self.held = np.zeros(count + 6)
        self.arguments = (*muscles.lines(), muscles.share, max_force, self.torque,
                          self.torque_map, self.constraint_map, self.force_map,
                          self.moment_map)

    def __call__(self, inputs, time, filtered_rates, filter_weight, filtering) -> float:
        """`sample` for the packed inputs at `time` (tracking error |q_r - q_rd|)."""
        return sample(self.model, self.muscles.pose, self.gains, inputs, time, filtered_rates,
                      filter_weight, filtering, *self.arguments)

    def resultant(self, activations) -> float:
        """`resultant` of DAQP's activations into `held` (f, B f, W f); |W_g f - tau|."""
        return resultant(activations, self.max_force, self.force_map, self.moment_map,
                         self.torque_map, self.torque, self.held)
