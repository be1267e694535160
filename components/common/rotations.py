"""The humerus orientation of the GH angles (docs/arm_dynamics.md §1) and the rotations it
is made of: `jitable` building blocks, plain numpy when called from Python (the scene, the
hand load, the controller's set-up: no numba needed there) and compiled into the kernels
that call them (`arm_equations`). One definition serves both."""
from __future__ import annotations

import math

import numpy as np

from .jit import jitable


@jitable
def mat_mul(a, b):
    """a b."""
    result = np.empty((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            total = 0.0
            for k in range(a.shape[1]):
                total += a[i, k] * b[k, j]
            result[i, j] = total
    return result


@jitable
def rotation(axis, angle):
    """The rotation by `angle` about the coordinate axis `axis` (0: x, 1: y, 2: z)."""
    c, s = math.cos(angle), math.sin(angle)
    first, second = (axis + 1) % 3, (axis + 2) % 3
    matrix = np.zeros((3, 3))
    matrix[axis, axis] = 1.0
    matrix[first, first], matrix[first, second] = c, -s
    matrix[second, first], matrix[second, second] = s, c
    return matrix


@jitable
def rotation_y(angle):
    return rotation(1, angle)


@jitable
def humerus_in_scapula(humerus_rest, angles):
    """(R_y(-theta_1), R_SH) of the GH angles angles[0:3] from the rest orientation R_SH0:
    R_SH = R_y(-theta_1) R_x(theta_2) R_SH0 R_z(theta_3) (docs §1)."""
    first = rotation_y(-angles[0])
    return first, mat_mul(mat_mul(mat_mul(first, rotation(0, angles[1])), humerus_rest),
                          rotation(2, angles[2]))
