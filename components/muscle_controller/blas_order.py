"""Small matrix products written out in the order OpenBLAS rounds them (numba kernels).

The numpy reference's products of 3-vectors and 3 x n matrices go through OpenBLAS; a
compiled kernel calling BLAS for each (numba's `@`) pays ~0.3 us per call, most of a
3 x 3 product. These loops round as OpenBLAS's x86-64 kernels with FMA do (its small-matrix
dgemm, dgemv_n, dgemv_t for 3 columns, ddot), so a kernel gets the reference's bits on
such a machine (the tests compare them over the paper run) and agrees to rounding elsewhere:

* a @ b (any layouts): c_ij = fma(a_i(k-1), b_(k-1)j, ... fma(a_i1, b_1j, a_i0 b_0j));
* a @ x, `a` column-major (F order, a transposed view) of 3 columns: the same chain;
* a @ x, `a` row-major (C order) of 3 columns: fma(a_i2, x_2, fma(a_i0, x_0, a_i1 x_1));
* x . y of 3-vectors: the chain of the first rule.

`fma` is a x b + c rounded once (LLVM's llvm.fma; exact rationals when HHT_NO_JIT=1).
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..common.jit import jit_disabled, njit


def exact_fma(a, b, c):
    """a b + c rounded once, from exact rationals (the plain-Python kernels'); IEEE's
    signed zeros, infinities and NaNs."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        return a * b + c if a * b == 0.0 else 0.0
    return float(exact)


def llvm_fma():
    """`fma` for the compiled kernels: LLVM's fused multiply-add intrinsic."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def fma(typing_context, a, b, c):
        signature = types.float64(types.float64, types.float64, types.float64)

        def generate(context, builder, signature, arguments):
            double = ir.DoubleType()
            function = builder.module.declare_intrinsic(
                "llvm.fma", [double], ir.FunctionType(double, [double] * 3))
            return builder.call(function, arguments)
        return signature, generate
    return fma


fma = exact_fma if jit_disabled() else llvm_fma()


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
            result[i, j] = total
    return result


@njit
def column_major_product(a, x):
    """a @ x for a column-major (F-order) `a` of 3 columns, as OpenBLAS's dgemv_n rounds
    it."""
    result = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        total = a[i, 0] * x[0]
        for k in range(1, a.shape[1]):
            total = fma(a[i, k], x[k], total)
        result[i] = total
    return result


@njit
def row_major_product(a, x):
    """a @ x for a row-major (C-order) `a` of 3 columns, as OpenBLAS's dgemv_t rounds it."""
    result = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        result[i] = fma(a[i, 2], x[2], fma(a[i, 0], x[0], a[i, 1] * x[1]))
    return result


@njit
def dot_product(x, y):
    """x . y of 3-vectors as OpenBLAS's ddot rounds it."""
    total = x[0] * y[0]
    for k in range(1, x.size):
        total = fma(x[k], y[k], total)
    return total
