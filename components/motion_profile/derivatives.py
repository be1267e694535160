"""Time derivatives up to SCAPULA_ORDER (6) of the paper's motion: the quintic elevation
profile, the scapulohumeral rhythm beta(HT), and their composition by Faa di Bruno's
formula.

The values of order 0-2 are those of `common.shoulder` (imported, not copied), so that the
outputs equal what the arm and the controller computed themselves; orders 3-6 are new: the
arm expands beta(t) to 6th order over a communication step (order 4 left 7.5e-7 rad/s2 in
beta'' over 5-ms steps at the Inman rhythm's rounded corner, order 6 leaves 1.2e-10).
"""
from __future__ import annotations

import math

from numpy.polynomial import polynomial

from ..common.shoulder import (DE_GROOT_BRAND, INMAN, INMAN_ROUNDING, INMAN_START,
                               AbductionProfile, scapula_rotation)

SCAPULA_ORDER = 6
FACTORIALS = tuple(float(math.factorial(k)) for k in range(SCAPULA_ORDER + 1))
QUINTIC = (0.0, 0.0, 0.0, 10.0, -15.0, 6.0)          # s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5


def horner(coefficients, x: float) -> float:
    """A polynomial (coefficients ascending) at x."""
    value = 0.0
    for coefficient in reversed(coefficients):
        value = value * x + coefficient
    return value


def _derivative_polynomials(start, step, count) -> tuple:
    polynomials, current = [], start
    for _ in range(count):
        polynomials.append(tuple(float(c) for c in current))
        current = step(current)
    return tuple(polynomials)


# d^m sigma / dx^m (m = 0..5) as polynomials in sigma, for the logistic sigma(x):
# d/dx P(sigma) = P'(sigma) sigma (1 - sigma)
LOGISTIC = _derivative_polynomials((0.0, 1.0), lambda p: polynomial.polymul(
    polynomial.polyder(p), (0.0, 1.0, -1.0)), SCAPULA_ORDER)
# s^(k)(tau), k = 3..6
QUINTIC_DERIVATIVES = _derivative_polynomials(polynomial.polyder(QUINTIC, 3), lambda p: (
    polynomial.polyder(p) if len(p) > 1 else (0.0,)), SCAPULA_ORDER - 2)


def rhythm_derivatives(elevation: float, rhythm: int) -> tuple:
    """beta and its derivatives 1..SCAPULA_ORDER with respect to HT. INMAN: beta =
    w (softplus(x) - softplus(x0)) / 3, x = (HT - 30 deg) / w, so d^k beta / dHT^k =
    sigma^(k-1)(x) w^(1-k) / 3 with sigma the logistic function (sigma / 3,
    sigma (1 - sigma) / (3 w), ...); DE_GROOT_BRAND is linear. Orders 0-2 are
    `scapula_rotation`'s."""
    beta, slope, bend = scapula_rotation(elevation, rhythm)
    if rhythm == DE_GROOT_BRAND:
        return (beta, slope, bend) + (0.0,) * (SCAPULA_ORDER - 2)
    assert rhythm == INMAN                    # scapula_rotation refused any other
    x = (elevation - INMAN_START) / INMAN_ROUNDING
    sigma = 1.0 / (1.0 + math.exp(-x)) if x > -700.0 else 0.0
    return (beta, slope, bend) + tuple(
        horner(LOGISTIC[order - 1], sigma) / (3.0 * INMAN_ROUNDING ** (order - 1))
        for order in range(3, SCAPULA_ORDER + 1))


def elevation_derivatives(profile: AbductionProfile, time: float) -> tuple:
    """HT and its time derivatives 1..SCAPULA_ORDER of the quintic profile HT_f s(tau):
    HT^(k) = HT_f s^(k)(tau) / T^k inside the motion (t_start <= t < t_start + T), 0 at
    rest; orders 0-2 are `AbductionProfile.elevation`'s. The jerk jumps at both ends; the
    value given there is the one after the instant (right-continuous), which is what a
    Taylor expansion over the step that starts there needs."""
    elevation, rate, curvature = profile.elevation(time)
    tau = (time - profile.start_time) / profile.duration
    if not 0.0 <= tau < 1.0:
        return (elevation, rate, curvature) + (0.0,) * (SCAPULA_ORDER - 2)
    return (elevation, rate, curvature) + tuple(
        profile.final_elevation * horner(shape, tau) / profile.duration ** order
        for order, shape in enumerate(QUINTIC_DERIVATIVES, start=3))


def compose(outer: tuple, inner: tuple) -> tuple:
    """Derivatives of f(g(t)) up to the order of `inner` (Faa di Bruno's formula, summed as
    truncated Taylor series: f(g(t0 + s)) = sum_k f^(k)(g0) / k! (g(t0 + s) - g0)^k), from f
    and its derivatives at g(t0) (`outer`) and g and its time derivatives (`inner`):
    f1 g1, f2 g1^2 + f1 g2, f3 g1^3 + 3 f2 g1 g2 + f1 g3, ..."""
    order = len(inner) - 1
    step = [0.0] + [inner[j] / FACTORIALS[j] for j in range(1, order + 1)]   # g - g0
    power, series = [1.0] + [0.0] * order, [0.0] * (order + 1)
    for k in range(1, order + 1):
        power = [sum(power[i] * step[n - i] for i in range(n)) for n in range(order + 1)]
        weight = outer[k] / FACTORIALS[k]
        for n in range(k, order + 1):
            series[n] += weight * power[n]
    return (outer[0],) + tuple(series[n] * FACTORIALS[n] for n in range(1, order + 1))
