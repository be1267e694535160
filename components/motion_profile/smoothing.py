"""Smoothing and differentiation of a sampled trajectory.

1. Low-pass: a 2nd-order Butterworth filter run forward and backward (scipy.signal.filtfilt:
   zero lag, 4th order overall), its cutoff corrected for the double pass (Winter 2009,
   Biomechanics and Motor Control of Human Movement §3.4.4: the design cutoff is
   fc / 0.802 so that the two passes together are -3 dB at fc). The usual cutoff for arm
   kinematics is 6 Hz; 0 turns the filter off. It needs evenly spaced samples.
2. A quintic interpolating spline through the filtered samples (scipy make_interp_spline,
   k = 5, not-a-knot ends): C4, so its analytic derivatives give the rates, accelerations,
   jerk and snap (and the 5th and 6th derivatives the arm's Taylor polynomial takes:
   piecewise constant and zero).
Outside the sampled time range every value is held at the first or last sample and every
derivative is 0.
"""
from __future__ import annotations

import math

import numpy as np

BUTTERWORTH_ORDER = 2                          # per pass
DOUBLE_PASS_CORRECTION = (math.sqrt(2.0) - 1.0) ** (1.0 / (2 * BUTTERWORTH_ORDER))  # 0.802
SPLINE_DEGREE = 5
DERIVATIVES = 6                                # orders 1..6 are given (6: zero)
EVEN_SPACING = 1e-3                            # largest relative deviation of a time step


class CutoffError(ValueError):
    """A cutoff frequency the sampled signal cannot be filtered at."""


def sample_rate(time) -> float:
    """Samples per second of evenly spaced times; ValueError if they are not."""
    steps = np.diff(time)
    mean = (time[-1] - time[0]) / (len(time) - 1)
    worst = float(np.max(np.abs(steps - mean)))
    if worst > EVEN_SPACING * mean:
        raise ValueError(f"time steps are not even (one differs by {worst:.3g} s from the "
                         f"mean {mean:.6g} s); the low-pass filter needs evenly spaced samples")
    return 1.0 / mean


def low_pass(values, rate: float, cutoff: float) -> np.ndarray:
    """Zero-lag Butterworth low-pass of the columns of `values` sampled at `rate` [Hz],
    -3 dB at `cutoff` [Hz] (< rate / 2)."""
    if not 0.0 < cutoff < 0.5 * rate:
        raise CutoffError(f"the cutoff {cutoff:g} Hz must lie between 0 and the table's "
                         f"Nyquist frequency {0.5 * rate:g} Hz")
    from scipy.signal import butter, filtfilt     # imported for a table only (0.3 s)
    warped = math.tan(math.pi * cutoff / rate) / DOUBLE_PASS_CORRECTION
    b, a = butter(BUTTERWORTH_ORDER, 2.0 / math.pi * math.atan(warped))
    return filtfilt(b, a, np.asarray(values, dtype=float), axis=0)


class QuinticSpline:
    """Interpolating quintic spline of (time, values[:, j]) with its derivatives 1-6 (the
    5th piecewise constant, the 6th zero)."""

    def __init__(self, time, values):
        from scipy.interpolate import make_interp_spline   # for a table only (0.3 s)
        self.start, self.end = float(time[0]), float(time[-1])
        spline = make_interp_spline(np.asarray(time, float), np.asarray(values, float),
                                    k=SPLINE_DEGREE)
        self.splines = [spline] + [spline.derivative(n) for n in range(1, SPLINE_DEGREE + 1)]
        self.first, self.last = np.asarray(values[0], float), np.asarray(values[-1], float)

    def __call__(self, time: float) -> list:
        """[values, rates, accelerations, ..., 6th derivatives] at `time` (held outside)."""
        if time < self.start or time > self.end:
            held = self.first if time < self.start else self.last
            return [held.copy()] + [np.zeros_like(held) for _ in range(DERIVATIVES)]
        values = [spline(time) for spline in self.splines]
        return values + [np.zeros_like(values[0])] * (DERIVATIVES - SPLINE_DEGREE)
