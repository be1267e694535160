"""Embedded Runge-Kutta-Fehlberg 4(5) with adaptive sub-steps (paper §2.4, Dormand 1996).

Local extrapolation is not used: the 4th-order solution is propagated and the 5th-order one
estimates its error, as in Fehlberg's original pairing the paper cites.
"""
from __future__ import annotations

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


def integrate(derivative, time, state, end_time, step, relative_tolerance, absolute_tolerance,
              max_step, stats: IntegrationStats, min_step=1e-12):
    """Advance `state` from `time` to exactly `end_time` with adaptive Fehlberg sub-steps.

    Returns (state at end_time, proposed next sub-step). `step` is the first trial size.
    """
    state = np.asarray(state, dtype=float)
    step = min(step, max_step)
    while time < end_time:
        last = end_time - time <= step * (1.0 + 1e-12)
        trial = end_time - time if last else step
        candidate, error = rkf45_step(derivative, time, state, trial)
        scale = absolute_tolerance + relative_tolerance * np.maximum(np.abs(state),
                                                                     np.abs(candidate))
        norm = float(np.sqrt(np.mean((error / scale) ** 2)))
        if not np.isfinite(norm):
            raise IntegrationError(f"non-finite state at t = {time:.9g} s")
        factor = MAX_FACTOR if norm == 0.0 else min(MAX_FACTOR, max(MIN_FACTOR,
                                                                    SAFETY * norm ** -0.2))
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
