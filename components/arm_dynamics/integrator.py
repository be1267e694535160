"""Adaptive one-step integrators for the arm: explicit RKF45 (the paper's, §2.4) and the
linearly implicit Rosenbrock 2(3) W-method (Shampine & Reichelt 1997, MATLAB's ode23s).

Both advance exactly to a communication point with error-controlled sub-steps. RKF45 does
not use local extrapolation: the 4th-order solution is propagated and the 5th-order one
estimates its error, as in Fehlberg's original pairing the paper cites. Its step is bounded
by stability on the head's stiff normal mode on the cartilage (eigenvalue ~ -1.7e3 1/s:
h < ~1.8 ms); the W-method is L-stable and second order for any approximate Jacobian, so
a Jacobian of the stiff (contact) part alone lets the accuracy set the step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Fehlberg 4(5) tableau
C = (0.0, 1 / 4, 3 / 8, 12 / 13, 1.0, 1 / 2)
A = ((),
     (1 / 4,),
     (3 / 32, 9 / 32),
     (1932 / 2197, -7200 / 2197, 7296 / 2197),
     (439 / 216, -8.0, 3680 / 513, -845 / 4104),
     (-8 / 27, 2.0, -3544 / 2565, 1859 / 4104, -11 / 40))
B4 = np.array([25 / 216, 0.0, 1408 / 2565, 2197 / 4104, -1 / 5, 0.0])
B5 = np.array([16 / 135, 0.0, 6656 / 12825, 28561 / 56430, -9 / 50, 2 / 55])
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 5.0

# Rosenbrock 2(3) (Shampine & Reichelt 1997, §4.1)
ROSENBROCK_D = 1.0 / (2.0 + math.sqrt(2.0))
ROSENBROCK_E32 = 6.0 + math.sqrt(2.0)


class IntegrationError(RuntimeError):
    """The step size fell below its minimum or the state became non-finite."""


@dataclass
class IntegrationStats:
    accepted: int = 0
    rejected: int = 0


def rkf45_step(derivative, time, state, step):
    """One Fehlberg step: (4th-order state, error estimate)."""
    stages = np.empty((6, state.size))
    for i in range(6):
        increment = state.copy()
        for j, coefficient in enumerate(A[i]):
            increment += step * coefficient * stages[j]
        stages[i] = derivative(time + C[i] * step, increment)
    fourth = state + step * (B4 @ stages)
    return fourth, step * ((B5 - B4) @ stages)


class Rkf45:
    """Fehlberg 4(5); the error estimate is O(h^5)."""

    error_exponent = 1.0 / 5.0

    def __init__(self, derivative):
        self.derivative = derivative

    def __call__(self, time, state, step):
        return rkf45_step(self.derivative, time, state, step)


class Rosenbrock23:
    """Rosenbrock 2(3) W-method: with W = I - h d J,

        W k1 = f(t, y),  W (k2 - k1) = f(t + h/2, y + h/2 k1) - k1,  y1 = y + h k2,
        W k3 = f(t + h, y1) - e32 (k2 - f1) - 2 (k1 - f0),  error = h/6 (k1 - 2 k2 + k3).

    Second order for any J (a W-method). The time derivative of f is taken as 0 (J of the
    autonomous system in (t, y) with a zero time column): right where the stiff part has
    no explicit time dependence, as the arm's (the contact is a function of r and r'); a
    stiff forcing lambda g(t) would cut the step. `linearization(t, y)` gives
    (f, J) at the start of a sub-step, `derivative(t, y)` f at the two other stages."""

    error_exponent = 1.0 / 3.0

    def __init__(self, derivative, linearization):
        self.derivative, self.linearization = derivative, linearization

    def __call__(self, time, state, step):
        f0, jacobian = self.linearization(time, state)
        iteration = np.linalg.inv(np.eye(state.size) - (step * ROSENBROCK_D) * jacobian)
        k1 = iteration @ f0
        f1 = self.derivative(time + 0.5 * step, state + (0.5 * step) * k1)
        k2 = iteration @ (f1 - k1) + k1
        candidate = state + step * k2
        f2 = self.derivative(time + step, candidate)
        k3 = iteration @ (f2 - ROSENBROCK_E32 * (k2 - f1) - 2.0 * (k1 - f0))
        return candidate, (step / 6.0) * (k1 - 2.0 * k2 + k3)


def integrate(method, time, state, end_time, step, relative_tolerance, absolute_tolerance,
              max_step, stats: IntegrationStats, min_step=1e-12):
    """Advance `state` from `time` to exactly `end_time` with adaptive sub-steps of
    `method` (Rkf45 or Rosenbrock23).

    Returns (state at end_time, proposed next sub-step). `step` is the first trial size.
    """
    state = np.asarray(state, dtype=float)
    step = min(step, max_step)
    exponent = -method.error_exponent
    while time < end_time:
        last = end_time - time <= step * (1.0 + 1e-12)
        trial = end_time - time if last else step
        candidate, error = method(time, state, trial)
        scale = absolute_tolerance + relative_tolerance * np.maximum(np.abs(state),
                                                                     np.abs(candidate))
        norm = float(np.sqrt(np.mean((error / scale) ** 2)))
        if not np.isfinite(norm):
            raise IntegrationError(f"non-finite state at t = {time:.9g} s")
        factor = MAX_FACTOR if norm == 0.0 else min(MAX_FACTOR, max(MIN_FACTOR,
                                                                    SAFETY * norm ** exponent))
        if norm <= 1.0:
            time = end_time if last else time + trial
            state = candidate
            stats.accepted += 1
            if not last or factor < 1.0:
                step = min(trial * factor, max_step)
        else:
            stats.rejected += 1
            step = trial * factor
            if step < min_step:
                raise IntegrationError(f"step size {step:.3g} s below minimum at t = {time:.9g} s")
    return state, step
