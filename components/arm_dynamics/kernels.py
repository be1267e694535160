"""The arm's right-hand side (paper eqs. 1-4, 6) as numba kernels: a step's loads from the
FMU's load slots, f(t, y) = (q', q''), the contact part of its Jacobian for the W-method
and the 3-DOF joint reaction. The equations of motion are `common.arm_equations` (shared
with the controller's feedforward); the integrators that step them are `integrator`.
"""
from __future__ import annotations

import numpy as np

from ..common.arm_equations import (ANGLE_RATES, COUPLED, DAMPING, GRAVITY, HELD_FORCE,
                                    HELD_MOMENT, LINEAR_FORCE, LINEAR_MOMENT, LOADS_SIZE,
                                    LOCKED, MASS, POINT, POSITION, RATE, STATE_SIZE,
                                    STIFFNESS, VELOCITY, cross, dynamics, kinematics, layout,
                                    mat_mul, mat_vec, matrix3, skew, transpose_mul,
                                    transpose_vec, vector3)
from ..common.jit import njit

# one load slot of the FMU (load_<k>_*): F0, M0, K, D (row-major), r0, v0, all in J
(SLOT_FORCE, SLOT_MOMENT, SLOT_STIFFNESS, SLOT_DAMPING, SLOT_POINT, SLOT_RATE,
 SLOT_SIZE) = layout(3, 3, 9, 9, 3, 3)
DEGREES_OF_FREEDOM = ANGLE_RATES              # q = y[:ANGLE_RATES], q's fields as y's
# the right-hand sides of `rates`' solve: Q - h, then the columns of d/dr and d/dr'
RIGHT_HAND_SIDE, BY_POSITION, BY_VELOCITY, SOLVED_COLUMNS = layout(1, 3, 3)


@njit
def step_loads(rows, state, point_from_inputs):
    """The loads array of a step from the load slots' inputs (`rows`, one per slot). A slot
    without Jacobians is held (unconnected: all zero). The linearised ones, each a force
    through the glenoid centre, add up to one such force linear in (r, r') about the first
    one's (r0, v0):

        F0 = sum_k F0_k + K_k (r0 - r0_k) + D_k (v0 - v0_k),   K = sum_k K_k,  D = sum_k D_k,
        M0 + r0 x F0 = sum_k M0_k + r0_k x F0_k,

    with (r0_k, v0_k) the slot's inputs (`point_from_inputs`) or the arm's state at the
    step's start."""
    loads = np.zeros(LOADS_SIZE)
    linear = 0
    for k in range(rows.shape[0]):
        row = rows[k]
        if not row[:SLOT_POINT].any():                         # unconnected
            continue
        force, moment = row[SLOT_FORCE:SLOT_FORCE + 3], row[SLOT_MOMENT:SLOT_MOMENT + 3]
        if not row[SLOT_STIFFNESS:SLOT_POINT].any():
            loads[HELD_FORCE:HELD_FORCE + 3] += force
            loads[HELD_MOMENT:HELD_MOMENT + 3] += moment
            continue
        if point_from_inputs[k]:
            point, rate = row[SLOT_POINT:SLOT_POINT + 3], row[SLOT_RATE:SLOT_RATE + 3]
        else:
            point, rate = state[POSITION:POSITION + 3], state[VELOCITY:VELOCITY + 3]
        if linear == 0:
            loads[POINT:POINT + 3], loads[RATE:RATE + 3] = point, rate
        loads[LINEAR_FORCE:LINEAR_FORCE + 3] += (
            force + mat_vec(matrix3(row, SLOT_STIFFNESS), loads[POINT:POINT + 3] - point)
            + mat_vec(matrix3(row, SLOT_DAMPING), loads[RATE:RATE + 3] - rate))
        loads[LINEAR_MOMENT:LINEAR_MOMENT + 3] += moment + cross(point, force)
        loads[STIFFNESS:STIFFNESS + 9] += row[SLOT_STIFFNESS:SLOT_STIFFNESS + 9]
        loads[DAMPING:DAMPING + 9] += row[SLOT_DAMPING:SLOT_DAMPING + 9]
        linear += 1
    loads[LINEAR_MOMENT:LINEAR_MOMENT + 3] -= cross(vector3(loads, POINT),
                                                    vector3(loads, LINEAR_FORCE))
    loads[COUPLED] = 1.0 if linear else 0.0
    return loads


@njit
def solve(model, mass_matrix, columns):
    """X of M X = columns (6 x n); with the translations locked the rotational block only
    (eq. 9), the translational rows 0."""
    if model[LOCKED] != 0.0:
        solved = np.zeros_like(columns)
        solved[:POSITION] = np.linalg.solve(mass_matrix[:POSITION, :POSITION].copy(),
                                            columns[:POSITION].copy())
        return solved
    return np.linalg.solve(mass_matrix, columns)


@njit(signature_or_function="(float64[::1], float64[::1], float64, float64[::1], boolean)")
def rates(model, loads, time, state, with_jacobian):
    """f(t, y) = (q', q'') with M q'' = Q - h (eq. 6) and, `with_jacobian` (for the
    W-method), J = df/dy of its contact part (the stiff part): with the force map
    G = J_p^T R_TJ - J_w^T R_TJ [r]x of a force through the glenoid centre and F the
    linearised force,

        d(q'')/dr = M^-1 (G K + J_w^T R_TJ [F]x),   d(q'')/dr' = M^-1 G D,

    the derivatives of M, h and the held wrench left out (not stiff); else J = 0."""
    jacobian = np.zeros((STATE_SIZE, STATE_SIZE))
    mass_matrix, generalized, bias, force, head_jacobian, rotation_jacobian, joint = dynamics(
        model, loads, time, state)
    coupled = with_jacobian and loads[COUPLED] != 0.0 and model[LOCKED] == 0.0
    # Q - h, and the Jacobian's columns if coupled
    columns = np.zeros((DEGREES_OF_FREEDOM, SOLVED_COLUMNS if coupled else BY_POSITION))
    columns[:, RIGHT_HAND_SIDE] = generalized - bias
    if coupled:
        moment_map = transpose_mul(rotation_jacobian, joint)
        force_map = transpose_mul(head_jacobian, joint) - mat_mul(
            moment_map, skew(vector3(state, POSITION)))
        columns[:, BY_POSITION:BY_VELOCITY] = (mat_mul(force_map, matrix3(loads, STIFFNESS))
                                               + mat_mul(moment_map, skew(force)))
        columns[:, BY_VELOCITY:] = mat_mul(force_map, matrix3(loads, DAMPING))
    solved = solve(model, mass_matrix, columns)
    if with_jacobian:
        for k in range(DEGREES_OF_FREEDOM):
            jacobian[k, ANGLE_RATES + k] = 1.0
    if coupled:
        jacobian[ANGLE_RATES:, POSITION:POSITION + 3] = solved[:, BY_POSITION:BY_VELOCITY]
        jacobian[ANGLE_RATES:, VELOCITY:VELOCITY + 3] = solved[:, BY_VELOCITY:]
    result = np.empty(STATE_SIZE)
    result[:ANGLE_RATES] = state[ANGLE_RATES:]
    result[ANGLE_RATES:] = solved[:, RIGHT_HAND_SIDE]
    return result, jacobian


def derivative(model, loads, time, state):
    """f(t, y) (`rates`; its signature explicit, so that the flag is not a constant of its
    own specialisation)."""
    return rates(model, loads, float(time), np.array(state, dtype=float), False)[0]


def linearization(model, loads, time, state):
    """(f, J of its contact part) at (t, y) (`rates`)."""
    return rates(model, loads, float(time), np.array(state, dtype=float), True)


@njit
def joint_reaction(model, loads, time, state):
    """The force (in J) the socket exerts at HH to keep the locked head seated (3-DOF mode,
    docs/arm_dynamics.md §5): Newton's law at the COM, m (a_c - g) = F_held + F_reaction,
    a_c = J_c q'' + b_c."""
    acceleration = rates(model, loads, time, state, False)[0][ANGLE_RATES:]
    (joint, _, _, _, _, _, _, _, _, _, com_jacobian, _, com_bias) = kinematics(model, time,
                                                                               state)
    com_acceleration = mat_vec(com_jacobian, acceleration) + com_bias
    com_acceleration[1] += model[GRAVITY]
    return transpose_vec(joint, model[MASS] * com_acceleration) - vector3(loads, HELD_FORCE)
