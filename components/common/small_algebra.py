"""Dense algebra on small matrices (3 x 3 to 12 x 12) for the compiled kernels.

Plain loops instead of numpy's `@` inside numba (a BLAS call costs more than a 3 x 3
product); results agree with numpy's to rounding. Linear solves stay numpy's
(`np.linalg.solve`, LAPACK's gesv, as the numpy reference).
"""
from __future__ import annotations

import numpy as np

from .jit import njit


@njit
def mm(a, b):
    """a @ b."""
    n, k, m = a.shape[0], a.shape[1], b.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            x = a[i, p]
            for j in range(m):
                out[i, j] += x * b[p, j]
    return out


@njit
def mtm(a, b):
    """a.T @ b."""
    k, n, m = a.shape[0], a.shape[1], b.shape[1]
    out = np.zeros((n, m))
    for p in range(k):
        for i in range(n):
            x = a[p, i]
            for j in range(m):
                out[i, j] += x * b[p, j]
    return out


@njit
def mmt(a, b):
    """a @ b.T."""
    n, k, m = a.shape[0], a.shape[1], b.shape[0]
    out = np.zeros((n, m))
    for i in range(n):
        for j in range(m):
            total = 0.0
            for p in range(k):
                total += a[i, p] * b[j, p]
            out[i, j] = total
    return out


@njit
def mv(a, x):
    """a @ x."""
    out = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        total = 0.0
        for p in range(a.shape[1]):
            total += a[i, p] * x[p]
        out[i] = total
    return out


@njit
def mtv(a, x):
    """a.T @ x."""
    out = np.zeros(a.shape[1])
    for p in range(a.shape[0]):
        for i in range(a.shape[1]):
            out[i] += a[p, i] * x[p]
    return out


# 3-vectors as tuples (no allocation) and element-wise combinations of arrays as loops
# (numba compiles each array expression into a kernel of its own: seconds per function)
@njit(inline="always")
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(inline="always")
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(inline="always")
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit(inline="always")
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


@njit(inline="always")
def mv3(a, x):
    """a @ x for a 3 x 3 array and a 3-tuple, as a tuple."""
    return (a[0, 0] * x[0] + a[0, 1] * x[1] + a[0, 2] * x[2],
            a[1, 0] * x[0] + a[1, 1] * x[1] + a[1, 2] * x[2],
            a[2, 0] * x[0] + a[2, 1] * x[1] + a[2, 2] * x[2])


@njit
def combine(a, x, b, y):
    """a x + b y of two arrays of one shape (1-D or 2-D)."""
    out = np.empty(x.shape)
    flat_out, flat_x, flat_y = out.reshape(-1), x.reshape(-1), y.reshape(-1)
    for k in range(flat_out.size):
        flat_out[k] = a * flat_x[k] + b * flat_y[k]
    return out
