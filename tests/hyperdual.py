"""Hyper-dual numbers (Fike & Alonso 2011): exact first and second derivatives.

x = a + b e1 + c e2 + d e1 e2 with e1^2 = e2^2 = 0. Evaluating f at t + e1 + e2 gives
f(t) + f'(t) e1 + f'(t) e2 + f''(t) e1 e2, free of truncation error. Used by the tests for
an independent (Newton-Euler) evaluation of the arm's kinematics and dynamics.
"""
from __future__ import annotations

import math


class HyperDual:
    __slots__ = ("a", "b", "c", "d")

    def __init__(self, a, b=0.0, c=0.0, d=0.0):
        self.a, self.b, self.c, self.d = float(a), float(b), float(c), float(d)

    @staticmethod
    def lift(x):
        return x if isinstance(x, HyperDual) else HyperDual(x)

    def chain(self, f, df, ddf):
        """f(self) from the real function value and its first two derivatives."""
        return HyperDual(f, df * self.b, df * self.c, df * self.d + ddf * self.b * self.c)

    def __add__(self, other):
        o = HyperDual.lift(other)
        return HyperDual(self.a + o.a, self.b + o.b, self.c + o.c, self.d + o.d)

    __radd__ = __add__

    def __neg__(self):
        return HyperDual(-self.a, -self.b, -self.c, -self.d)

    def __sub__(self, other):
        return self + (-HyperDual.lift(other))

    def __rsub__(self, other):
        return HyperDual.lift(other) - self

    def __mul__(self, other):
        o = HyperDual.lift(other)
        return HyperDual(self.a * o.a, self.a * o.b + self.b * o.a, self.a * o.c + self.c * o.a,
                         self.a * o.d + self.b * o.c + self.c * o.b + self.d * o.a)

    __rmul__ = __mul__

    def reciprocal(self):
        return self.chain(1.0 / self.a, -1.0 / self.a ** 2, 2.0 / self.a ** 3)

    def __truediv__(self, other):
        return self * HyperDual.lift(other).reciprocal()

    def __rtruediv__(self, other):
        return HyperDual.lift(other) * self.reciprocal()

    def __gt__(self, other):
        return self.a > HyperDual.lift(other).a

    def __lt__(self, other):
        return self.a < HyperDual.lift(other).a


def sin(x):
    x = HyperDual.lift(x)
    return x.chain(math.sin(x.a), math.cos(x.a), -math.sin(x.a))


def cos(x):
    x = HyperDual.lift(x)
    return x.chain(math.cos(x.a), -math.sin(x.a), -math.cos(x.a))


def exp(x):
    x = HyperDual.lift(x)
    e = math.exp(x.a)
    return x.chain(e, e, e)


def log1p(x):
    x = HyperDual.lift(x)
    return x.chain(math.log1p(x.a), 1.0 / (1.0 + x.a), -1.0 / (1.0 + x.a) ** 2)


def parts(x, part):
    """Real-valued component ('a' value, 'b' first derivative, 'd' second) of nested lists."""
    if isinstance(x, (list, tuple)):
        return [parts(item, part) for item in x]
    return getattr(HyperDual.lift(x), part)
