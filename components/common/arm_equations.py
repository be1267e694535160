"""The arm's equations of motion compiled (paper eqs. 1-4, 6): M, Q - h and the maps of
the contact wrench at (t, q, q'), shared by the arm's sub-steps and the controller's
feedforward (numba kernels).

The same arithmetic as the numpy reference (`rigid_body`, `shoulder`, `arm_dynamics.plant`),
which stays the readable definition and the tests' oracle: results agree to rounding. The
model is packed once into one float array (`pack`), with a slot for the scapula's motion
over the current step that the plant fills per step (`set_scapula`: the Taylor polynomial
of `arm_dynamics.plant.ScapulaMotion`), a step's loads into another (`pack_loads`).
"""
from __future__ import annotations

import math

import numpy as np

from .blas_order import column_major_product, dot_product, product, row_major_product
from .jit import njit

# packed model: R_TS0, R_SH0, R_SJ (row-major 3 x 3), o_J - AC (S), AC (T), upward axis (T),
# inertia, the scapula's motion over the step (its start t0, then beta^(0..6) at t0), flags
SCAPULA_REST, HUMERUS_REST, JOINT_AXES, LEVER, PIVOT, UPWARD = 0, 9, 18, 27, 30, 33
MASS, COM_DISTANCE, INERTIA, GRAVITY = 36, 37, 38, 41
SCAPULA_ORDER = 6                       # arm_dynamics.plant.SCAPULA_ORDER
SCAPULA_START, SCAPULA_DERIVATIVES, LOCKED = 42, 43, 43 + SCAPULA_ORDER + 1
MODEL_SIZE = LOCKED + 1
FACTORIALS = (1.0, 1.0, 2.0, 6.0, 24.0, 120.0, 720.0)
# packed loads: muscle F, M, contact F, M, K, D (row-major), r0, v0, coupled
(HELD_FORCE, HELD_MOMENT, LINEAR_FORCE, LINEAR_MOMENT, STIFFNESS, DAMPING, POINT, RATE,
 COUPLED, LOADS_SIZE) = 0, 3, 6, 9, 12, 21, 30, 33, 36, 37


def pack(geometry, inertia, translations_locked: bool = False) -> np.ndarray:
    """The arm model (`shoulder.ShoulderGeometry`, `rigid_body.ArmInertia`) as the kernels'
    model array, the scapula at rest."""
    model = np.zeros(MODEL_SIZE)
    model[SCAPULA_REST:SCAPULA_REST + 9] = geometry.scapula_rest_in_thorax.ravel()
    model[HUMERUS_REST:HUMERUS_REST + 9] = geometry.humerus_rest_in_scapula.ravel()
    model[JOINT_AXES:JOINT_AXES + 9] = geometry.joint_axes_in_scapula.ravel()
    model[LEVER:LEVER + 3] = geometry.joint_origin_from_pivot
    model[PIVOT:PIVOT + 3] = geometry.pivot_in_thorax
    model[UPWARD:UPWARD + 3] = geometry.upward_axis_in_thorax
    model[MASS], model[COM_DISTANCE] = inertia.mass, inertia.center_of_mass_distance
    model[INERTIA:INERTIA + 3], model[GRAVITY] = inertia.inertia, inertia.gravity
    model[LOCKED] = float(translations_locked)
    return model


def set_scapula(model, start, derivatives) -> None:
    """The scapula's motion from `start` on: beta and its derivatives 1..SCAPULA_ORDER there
    (`arm_dynamics.plant.ScapulaMotion`)."""
    model[SCAPULA_START] = start
    model[SCAPULA_DERIVATIVES:SCAPULA_DERIVATIVES + SCAPULA_ORDER + 1] = derivatives


def pack_loads(loads) -> np.ndarray:
    """`arm_dynamics.plant.StepLoads` as the kernels' loads array."""
    packed = np.empty(LOADS_SIZE)
    for start, value in ((HELD_FORCE, loads.held_force), (HELD_MOMENT, loads.held_moment),
                         (LINEAR_FORCE, loads.linear_force),
                         (LINEAR_MOMENT, loads.linear_moment),
                         (STIFFNESS, np.ravel(loads.stiffness)),
                         (DAMPING, np.ravel(loads.damping)),
                         (POINT, loads.head_position), (RATE, loads.head_velocity)):
        packed[start:start + len(value)] = value
    packed[COUPLED] = float(loads.coupled)
    return packed


@njit(inline="always")
def vector3(values, start):
    return np.array([values[start], values[start + 1], values[start + 2]])


@njit(inline="always")
def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit
def matrix3(values, start):
    """The row-major 3 x 3 matrix at values[start:start + 9]."""
    matrix = np.empty((3, 3))
    for k in range(9):
        matrix[k // 3, k % 3] = values[start + k]
    return matrix


@njit
def matrix_of(m00, m01, m02, m10, m11, m12, m20, m21, m22):
    """A 3 x 3 matrix from its entries by rows (a nested-list np.array costs ~0.15 us)."""
    matrix = np.empty((3, 3))
    matrix[0, 0], matrix[0, 1], matrix[0, 2] = m00, m01, m02
    matrix[1, 0], matrix[1, 1], matrix[1, 2] = m10, m11, m12
    matrix[2, 0], matrix[2, 1], matrix[2, 2] = m20, m21, m22
    return matrix


@njit
def skew(a):
    return matrix_of(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)


@njit
def rotation_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return matrix_of(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)


@njit
def rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return matrix_of(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)


@njit
def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return matrix_of(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


@njit
def scapula_motion(model, time):
    """`ScapulaMotion.at`: beta(t), beta', beta'' of the step's Taylor polynomial."""
    s = time - model[SCAPULA_START]
    beta = rate = acceleration = 0.0
    for k in range(SCAPULA_ORDER, -1, -1):
        beta = beta * s + model[SCAPULA_DERIVATIVES + k] / FACTORIALS[k]
    for k in range(SCAPULA_ORDER - 1, -1, -1):
        rate = rate * s + model[SCAPULA_DERIVATIVES + k + 1] / FACTORIALS[k]
    for k in range(SCAPULA_ORDER - 2, -1, -1):
        acceleration = acceleration * s + model[SCAPULA_DERIVATIVES + k + 2] / FACTORIALS[k]
    return beta, rate, acceleration


@njit
def humerus_in_scapula(humerus_rest, angles):
    """(R_y(-theta_1), R_SH) of the GH angles angles[0:3] (`rigid_body.humerus_orientation`)
    from the rest orientation R_SH0."""
    first = rotation_y(-angles[0])
    second = product(first, rotation_x(angles[1]))
    return first, product(product(second, humerus_rest), rotation_z(angles[2]))


@njit
def base_and_humerus(model, time, state):
    """The scapula's pose and motion and the humerus orientation in S
    (`rigid_body.base_motion`, `humerus_orientation`): R_TS, R_TJ, Omega, Omega', the lever
    o_J - AC, o_J', o_J'', u1, u2, u3 and R_SH."""
    beta, beta_rate, beta_acceleration = scapula_motion(model, time)
    scapula = product(matrix3(model, SCAPULA_REST), rotation_y(-beta))
    lever = row_major_product(scapula, vector3(model, LEVER))
    axis = vector3(model, UPWARD)
    omega_base, omega_base_dot = beta_rate * axis, beta_acceleration * axis
    origin_velocity = cross(omega_base, lever)
    joint = product(scapula, matrix3(model, JOINT_AXES))
    origin_acceleration = cross(omega_base_dot, lever) + cross(omega_base, origin_velocity)
    first, orientation_s = humerus_in_scapula(matrix3(model, HUMERUS_REST), state)
    u1 = np.array([0.0, -1.0, 0.0])
    u2 = row_major_product(first, np.array([1.0, 0.0, 0.0]))
    u3 = orientation_s[:, 2]
    return (scapula, joint, omega_base, omega_base_dot, lever, origin_velocity,
            origin_acceleration, u1, u2, u3, orientation_s)


@njit
def dynamics(model, loads, time, state):
    """M, Q (of the muscle and contact wrench of `loads`), h, the contact force, J_p, J_w
    and R_TJ at (t, y) (`rigid_body.arm_kinematics`, `equations_of_motion`,
    `generalized_force`), written as the reference is, its products summed in the order of
    its BLAS (`blas_order`: a last-bit difference in q'' grows along a closed-loop run)."""
    (scapula, joint, omega_base, omega_base_dot, _, _, origin_acceleration, u1, u2, u3,
     orientation_s) = base_and_humerus(model, time, state)
    # kinematics (rigid_body.arm_kinematics)
    columns = np.empty((3, 3))
    columns[0], columns[1], columns[2] = u1, u2, u3
    e_matrix = product(scapula, columns.T)
    r0, r1, r2 = state[6], state[7], state[8]
    relative_omega = row_major_product(scapula, r0 * u1 + r1 * u2 + r2 * u3)
    omega = omega_base + relative_omega
    relative_bias_s = r1 * cross(r0 * u1, u2) + r2 * cross(r0 * u1 + r1 * u2, u3)
    angular_bias = (omega_base_dot + cross(omega_base, relative_omega)
                    + row_major_product(scapula, relative_bias_s))
    position, velocity = vector3(state, 3), vector3(state, 9)
    head_offset = row_major_product(joint, position)
    head_rate = row_major_product(joint, velocity)
    head_bias = (origin_acceleration + cross(omega_base_dot, head_offset)
                 + cross(omega_base, cross(omega_base, head_offset))
                 + 2.0 * cross(omega_base, head_rate))
    humerus = product(scapula, orientation_s)
    com_offset = row_major_product(humerus, np.array([0.0, 0.0, -model[COM_DISTANCE]]))
    com_bias = head_bias + cross(angular_bias, com_offset) + cross(omega, cross(omega,
                                                                                com_offset))
    rotation_jacobian = np.zeros((3, 6))
    rotation_jacobian[:, :3] = e_matrix
    head_jacobian = np.zeros((3, 6))
    head_jacobian[:, 3:] = joint
    com_jacobian = head_jacobian - product(skew(com_offset), rotation_jacobian)
    # equations of motion (rigid_body.equations_of_motion)
    body_inertia = product(humerus * vector3(model, INERTIA), humerus.T)
    mass = model[MASS]
    com_jacobian_t, rotation_jacobian_t = com_jacobian.T, rotation_jacobian.T
    mass_matrix = mass * product(com_jacobian_t, com_jacobian) + \
        product(product(rotation_jacobian_t, body_inertia), rotation_jacobian)
    gravity = np.array([0.0, -model[GRAVITY], 0.0])
    bias = (mass * column_major_product(com_jacobian_t, com_bias - gravity)
            + column_major_product(rotation_jacobian_t, row_major_product(
                body_inertia, angular_bias) + cross(omega, row_major_product(body_inertia,
                                                                             omega))))
    # loads (plant.StepLoads.contact, generalized_force)
    force = vector3(loads, HELD_FORCE)
    moment = vector3(loads, HELD_MOMENT)
    contact_force = np.zeros(3)
    if model[LOCKED] == 0.0:
        held_force = vector3(loads, LINEAR_FORCE)
        contact_moment = vector3(loads, LINEAR_MOMENT)
        contact_force = held_force
        if loads[COUPLED] != 0.0:
            point = vector3(loads, POINT)
            contact_force = (held_force
                             + row_major_product(matrix3(loads, STIFFNESS), position - point)
                             + row_major_product(matrix3(loads, DAMPING),
                                                 velocity - vector3(loads, RATE)))
            contact_moment = (contact_moment + cross(point, held_force)
                              - cross(position, contact_force))
        force = force + contact_force
        moment = moment + contact_moment
    generalized = (column_major_product(head_jacobian.T, row_major_product(joint, force))
                   + column_major_product(rotation_jacobian_t,
                                          row_major_product(joint, moment)))
    return (mass_matrix, generalized, bias, contact_force, head_jacobian, rotation_jacobian,
            joint)


@njit
def equations(model, loads, time, state):
    """`ArmPlant.equations` and what the linearization needs: (M, Q - h, contact force,
    J_p, J_w, R_TJ)."""
    mass_matrix, generalized, bias, contact_force, head_jacobian, rotation_jacobian, joint = \
        dynamics(model, loads, time, state)
    return (mass_matrix, generalized - bias, contact_force, head_jacobian, rotation_jacobian,
            joint)


@njit
def outputs(model, time, state):
    """What the arm reports of a state (`rigid_body.arm_kinematics`, `mechanical_energy`):
    omega_rel in J, R_TH, kinetic and potential energy."""
    (scapula, joint, omega_base, _, lever, origin_velocity, _, u1, u2, u3,
     orientation_s) = base_and_humerus(model, time, state)
    r0, r1, r2 = state[6], state[7], state[8]
    relative_omega = row_major_product(scapula, r0 * u1 + r1 * u2 + r2 * u3)
    omega = omega_base + relative_omega
    head_offset = row_major_product(joint, vector3(state, 3))
    head_rate = row_major_product(joint, vector3(state, 9))
    head_position = (vector3(model, PIVOT) + lever) + head_offset
    head_velocity = (origin_velocity + cross(omega_base, head_offset)) + head_rate
    humerus = product(scapula, orientation_s)
    com_offset = row_major_product(humerus, np.array([0.0, 0.0, -model[COM_DISTANCE]]))
    com_velocity = head_velocity + cross(omega, com_offset)
    body_inertia = product(humerus * vector3(model, INERTIA), humerus.T)
    mass = model[MASS]
    kinetic = 0.5 * (dot_product(mass * com_velocity, com_velocity)
                     + dot_product(column_major_product(body_inertia.T, omega), omega))
    com = head_position + com_offset
    return (column_major_product(joint.T, relative_omega), humerus, kinetic,
            mass * model[GRAVITY] * com[1])
