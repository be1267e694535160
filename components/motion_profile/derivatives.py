"""Time derivatives up to the 4th order of the paper's motion: the quintic elevation profile,
the scapulohumeral rhythm beta(HT), and their composition by Faa di Bruno's formula.

The values of order 0-2 are those of `common.shoulder` (imported, not copied), so that the
outputs equal what the arm and the controller computed themselves; orders 3 and 4 (jerk and
snap) are new: the arm expands beta(t) to 4th order over a communication step.
"""
from __future__ import annotations

import math

from ..common.shoulder import (DE_GROOT_BRAND, INMAN, INMAN_ROUNDING, INMAN_START,
                               AbductionProfile, scapula_rotation)


def rhythm_derivatives(elevation: float, rhythm: int) -> tuple:
    """(beta, beta', beta'', beta''', beta'''') of the rhythm with respect to HT [rad, -,
    1/rad, 1/rad2, 1/rad3]. INMAN: beta = w (softplus(x) - softplus(x0)) / 3, x = (HT -
    30 deg) / w, whose derivatives are sigma / 3, sigma (1 - sigma) / (3 w),
    sigma (1 - sigma) (1 - 2 sigma) / (3 w^2), sigma (1 - sigma) (1 - 6 sigma + 6 sigma^2) /
    (3 w^3) with sigma the logistic function of x; DE_GROOT_BRAND is linear."""
    beta, slope, bend = scapula_rotation(elevation, rhythm)
    if rhythm == DE_GROOT_BRAND:
        return beta, slope, bend, 0.0, 0.0
    assert rhythm == INMAN                    # scapula_rotation refused any other
    x = (elevation - INMAN_START) / INMAN_ROUNDING
    sigma = 1.0 / (1.0 + math.exp(-x)) if x > -700.0 else 0.0
    bell = sigma * (1.0 - sigma)
    return (beta, slope, bend, bell * (1.0 - 2.0 * sigma) / (3.0 * INMAN_ROUNDING ** 2),
            bell * (1.0 - 6.0 * sigma + 6.0 * sigma ** 2) / (3.0 * INMAN_ROUNDING ** 3))


def elevation_derivatives(profile: AbductionProfile, time: float) -> tuple:
    """(HT, HT', HT'', HT''', HT'''') of the quintic profile HT_f s(tau), s = 10 tau^3 -
    15 tau^4 + 6 tau^5: s''' = 60 (1 - 6 tau + 6 tau^2) / T^3, s'''' = 360 (2 tau - 1) / T^4
    inside the motion (t_start <= t < t_start + T), 0 at rest. The jerk jumps at both ends;
    the value given there is the one after the instant (right-continuous), which is what a
    Taylor expansion over the step that starts there needs."""
    elevation, rate, curvature = profile.elevation(time)
    tau = (time - profile.start_time) / profile.duration
    if not 0.0 <= tau < 1.0:
        return elevation, rate, curvature, 0.0, 0.0
    final, duration = profile.final_elevation, profile.duration
    return (elevation, rate, curvature,
            final * 60.0 * (1.0 - 6.0 * tau + 6.0 * tau ** 2) / duration ** 3,
            final * 360.0 * (2.0 * tau - 1.0) / duration ** 4)


def compose(outer: tuple, inner: tuple) -> tuple:
    """Derivatives of f(g(t)) up to the 4th order (Faa di Bruno), from f and its four
    derivatives at g(t) (`outer`) and g and its four time derivatives (`inner`):
    f1 g1, f2 g1^2 + f1 g2, f3 g1^3 + 3 f2 g1 g2 + f1 g3,
    f4 g1^4 + 6 f3 g1^2 g2 + f2 (3 g2^2 + 4 g1 g3) + f1 g4.
    Orders 1 and 2 are written as AbductionProfile.scapula writes them (same rounding)."""
    f0, f1, f2, f3, f4 = outer
    _, g1, g2, g3, g4 = inner
    return (f0, f1 * g1, f2 * g1 ** 2 + f1 * g2,
            f3 * g1 ** 3 + 3.0 * f2 * g1 * g2 + f1 * g3,
            f4 * g1 ** 4 + 6.0 * f3 * g1 ** 2 * g2 + f2 * (3.0 * g2 ** 2 + 4.0 * g1 * g3)
            + f1 * g4)
