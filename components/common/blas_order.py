"""Small matrix products written out in the order OpenBLAS rounds them (numba kernels).

The numpy reference's products of 3-vectors and 3 x n matrices go through OpenBLAS; a
compiled kernel calling BLAS for each (numba's `@`) pays ~0.3 us per call, most of a
3 x 3 product. These loops round as OpenBLAS's x86-64 kernels with FMA do (its small-matrix
dgemm, dgemv_n, dgemv_t for 3 columns, ddot), so a kernel gets the reference's bits on
such a machine (the tests compare them over the paper run) and agrees to rounding elsewhere:

* a @ b (any layouts): c_ij = fma(a_i(k-1), b_(k-1)j, ... fma(a_i1, b_1j, a_i0 b_0j));
* a @ x, `a` column-major (F order, a transposed view) of 3 columns: rows in dgemv_n's
  blocks of 4 (the first 4 floor(n/4)) fma(a_i0, x_0, a_i1 x_1) + a_i2 x_2, the other
  rows the chain of the first rule (so all 3 rows of a 3 x 3);
* a @ x, `a` row-major (C order) of 3 columns: fma(a_i2, x_2, fma(a_i0, x_0, a_i1 x_1));
* x . y of 3-vectors: the chain of the first rule;
* each result is added to BLAS's zeroed output (beta = 0): a sum of -0 is +0.

`fma` is a x b + c rounded once (LLVM's llvm.fma; exact rationals when HHT_NO_JIT=1).
Used where bits matter: the MotionProfile's stencil multiplies a rounding of the angles by
~1/h^2 in q''_rd, and a last-bit change of the controller's torque grows along the closed
loop (~1e-11 in the contact moment over the paper run).
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .jit import jit_disabled, njit


def fma(a, b, c):
    """a b + c rounded once (IEEE fma): in Python from exact rationals (the plain-Python
    kernels', HHT_NO_JIT=1), in a compiled kernel LLVM's llvm.fma; IEEE's signed zeros,
    infinities and NaNs."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        return a * b + c if a * b == 0.0 else 0.0
    return float(exact)


if not jit_disabled():
    from llvmlite import ir
    from numba.core import cgutils, types
    from numba.extending import intrinsic, overload

    @intrinsic
    def _llvm_fma(typing_context, a, b, c):
        signature = types.float64(types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, arguments):
            double = ir.DoubleType()
            function = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(double, [double] * 3), "llvm.fma.f64")
            return builder.call(function, arguments)
        return signature, codegen

    @overload(fma, inline="always")
    def _compiled_fma(a, b, c):
        return lambda a, b, c: _llvm_fma(a, b, c)


@njit(inline="always")
def blas_dot(a0, a1, a2, b0, b1, b2):
    """a . b of two 3-vectors given by their components, as OpenBLAS's dgemm and ddot sum
    it (the chain of the first rule)."""
    return fma(a2, b2, fma(a1, b1, a0 * b0))


@njit(inline="always")
def gemv_dot(a0, a1, a2, b0, b1, b2):
    """A row a of a row-major 3-column matrix times b, as OpenBLAS's dgemv_t sums it."""
    return fma(a2, b2, fma(a0, b0, a1 * b1))


@njit
def product(a, b):
    """a @ b (n x k times k x m, k >= 1) as OpenBLAS's dgemm rounds it."""
    rows, inner, columns = a.shape[0], a.shape[1], b.shape[1]
    result = np.empty((rows, columns))
    for i in range(rows):
        for j in range(columns):
            total = a[i, 0] * b[0, j]
            for k in range(1, inner):
                total = fma(a[i, k], b[k, j], total)
            result[i, j] = 0.0 + total
    return result


@njit
def column_major_product(a, x):
    """a @ x for a column-major (F-order) `a` of 3 columns (n >= 2 rows), as OpenBLAS's
    dgemv_n rounds it: its 4-row blocks otherwise than the remaining rows."""
    rows = a.shape[0]
    blocked = rows - rows % 4
    result = np.empty(rows)
    for i in range(rows):
        if i < blocked:
            result[i] = 0.0 + (fma(a[i, 0], x[0], a[i, 1] * x[1]) + a[i, 2] * x[2])
        else:
            result[i] = 0.0 + blas_dot(a[i, 0], a[i, 1], a[i, 2], x[0], x[1], x[2])
    return result


@njit
def row_major_product(a, x):
    """a @ x for a row-major (C-order) `a` of 3 columns, as OpenBLAS's dgemv_t rounds it."""
    result = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        result[i] = 0.0 + gemv_dot(a[i, 0], a[i, 1], a[i, 2], x[0], x[1], x[2])
    return result


@njit
def dot_product(x, y):
    """x . y of 3-vectors as OpenBLAS's ddot rounds it."""
    total = x[0] * y[0]
    for k in range(1, x.size):
        total = fma(x[k], y[k], total)
    return 0.0 + total
