"""Compiled arm sub-steps: f(t, y), the contact linearization, RKF45 and the W-method
(paper eqs. 1-4, 6) as numba kernels, the whole adaptive integration of one step in one call.

The same arithmetic as the numpy reference (`plant.ArmPlant`, `integrator`), which stays
the readable definition and the tests' oracle: results agree to rounding. The equations of
motion are `common.arm_equations` (shared with the controller's feedforward).
"""
from __future__ import annotations

import math

import numpy as np

from ..common import arm_equations
from ..common.arm_equations import (COUPLED, DAMPING, HELD_FORCE, HELD_MOMENT, LINEAR_FORCE,
                                    LINEAR_MOMENT, LOADS_SIZE, LOCKED, POINT, RATE, STIFFNESS,
                                    cross, equations, matrix3, skew, vector3)
from ..common.arm_equations import pack_loads  # noqa: F401 - the plant's and tests' entry
from ..common.blas_order import product, row_major_product
from ..common.jit import njit
from .integrator import (A, B4, B5, C, MAX_FACTOR, MIN_FACTOR, ROSENBROCK_D, ROSENBROCK_E32,
                         SAFETY, IntegrationError, IntegrationStats)

STAGE_A = np.array([[A[i][j] if j < len(A[i]) else 0.0 for j in range(6)] for i in range(6)])
STAGE_C, WEIGHTS_4, WEIGHTS_ERROR = np.array(C), B4.copy(), B5 - B4
OK, NOT_FINITE, STEP_TOO_SMALL = 0, 1, 2


def pack(settings) -> np.ndarray:
    """The plant's settings (`plant.PlantSettings`) as the kernels' model array."""
    return arm_equations.pack(settings.geometry, settings.inertia,
                              settings.translations_locked)


def set_scapula(model, motion) -> None:
    """The scapula's motion (`plant.ScapulaMotion`) into the model array."""
    arm_equations.set_scapula(model, motion.start, motion.derivatives)


@njit
def step_loads(rows, state, point_from_inputs):
    """`fmu.ArmDynamics.loads`, `plant.StepLoads.combine` and `pack_loads` in one: the loads
    array of a step from the load slots' inputs (`rows`, one per slot: F, M, K, D row-major,
    r0, v0); a slot all zero is unconnected, one with K or D nonzero is linearised about
    its r0, v0 (`point_from_inputs`) or the arm's state at the step's start."""
    packed = np.zeros(LOADS_SIZE)
    linear = 0
    for k in range(rows.shape[0]):
        row = rows[k]
        if not row[:24].any():
            continue
        if not row[6:24].any():                                     # held
            for a in range(3):
                packed[HELD_FORCE + a] += row[a]
                packed[HELD_MOMENT + a] += row[3 + a]
            continue
        point = row[24:27] if point_from_inputs[k] else state[3:6]
        rate = row[27:30] if point_from_inputs[k] else state[9:12]
        if linear == 0:                        # the first linearised load, as it is
            packed[LINEAR_FORCE:LINEAR_FORCE + 3] = row[0:3]
            packed[LINEAR_MOMENT:LINEAR_MOMENT + 3] = row[3:6]
            packed[STIFFNESS:STIFFNESS + 18] = row[6:24]
            packed[POINT:POINT + 3], packed[RATE:RATE + 3] = point, rate
        else:       # moved to the first one's (r0, v0), as a force through the glenoid centre
            if linear == 1:            # M0 + r0 x F0 of the first, in `combine`'s order
                first_moment = vector3(packed, LINEAR_MOMENT) + cross(
                    vector3(packed, POINT), vector3(packed, LINEAR_FORCE))
                packed[LINEAR_MOMENT:LINEAR_MOMENT + 3] = first_moment
            reference_point, reference_rate = vector3(packed, POINT), vector3(packed, RATE)
            force = row[0:3] + row_major_product(matrix3(row, 6), reference_point - point) + \
                row_major_product(matrix3(row, 15), reference_rate - rate)
            for a in range(3):
                packed[LINEAR_FORCE + a] += force[a]
            packed[LINEAR_MOMENT:LINEAR_MOMENT + 3] += row[3:6] + cross(point, row[0:3])
            packed[STIFFNESS:STIFFNESS + 18] += row[6:24]
        linear += 1
    if linear > 1:
        packed[LINEAR_MOMENT:LINEAR_MOMENT + 3] -= cross(vector3(packed, POINT),
                                                          vector3(packed, LINEAR_FORCE))
    packed[COUPLED] = 1.0 if packed[STIFFNESS:STIFFNESS + 18].any() else 0.0
    return packed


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
    moment_map = product(rotation_jacobian.T, joint)
    force_map = product(head_jacobian.T, joint) - product(moment_map, skew(vector3(state, 3)))
    columns = np.empty((6, 7))
    columns[:, 0] = rhs
    columns[:, 1:4] = (product(force_map, matrix3(loads, STIFFNESS))
                       + product(moment_map, skew(contact_force)))
    columns[:, 4:7] = product(force_map, matrix3(loads, DAMPING))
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
    iteration = np.linalg.solve(identity - (step * ROSENBROCK_D) * jacobian, identity)
    k1 = iteration @ f0
    f1 = derivative(model, loads, time + 0.5 * step, state + (0.5 * step) * k1)
    k2 = iteration @ (f1 - k1) + k1
    candidate = state + step * k2
    f2 = derivative(model, loads, time + step, candidate)
    k3 = iteration @ (f2 - ROSENBROCK_E32 * (k2 - f1) - 2.0 * (k1 - f0))
    return candidate, (step / 6.0) * (k1 - 2.0 * k2 + k3)


@njit
def rkf45_step(model, loads, time, state, step):
    """`integrator.rkf45_step`: (4th-order state, error estimate)."""
    stages = np.empty((6, 12))
    for i in range(6):
        increment = state.copy()
        for j in range(i):
            increment += step * STAGE_A[i, j] * stages[j]
        stages[i] = derivative(model, loads, time + STAGE_C[i] * step, increment)
    return state + step * (WEIGHTS_4 @ stages), step * (WEIGHTS_ERROR @ stages)


@njit
def numpy_mean(values):
    """np.mean of a 1-D array as numpy sums it (pairwise: 8 partial sums from 8 elements
    on, then the rest in order), so that the step sizes match the reference's bits."""
    n = values.size
    if n < 8:
        total = 0.0
        for k in range(n):
            total += values[k]
        return total / n
    partial = values[:8].copy()
    k = 8
    while k < n - n % 8:
        for j in range(8):
            partial[j] += values[k + j]
        k += 8
    total = ((partial[0] + partial[1]) + (partial[2] + partial[3])) + \
        ((partial[4] + partial[5]) + (partial[6] + partial[7]))
    while k < n:
        total += values[k]
        k += 1
    return total / n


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
        scale = absolute_tolerance + relative_tolerance * np.maximum(np.abs(state),
                                                                     np.abs(candidate))
        norm = math.sqrt(numpy_mean((error / scale) ** 2))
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
