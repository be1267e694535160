"""Compiled arm sub-steps: f(t, y), the contact linearization, RKF45 and the W-method
(paper eqs. 1-4, 6) as numba kernels, the whole adaptive integration of one step in one call.

The same arithmetic as the numpy reference (`common.rigid_body`, `common.shoulder`,
`plant.ArmPlant`, `integrator`), which stays the readable definition and the tests'
oracle: results agree to rounding (BLAS/LAPACK order). The model is packed once into one
float array (`pack`), the step's loads into another (`pack_loads`).
"""
from __future__ import annotations

import math

import numpy as np

from ..common.jit import njit
from ..common.small_algebra import add, combine, cross, mm, mmt, mtm, mtv, mv, mv3, scale, sub
from ..common.shoulder import (DE_GROOT_BRAND_SLOPE, INMAN, INMAN_REST, INMAN_ROUNDING,
                               INMAN_START)
from .integrator import (A, B4, B5, C, MAX_FACTOR, MIN_FACTOR, ROSENBROCK_D, ROSENBROCK_E32,
                         SAFETY, IntegrationError, IntegrationStats)

# packed model: R_TS0, R_SH0, R_SJ (row-major 3 x 3), o_J - AC (S), AC (T), upward axis (T),
# inertia, profile, flags
SCAPULA_REST, HUMERUS_REST, JOINT_AXES, LEVER, PIVOT, UPWARD = 0, 9, 18, 27, 30, 33
MASS, COM_DISTANCE, INERTIA, GRAVITY = 36, 37, 38, 41
FINAL_ELEVATION, DURATION, RHYTHM, START_TIME, SCAPULA_MOVES, LOCKED = 42, 43, 44, 45, 46, 47
MODEL_SIZE = 48
# packed loads: muscle F, M, contact F, M, K, D (row-major), r0, v0, coupled
(MUSCLE_FORCE, MUSCLE_MOMENT, CONTACT_FORCE, CONTACT_MOMENT, STIFFNESS, DAMPING, POINT, RATE,
 COUPLED, LOADS_SIZE) = 0, 3, 6, 9, 12, 21, 30, 33, 36, 37
STAGE_A = np.array([[A[i][j] if j < len(A[i]) else 0.0 for j in range(6)] for i in range(6)])
STAGE_C, WEIGHTS_4, WEIGHTS_ERROR = np.array(C), B4.copy(), B5 - B4
OK, NOT_FINITE, STEP_TOO_SMALL = 0, 1, 2


def pack(settings) -> np.ndarray:
    """The plant's settings (`plant.PlantSettings`) as the kernels' model array."""
    geometry, inertia, profile = settings.geometry, settings.inertia, settings.profile
    model = np.zeros(MODEL_SIZE)
    model[SCAPULA_REST:SCAPULA_REST + 9] = geometry.scapula_rest_in_thorax.ravel()
    model[HUMERUS_REST:HUMERUS_REST + 9] = geometry.humerus_rest_in_scapula.ravel()
    model[JOINT_AXES:JOINT_AXES + 9] = geometry.joint_axes_in_scapula.ravel()
    model[LEVER:LEVER + 3] = geometry.joint_origin_from_pivot
    model[PIVOT:PIVOT + 3] = geometry.pivot_in_thorax
    model[UPWARD:UPWARD + 3] = geometry.upward_axis_in_thorax
    model[MASS], model[COM_DISTANCE] = inertia.mass, inertia.center_of_mass_distance
    model[INERTIA:INERTIA + 3], model[GRAVITY] = inertia.inertia, inertia.gravity
    model[FINAL_ELEVATION], model[DURATION] = profile.final_elevation, profile.duration
    model[RHYTHM], model[START_TIME] = profile.rhythm, profile.start_time
    model[SCAPULA_MOVES] = float(settings.scapula_moves)
    model[LOCKED] = float(settings.translations_locked)
    return model


def pack_loads(loads) -> np.ndarray:
    """`plant.StepLoads` as the kernels' loads array."""
    packed = np.empty(LOADS_SIZE)
    for start, value in ((MUSCLE_FORCE, loads.muscle_force), (MUSCLE_MOMENT, loads.muscle_moment),
                         (CONTACT_FORCE, loads.contact_force),
                         (CONTACT_MOMENT, loads.contact_moment),
                         (STIFFNESS, np.ravel(loads.contact_stiffness)),
                         (DAMPING, np.ravel(loads.contact_damping)),
                         (POINT, loads.head_position), (RATE, loads.head_velocity)):
        packed[start:start + len(value)] = value
    packed[COUPLED] = float(loads.coupled)
    return packed


@njit(inline="always")
def vector3(values, start):
    return (values[start], values[start + 1], values[start + 2])


@njit
def matrix3(values, start):
    """The row-major 3 x 3 matrix at values[start:start + 9]."""
    matrix = np.empty((3, 3))
    for k in range(9):
        matrix[k // 3, k % 3] = values[start + k]
    return matrix


@njit
def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@njit
def rotation_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@njit
def rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@njit
def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@njit
def softplus(x):
    return x + math.log1p(math.exp(-x)) if x > 0.0 else math.log1p(math.exp(x))


@njit
def scapula_motion(model, time):
    """`AbductionProfile.scapula`: beta(t), beta', beta'' (0 when the scapula is fixed)."""
    if model[SCAPULA_MOVES] == 0.0:
        return 0.0, 0.0, 0.0
    duration = model[DURATION]
    tau = min(max((time - model[START_TIME]) / duration, 0.0), 1.0)
    shape = math.pow(tau, 3.0) * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
    rate = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / duration
    curvature = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration ** 2
    final = model[FINAL_ELEVATION]
    elevation, rate, curvature = final * shape, final * rate, final * curvature
    if model[RHYTHM] == INMAN:
        x = (elevation - INMAN_START) / INMAN_ROUNDING
        sigmoid = 1.0 / (1.0 + math.exp(-x)) if x > -700.0 else 0.0
        beta = INMAN_ROUNDING * (softplus(x) - INMAN_REST) / 3.0
        slope, bend = sigmoid / 3.0, sigmoid * (1.0 - sigmoid) / (3.0 * INMAN_ROUNDING)
    else:
        beta, slope, bend = DE_GROOT_BRAND_SLOPE * elevation, DE_GROOT_BRAND_SLOPE, 0.0
    return beta, slope * rate, bend * rate ** 2 + slope * curvature


@njit
def equations(model, loads, time, state):
    """`ArmPlant.equations` and what the linearization needs: (M, Q - h, contact force,
    J_p, J_w, R_TJ)."""
    beta, beta_rate, beta_acceleration = scapula_motion(model, time)
    # base motion (rigid_body.base_motion)
    scapula = mm(matrix3(model, SCAPULA_REST), rotation_y(-beta))
    lever = mv3(scapula, vector3(model, LEVER))
    axis = vector3(model, UPWARD)
    omega_base, omega_base_dot = scale(beta_rate, axis), scale(beta_acceleration, axis)
    origin_velocity = cross(omega_base, lever)
    joint = mm(scapula, matrix3(model, JOINT_AXES))
    origin_acceleration = add(cross(omega_base_dot, lever), cross(omega_base, origin_velocity))
    # humerus orientation (rigid_body.humerus_orientation)
    first = rotation_y(-state[0])
    second = mm(first, rotation_x(state[1]))
    orientation_s = mm(mm(second, matrix3(model, HUMERUS_REST)), rotation_z(state[2]))
    u1 = (0.0, -1.0, 0.0)
    u2 = (first[0, 0], first[1, 0], first[2, 0])
    u3 = (orientation_s[0, 2], orientation_s[1, 2], orientation_s[2, 2])
    # kinematics (rigid_body.arm_kinematics)
    columns = np.empty((3, 3))
    for i in range(3):
        columns[i, 0], columns[i, 1], columns[i, 2] = u1[i], u2[i], u3[i]
    e_matrix = mm(scapula, columns)
    r0, r1, r2 = state[6], state[7], state[8]
    relative_omega = mv3(scapula, add(add(scale(r0, u1), scale(r1, u2)), scale(r2, u3)))
    omega = add(omega_base, relative_omega)
    relative_bias_s = add(scale(r1, cross(scale(r0, u1), u2)),
                          scale(r2, cross(add(scale(r0, u1), scale(r1, u2)), u3)))
    angular_bias = add(add(omega_base_dot, cross(omega_base, relative_omega)),
                       mv3(scapula, relative_bias_s))
    position, velocity = vector3(state, 3), vector3(state, 9)
    head_offset = mv3(joint, position)
    head_rate = mv3(joint, velocity)
    head_bias = add(add(add(origin_acceleration, cross(omega_base_dot, head_offset)),
                        cross(omega_base, cross(omega_base, head_offset))),
                    scale(2.0, cross(omega_base, head_rate)))
    humerus = mm(scapula, orientation_s)
    com_offset = mv3(humerus, (0.0, 0.0, -model[COM_DISTANCE]))
    com_bias = add(add(head_bias, cross(angular_bias, com_offset)),
                   cross(omega, cross(omega, com_offset)))
    rotation_jacobian = np.zeros((3, 6))
    rotation_jacobian[:, :3] = e_matrix
    head_jacobian = np.zeros((3, 6))
    head_jacobian[:, 3:] = joint
    com_jacobian = combine(1.0, head_jacobian, -1.0, mm(skew(com_offset), rotation_jacobian))
    # equations of motion (rigid_body.equations_of_motion)
    scaled = np.empty((3, 3))
    for j in range(3):
        for i in range(3):
            scaled[i, j] = humerus[i, j] * model[INERTIA + j]
    body_inertia = mmt(scaled, humerus)
    mass = model[MASS]
    mass_matrix = combine(mass, mtm(com_jacobian, com_jacobian), 1.0,
                          mm(mtm(rotation_jacobian, body_inertia), rotation_jacobian))
    gravity = (0.0, -model[GRAVITY], 0.0)
    bias = combine(mass, mtv(com_jacobian, sub(com_bias, gravity)), 1.0,
                   mtv(rotation_jacobian, add(mv3(body_inertia, angular_bias),
                                              cross(omega, mv3(body_inertia, omega)))))
    # loads (plant.StepLoads.contact, generalized_force)
    force = vector3(loads, MUSCLE_FORCE)
    moment = vector3(loads, MUSCLE_MOMENT)
    contact_force = (0.0, 0.0, 0.0)
    if model[LOCKED] == 0.0:
        held_force = vector3(loads, CONTACT_FORCE)
        contact_moment = vector3(loads, CONTACT_MOMENT)
        contact_force = held_force
        if loads[COUPLED] != 0.0:
            point = vector3(loads, POINT)
            contact_force = add(add(held_force, mv3(matrix3(loads, STIFFNESS),
                                                    sub(position, point))),
                                mv3(matrix3(loads, DAMPING),
                                    sub(velocity, vector3(loads, RATE))))
            contact_moment = sub(add(contact_moment, cross(point, held_force)),
                                 cross(position, contact_force))
        force = add(force, contact_force)
        moment = add(moment, contact_moment)
    generalized = combine(1.0, mtv(head_jacobian, mv3(joint, force)), 1.0,
                          mtv(rotation_jacobian, mv3(joint, moment)))
    return (mass_matrix, combine(1.0, generalized, -1.0, bias), contact_force, head_jacobian,
            rotation_jacobian, joint)


@njit
def accelerations(model, mass_matrix, rhs):
    """`rigid_body.solve_accelerations`."""
    if model[LOCKED] != 0.0:
        acceleration = np.zeros(6)
        acceleration[:3] = np.linalg.solve(mass_matrix[:3, :3].copy(), rhs[:3].copy())
        return acceleration
    return np.linalg.solve(mass_matrix, rhs)


@njit
def derivative(model, loads, time, state):
    """f(t, y) = (q', q'') (`ArmPlant.derivative`)."""
    mass_matrix, rhs, _, _, _, _ = equations(model, loads, time, state)
    result = np.empty(12)
    result[:6] = state[6:]
    result[6:] = accelerations(model, mass_matrix, rhs)
    return result


@njit
def linearization(model, loads, time, state):
    """(f, J) with J of the contact part (`ArmPlant.linearization`)."""
    jacobian = np.zeros((12, 12))
    for k in range(6):
        jacobian[k, 6 + k] = 1.0
    result = np.empty(12)
    result[:6] = state[6:]
    mass_matrix, rhs, contact_force, head_jacobian, rotation_jacobian, joint = equations(
        model, loads, time, state)
    if loads[COUPLED] == 0.0 or model[LOCKED] != 0.0:
        result[6:] = accelerations(model, mass_matrix, rhs)
        return result, jacobian
    moment_map = mtm(rotation_jacobian, joint)
    force_map = combine(1.0, mtm(head_jacobian, joint), -1.0,
                        mm(moment_map, skew(vector3(state, 3))))
    columns = np.empty((6, 7))
    columns[:, 0] = rhs
    columns[:, 1:4] = combine(1.0, mm(force_map, matrix3(loads, STIFFNESS)), 1.0,
                              mm(moment_map, skew(contact_force)))
    columns[:, 4:7] = mm(force_map, matrix3(loads, DAMPING))
    solved = np.linalg.solve(mass_matrix, columns)
    jacobian[6:, 3:6] = solved[:, 1:4]
    jacobian[6:, 9:12] = solved[:, 4:7]
    result[6:] = solved[:, 0]
    return result, jacobian


@njit
def rosenbrock_step(model, loads, time, state, step):
    """`integrator.Rosenbrock23.__call__`: (candidate, error estimate); W^-1 by LAPACK's
    gesv on the identity, as numpy's inv."""
    f0, jacobian = linearization(model, loads, time, state)
    identity = np.eye(12)
    iteration = np.linalg.solve(combine(1.0, identity, -(step * ROSENBROCK_D), jacobian),
                                identity)
    k1 = mv(iteration, f0)
    f1 = derivative(model, loads, time + 0.5 * step, combine(1.0, state, 0.5 * step, k1))
    k2 = combine(1.0, mv(iteration, combine(1.0, f1, -1.0, k1)), 1.0, k1)
    candidate = combine(1.0, state, step, k2)
    f2 = derivative(model, loads, time + step, candidate)
    right = np.empty(12)
    error = np.empty(12)
    for k in range(12):
        right[k] = f2[k] - ROSENBROCK_E32 * (k2[k] - f1[k]) - 2.0 * (k1[k] - f0[k])
    k3 = mv(iteration, right)
    for k in range(12):
        error[k] = (step / 6.0) * (k1[k] - 2.0 * k2[k] + k3[k])
    return candidate, error


@njit
def rkf45_step(model, loads, time, state, step):
    """`integrator.rkf45_step`: (4th-order state, error estimate)."""
    stages = np.empty((6, 12))
    for i in range(6):
        increment = state.copy()
        for j in range(i):
            for k in range(12):
                increment[k] += step * STAGE_A[i, j] * stages[j, k]
        stages[i] = derivative(model, loads, time + STAGE_C[i] * step, increment)
    return (combine(1.0, state, step, mtv(stages, WEIGHTS_4)),
            combine(step, mtv(stages, WEIGHTS_ERROR), 0.0, state))


@njit
def integrate(model, loads, rosenbrock, time, state, end_time, step, relative_tolerance,
              absolute_tolerance, max_step, min_step):
    """`integrator.integrate` of the arm: (state, next step, accepted, rejected, status,
    time and step of a failure)."""
    step = min(step, max_step)
    exponent = -1.0 / 3.0 if rosenbrock else -1.0 / 5.0
    accepted = rejected = 0
    while time < end_time:
        last = end_time - time <= step * (1.0 + 1e-12)
        trial = end_time - time if last else step
        if rosenbrock:
            candidate, error = rosenbrock_step(model, loads, time, state, trial)
        else:
            candidate, error = rkf45_step(model, loads, time, state, trial)
        total = 0.0
        for k in range(state.size):
            tolerance = absolute_tolerance + relative_tolerance * max(abs(state[k]),
                                                                      abs(candidate[k]))
            total += (error[k] / tolerance) ** 2
        norm = math.sqrt(total / state.size)
        if not math.isfinite(norm):
            return state, step, accepted, rejected, NOT_FINITE, time, step
        factor = MAX_FACTOR if norm == 0.0 else min(MAX_FACTOR, max(MIN_FACTOR,
                                                                    SAFETY * norm ** exponent))
        if norm <= 1.0:
            time = end_time if last else time + trial
            state = candidate
            accepted += 1
            if not last or factor < 1.0:
                step = min(trial * factor, max_step)
        else:
            rejected += 1
            step = trial * factor
            if step < min_step:
                return state, step, accepted, rejected, STEP_TOO_SMALL, time, step
    return state, step, accepted, rejected, OK, time, step


def advance(model, loads, rosenbrock, time, state, end_time, step, relative_tolerance,
            absolute_tolerance, max_step, stats: IntegrationStats, min_step=1e-12):
    """`integrator.integrate` through the kernel: (state at end_time, next sub-step);
    IntegrationError with the reference's messages."""
    state, step, accepted, rejected, status, failed_at, failed_step = integrate(
        model, loads, rosenbrock, time, np.asarray(state, dtype=float), end_time, step,
        relative_tolerance, absolute_tolerance, max_step, min_step)
    stats.accepted += accepted
    stats.rejected += rejected
    if status == NOT_FINITE:
        raise IntegrationError(f"non-finite state at t = {failed_at:.9g} s")
    if status == STEP_TOO_SMALL:
        raise IntegrationError(f"step size {failed_step:.3g} s below minimum at "
                               f"t = {failed_at:.9g} s")
    return state, step
