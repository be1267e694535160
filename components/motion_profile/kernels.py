"""The paper's motion compiled: one numba kernel per sample (`paper_sample`) gives every
output of the MotionProfile FMU's source 0: q_rd, q'_rd, q''_rd (eq. 12, the 5-point stencil
of `common.motion.DesiredMotion` over `gh_angles_for_elevation`), HT, and beta with its time
derivatives 1..6 (`derivatives`: the quintic, the rhythm, Faa di Bruno).

`paper.PaperMotion` stays the readable definition and the tests' oracle. The kernel repeats
its arithmetic operation for operation, so that its outputs are the reference's bits
(tests/test_compiled_motion.py): the stencil (h = 1e-3 rad) multiplies a rounding of the
angles by ~1/h^2 in q''_rd, so that agreeing "to rounding" would be ~4e-9 there, not 1e-12.
* numpy's 3 x 3 products go to OpenBLAS, whose x86-64 kernels sum the three products by
  fused multiply-adds in a fixed order; `common.blas_order.blas_dot` and `gemv_dot` repeat
  those orders (LLVM's llvm.fma). Where numpy's BLAS sums otherwise, the outputs
  differ by that rounding;
* x ** n is libm's pow with n read from the model array: LLVM turns pow(x, 2.0) with a
  constant 2.0 into x * x, which differs from glibc's pow in ~1e-3 of the cases;
* math.remainder (not in numba) is CPython's own algorithm (`remainder`).
"""
from __future__ import annotations

import math

import numpy as np

from ..common.blas_order import blas_dot, gemv_dot
from ..common.jit import njit
from ..common.motion import DATA_SCAPULAR_PLANE, STENCIL_STEP
from ..common.shoulder import (DE_GROOT_BRAND_SLOPE, INMAN, INMAN_REST, INMAN_ROUNDING,
                               INMAN_START, RHYTHMS)
from .derivatives import FACTORIALS, LOGISTIC, QUINTIC_DERIVATIVES, SCAPULA_ORDER
from .sample import OUTPUT_NAMES

# packed model: R_TS0 (row-major), R_SH0 z (the shaft at rest, S) with its radius and phase
# about x_S, the elevation direction (T), the profile, the options, T^k (k = 0..6), and the
# exponents of the profile's powers
(SCAPULA_REST, SHAFT, SHAFT_RADIUS, SHAFT_PHASE, DIRECTION, FINAL_ELEVATION, DURATION,
 START_TIME, RHYTHM, AXIAL_RATIO, PLANE, SCAPULA_MOVES, DURATION_POWERS) = (
    0, 9, 12, 13, 14, 17, 18, 19, 20, 21, 22, 23, 24)
SQUARE, CUBE = DURATION_POWERS + SCAPULA_ORDER + 1, DURATION_POWERS + SCAPULA_ORDER + 2
MODEL_SIZE = CUBE + 1
# outputs: OUTPUT_NAMES' order
ANGLES, RATES, ACCELERATIONS, ELEVATION, SCAPULA = 0, 3, 6, 9, 10
OUTPUT_COUNT = SCAPULA + SCAPULA_ORDER + 1
assert len(OUTPUT_NAMES) == OUTPUT_COUNT


def padded(polynomials) -> tuple:
    """(coefficients, zero-padded rows; their lengths) of polynomials of unequal degree."""
    lengths = np.array([len(p) for p in polynomials], dtype=np.int64)
    rows = np.zeros((len(polynomials), lengths.max()))
    for row, polynomial in zip(rows, polynomials):
        row[:len(polynomial)] = polynomial
    return rows, lengths


QUINTIC_ROWS, QUINTIC_LENGTHS = padded(QUINTIC_DERIVATIVES)          # s^(k), k = 3..6
LOGISTIC_ROWS, LOGISTIC_LENGTHS = padded(LOGISTIC)                    # sigma^(m), m = 0..5
# derivatives.rhythm_derivatives' denominators, 3 w^(k-1), as it computes them
RHYTHM_SCALES = np.array([3.0 * INMAN_ROUNDING ** (order - 1)
                          for order in range(SCAPULA_ORDER + 1)])
FACTORIAL_VALUES = np.array(FACTORIALS)
TWO_PI = 2.0 * math.pi


@njit(inline="always")
def remainder(x, y):
    """math.remainder(x, y) for finite x and y != 0 (CPython's m_remainder)."""
    absolute_x, absolute_y = abs(x), abs(y)
    m = np.fmod(absolute_x, absolute_y)
    c = absolute_y - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:                                # half way: the even quotient
        r = m - 2.0 * np.fmod(0.5 * (absolute_x - m), absolute_y)
    return math.copysign(1.0, x) * r


@njit(inline="always")
def horner(rows, lengths, index, x):
    """`derivatives.horner` of polynomial `index` of a padded table."""
    value = 0.0
    for k in range(lengths[index] - 1, -1, -1):
        value = value * x + rows[index, k]
    return value


@njit
def profile_elevation(model, time):
    """`AbductionProfile.elevation`: HT and its first two time derivatives."""
    duration, two, three = model[DURATION], model[SQUARE], model[CUBE]
    tau = (time - model[START_TIME]) / duration
    if 0.0 > tau:                                        # min(max(tau, 0.0), 1.0)
        tau = 0.0
    if 1.0 < tau:
        tau = 1.0
    shape = math.pow(tau, three) * (10.0 - 15.0 * tau + 6.0 * math.pow(tau, two))
    rate = 30.0 * math.pow(tau, two) * math.pow(1.0 - tau, two) / duration
    curvature = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / model[DURATION_POWERS + 2]
    final = model[FINAL_ELEVATION]
    return final * shape, final * rate, final * curvature


@njit
def scapula_rotation(elevation, rhythm):
    """`shoulder.scapula_rotation`: beta(HT) and its first two derivatives in HT."""
    if rhythm == INMAN:
        x = (elevation - INMAN_START) / INMAN_ROUNDING
        sigmoid = 1.0 / (1.0 + math.exp(-x)) if x > -700.0 else 0.0
        softplus = x + math.log1p(math.exp(-x)) if x > 0.0 else math.log1p(math.exp(x))
        return (INMAN_ROUNDING * (softplus - INMAN_REST) / 3.0, sigmoid / 3.0,
                sigmoid * (1.0 - sigmoid) / (3.0 * INMAN_ROUNDING))
    return DE_GROOT_BRAND_SLOPE * elevation, DE_GROOT_BRAND_SLOPE, 0.0


@njit
def gh_angles_for_elevation(model, elevation, upward_rotation):
    """`common.motion.gh_angles_for_elevation` in the packed direction: (theta_1, theta_2,
    reachable)."""
    c, s = math.cos(elevation), math.sin(elevation)
    proximal_0 = c * 0.0 - s * model[DIRECTION]                  # cos(HT) UP - sin(HT) d
    proximal_1 = c * 1.0 - s * model[DIRECTION + 1]
    proximal_2 = c * 0.0 - s * model[DIRECTION + 2]
    cb, sb = math.cos(-upward_rotation), math.sin(-upward_rotation)
    turn = ((cb, 0.0, sb), (0.0, 1.0, 0.0), (-sb, 0.0, cb))        # R_y(-beta)
    scapula = np.empty((3, 3))                                  # R_TS(beta) = R_TS0 R_y(-beta)
    for row in range(3):
        a0, a1, a2 = (model[SCAPULA_REST + 3 * row], model[SCAPULA_REST + 3 * row + 1],
                      model[SCAPULA_REST + 3 * row + 2])
        for column in range(3):
            scapula[row, column] = blas_dot(a0, a1, a2, turn[0][column], turn[1][column],
                                            turn[2][column])
    target_0, target_1, target_2 = (                            # R_TS(beta)^T proximal
        blas_dot(scapula[0, 0], scapula[1, 0], scapula[2, 0], proximal_0, proximal_1,
                 proximal_2),
        blas_dot(scapula[0, 1], scapula[1, 1], scapula[2, 1], proximal_0, proximal_1,
                 proximal_2),
        blas_dot(scapula[0, 2], scapula[1, 2], scapula[2, 2], proximal_0, proximal_1,
                 proximal_2))
    if abs(target_1) > model[SHAFT_RADIUS]:
        return math.nan, math.nan, False
    theta_2 = math.acos(target_1 / model[SHAFT_RADIUS]) - model[SHAFT_PHASE]
    cx, sx = math.cos(theta_2), math.sin(theta_2)
    rest_0, rest_1, rest_2 = model[SHAFT], model[SHAFT + 1], model[SHAFT + 2]
    turned_0 = gemv_dot(1.0, 0.0, 0.0, rest_0, rest_1, rest_2)       # R_x(theta_2) R_SH0 z
    turned_2 = gemv_dot(0.0, sx, cx, rest_0, rest_1, rest_2)
    theta_1 = math.atan2(turned_0, turned_2) - math.atan2(target_0, target_2)
    return remainder(theta_1, TWO_PI), theta_2, True


@njit
def angles_at(model, elevation, angles):
    """`DesiredMotion.angles_at` into `angles`; False if theta_2 cannot reach it."""
    beta = scapula_rotation(elevation, model[RHYTHM])[0]
    if model[PLANE] == DATA_SCAPULAR_PLANE:
        angles[0], angles[1] = elevation - beta, 0.0
    else:
        first, second, reachable = gh_angles_for_elevation(model, elevation, beta)
        if not reachable:
            return False
        angles[0], angles[1] = first, second
    angles[2] = model[AXIAL_RATIO] * elevation
    return True


@njit
def elevation_derivatives(model, time, elevation, rate, curvature):
    """`derivatives.elevation_derivatives`: HT and its time derivatives 0..6."""
    result = np.zeros(SCAPULA_ORDER + 1)
    result[0], result[1], result[2] = elevation, rate, curvature
    tau = (time - model[START_TIME]) / model[DURATION]
    if 0.0 <= tau < 1.0:
        for order in range(3, SCAPULA_ORDER + 1):
            result[order] = (model[FINAL_ELEVATION] * horner(QUINTIC_ROWS, QUINTIC_LENGTHS,
                                                             order - 3, tau)
                             / model[DURATION_POWERS + order])
    return result


@njit
def rhythm_derivatives(elevation, rhythm):
    """`derivatives.rhythm_derivatives`: beta and its derivatives 1..6 in HT."""
    result = np.zeros(SCAPULA_ORDER + 1)
    result[0], result[1], result[2] = scapula_rotation(elevation, rhythm)
    if rhythm == INMAN:
        x = (elevation - INMAN_START) / INMAN_ROUNDING
        sigma = 1.0 / (1.0 + math.exp(-x)) if x > -700.0 else 0.0
        for order in range(3, SCAPULA_ORDER + 1):
            result[order] = (horner(LOGISTIC_ROWS, LOGISTIC_LENGTHS, order - 1, sigma)
                             / RHYTHM_SCALES[order])
    return result


@njit
def compose(outer, inner):
    """`derivatives.compose`: the time derivatives 1..6 of f(g(t)) (Faa di Bruno), in the
    same sums (the new power of order n needs the old ones below n: built downwards)."""
    order = SCAPULA_ORDER
    step = np.zeros(order + 1)
    for j in range(1, order + 1):
        step[j] = inner[j] / FACTORIAL_VALUES[j]
    power, series = np.zeros(order + 1), np.zeros(order + 1)
    power[0] = 1.0
    for k in range(1, order + 1):
        for n in range(order, -1, -1):
            total = 0.0
            for i in range(n):
                total += power[i] * step[n - i]
            power[n] = total
        weight = outer[k] / FACTORIAL_VALUES[k]
        for n in range(k, order + 1):
            series[n] += weight * power[n]
    for n in range(1, order + 1):
        series[n] *= FACTORIAL_VALUES[n]
    return series


@njit
def paper_sample(model, time):
    """`paper.PaperMotion(time)` as the FMU's outputs in OUTPUT_NAMES' order, and the
    elevation theta_2 cannot reach (NaN when every one is reached)."""
    out = np.zeros(OUTPUT_COUNT)
    elevation, rate, curvature = profile_elevation(model, time)
    out[ELEVATION] = elevation
    centre = np.empty(3)
    if rate == 0.0 and curvature == 0.0:                 # at rest: no stencil needed
        if not angles_at(model, elevation, centre):
            return out, elevation
        out[ANGLES:ANGLES + 3] = centre
    else:
        h = STENCIL_STEP
        stencil = np.empty((4, 3))                       # HT - 2h, HT - h, HT + h, HT + 2h
        for row, k in enumerate((-2.0, -1.0, 1.0, 2.0)):
            if not angles_at(model, elevation + k * h, stencil[row]):
                return out, elevation + k * h
        if not angles_at(model, elevation, centre):
            return out, elevation
        square = math.pow(rate, model[SQUARE])
        for j in range(3):
            m2, m1, p1, p2 = stencil[0, j], stencil[1, j], stencil[2, j], stencil[3, j]
            slope = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * h)
            bend = (-m2 + 16.0 * m1 - 30.0 * centre[j] + 16.0 * p1 - p2) / (12.0 * h * h)
            out[ANGLES + j] = centre[j]
            out[RATES + j] = slope * rate
            out[ACCELERATIONS + j] = bend * square + slope * curvature
    if model[SCAPULA_MOVES] != 0.0:
        inner = elevation_derivatives(model, time, elevation, rate, curvature)
        rhythm = rhythm_derivatives(elevation, model[RHYTHM])
        higher = compose(rhythm, inner)
        out[SCAPULA] = rhythm[0]
        out[SCAPULA + 1] = rhythm[1] * rate
        out[SCAPULA + 2] = rhythm[2] * math.pow(rate, model[SQUARE]) + rhythm[1] * curvature
        out[SCAPULA + 3:SCAPULA + SCAPULA_ORDER + 1] = higher[3:]
    return out, math.nan


def pack(motion) -> np.ndarray:
    """A `paper.PaperMotion` as the kernel's model array."""
    desired, profile = motion.desired, motion.profile
    if profile.rhythm not in RHYTHMS:
        raise ValueError(f"rhythm must be one of {sorted(RHYTHMS)}, got {profile.rhythm}")
    geometry = desired.geometry
    rest = geometry.humerus_rest_in_scapula[:, 2]
    model = np.zeros(MODEL_SIZE)
    model[SCAPULA_REST:SCAPULA_REST + 9] = geometry.scapula_rest_in_thorax.ravel()
    model[SHAFT:SHAFT + 3] = rest
    # as gh_angles_for_elevation computes them
    model[SHAFT_RADIUS], model[SHAFT_PHASE] = (math.hypot(rest[1], rest[2]),
                                               math.atan2(rest[2], rest[1]))
    model[DIRECTION:DIRECTION + 3] = desired.direction
    model[FINAL_ELEVATION], model[DURATION], model[START_TIME] = (
        profile.final_elevation, profile.duration, profile.start_time)
    model[RHYTHM], model[AXIAL_RATIO], model[PLANE] = (profile.rhythm, desired.axial_ratio,
                                                       desired.plane)
    model[SCAPULA_MOVES] = float(motion.scapula_moves)
    model[DURATION_POWERS:DURATION_POWERS + SCAPULA_ORDER + 1] = [
        profile.duration ** order for order in range(SCAPULA_ORDER + 1)]
    model[SQUARE], model[CUBE] = 2.0, 3.0
    return model


class CompiledPaperMotion:
    """The outputs of a `paper.PaperMotion` through `paper_sample` (the FMU's)."""

    def __init__(self, motion):
        self.model = pack(motion)

    def values(self, time: float) -> list:
        """The outputs at `time` in OUTPUT_NAMES' order; ValueError as the reference's when
        theta_2 cannot reach an elevation of the stencil."""
        values, unreachable = paper_sample(self.model, time)
        if not math.isnan(unreachable):
            raise ValueError(f"elevation {unreachable} rad is out of reach of theta_2")
        return values.tolist()

    def outputs(self, time: float) -> dict:
        """The FMU's output values by name (`MotionSample.outputs`)."""
        return dict(zip(OUTPUT_NAMES, self.values(time)))
