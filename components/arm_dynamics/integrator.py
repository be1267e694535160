"""Adaptive one-step integrators of the arm (numba kernels): explicit RKF45 (the paper's,
§2.4) and the linearly implicit Rosenbrock 2(3) W-method (Shampine & Reichelt 1997,
MATLAB's ode23s), the whole adaptive integration of one communication step in one call.

Both advance exactly to a communication point with error-controlled sub-steps. RKF45 does
not use local extrapolation: the 4th-order solution is propagated and the 5th-order one
estimates its error, as in Fehlberg's original pairing the paper cites. Its step is bounded
by stability on the head's stiff normal mode on the cartilage (eigenvalue ~ -1.7e3 1/s:
h < ~1.8 ms); the W-method is L-stable and second order for any approximate Jacobian, so
a Jacobian of the stiff (contact) part alone (`kernels.rates`) lets the accuracy
set the step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.arm_equations import mat_vec, transpose_vec
from ..common.jit import njit
from .kernels import rates

# Fehlberg 4(5): nodes C, stages A (row i: the weights of stages 0..i-1), weights B4, B5
C = np.array([0.0, 1 / 4, 3 / 8, 12 / 13, 1.0, 1 / 2])
A = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
              [1 / 4, 0.0, 0.0, 0.0, 0.0],
              [3 / 32, 9 / 32, 0.0, 0.0, 0.0],
              [1932 / 2197, -7200 / 2197, 7296 / 2197, 0.0, 0.0],
              [439 / 216, -8.0, 3680 / 513, -845 / 4104, 0.0],
              [-8 / 27, 2.0, -3544 / 2565, 1859 / 4104, -11 / 40]])
B4 = np.array([25 / 216, 0.0, 1408 / 2565, 2197 / 4104, -1 / 5, 0.0])
B5 = np.array([16 / 135, 0.0, 6656 / 12825, 28561 / 56430, -9 / 50, 2 / 55])
ERROR_WEIGHTS = B5 - B4
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 5.0
# Rosenbrock 2(3) (Shampine & Reichelt 1997, §4.1)
ROSENBROCK_D = 1.0 / (2.0 + math.sqrt(2.0))
ROSENBROCK_E32 = 6.0 + math.sqrt(2.0)
OK, NOT_FINITE, STEP_TOO_SMALL = 0, 1, 2


class IntegrationError(RuntimeError):
    """The step size fell below its minimum or the state became non-finite."""


@dataclass
class IntegrationStats:
    accepted: int = 0
    rejected: int = 0


# the steps inlined into `integrate` (small; their own compiled copies would re-optimise
# all of `rates` below them once more)
@njit(inline="always")
def rkf45_step(model, loads, time, state, step):
    """One Fehlberg step: (4th-order state, error estimate, O(h^5))."""
    stages = np.empty((6, state.size))
    for i in range(6):
        increment = state.copy()
        for j in range(i):
            increment += (step * A[i, j]) * stages[j]
        stages[i] = rates(model, loads, time + C[i] * step, increment, False)[0]
    return (state + step * transpose_vec(stages, B4),
            step * transpose_vec(stages, ERROR_WEIGHTS))


@njit(inline="always")
def rosenbrock_step(model, loads, time, state, step):
    """One Rosenbrock 2(3) W-method step: with W = I - h d J,

        W k1 = f(t, y),  W (k2 - k1) = f(t + h/2, y + h/2 k1) - k1,  y1 = y + h k2,
        W k3 = f(t + h, y1) - e32 (k2 - f1) - 2 (k1 - f0),  error = h/6 (k1 - 2 k2 + k3).

    Second order for any J (a W-method). The time derivative of f is taken as 0: right
    where the stiff part has no explicit time dependence, as the arm's (the contact is a
    function of r and r'). (candidate, error estimate)."""
    f0, jacobian = rates(model, loads, time, state, True)
    identity = np.eye(state.size)
    iteration = np.linalg.solve(identity - (step * ROSENBROCK_D) * jacobian, identity)
    k1 = mat_vec(iteration, f0)
    f1 = rates(model, loads, time + 0.5 * step, state + (0.5 * step) * k1, False)[0]
    k2 = mat_vec(iteration, f1 - k1) + k1
    candidate = state + step * k2
    f2 = rates(model, loads, time + step, candidate, False)[0]
    k3 = mat_vec(iteration, f2 - ROSENBROCK_E32 * (k2 - f1) - 2.0 * (k1 - f0))
    return candidate, (step / 6.0) * (k1 - 2.0 * k2 + k3)


@njit
def integrate(model, loads, rosenbrock, time, state, end_time, step, relative_tolerance,
              absolute_tolerance, max_step, min_step):
    """Advance `state` from `time` to exactly `end_time` with adaptive sub-steps (the
    W-method if `rosenbrock`, else RKF45; `step` the first trial): (state, next step,
    accepted, rejected, status, time and step of a failure). The error norm is the RMS of
    error / (atol + rtol max(|y|, |y_new|)); a step is accepted at norm <= 1 and the next
    one scaled by SAFETY norm^(-1/(p+1)), within [MIN_FACTOR, MAX_FACTOR]."""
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
        norm = math.sqrt(np.mean((error / scale) ** 2))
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
    """`integrate` from Python: (state at end_time, next sub-step), the counts added to
    `stats`; IntegrationError if it fails."""
    state, step, accepted, rejected, status, failed_at, failed_step = integrate(
        model, loads, bool(rosenbrock), float(time), np.array(state, dtype=float),
        float(end_time), float(step), float(relative_tolerance), float(absolute_tolerance),
        float(max_step), float(min_step))
    stats.accepted += accepted
    stats.rejected += rejected
    if status == NOT_FINITE:
        raise IntegrationError(f"non-finite state at t = {failed_at:.9g} s")
    if status == STEP_TOO_SMALL:
        raise IntegrationError(f"step size {failed_step:.3g} s below minimum at "
                               f"t = {failed_at:.9g} s")
    return state, step
