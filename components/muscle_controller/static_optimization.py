"""Static optimisation of the muscle forces (paper eq. 13).

    min  f^T E f    s.t.  W_g f = tau,   f_min <= f <= f_max,    E = diag(1 / PCSA^2)

(sum of squared muscle stresses). Solved in activations a = f / f_max, where the problem
is well scaled (H ~ I), by DAQP directly every step (~10 us); the same problem is
formulated once in cvxpy with DPP parameters (`cvxpy_problem`, the only user of cvxpy: the
FMU does not need it) and the tests prove the two equal. When no forces within the bounds
produce tau, the bounded least-squares residual min |W_g f - tau|^2 + eps f^T E f is
solved instead and reported (status FALLBACK).

3-DOF mode (the paper's comparator): the joint reaction must point into the glenoid within
the rim, a polyhedral cone of `CONE_FACETS` planes inscribed in the elliptical cone of the
rim's half angles: linear inequalities G f <= g added to the same QP.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import daqp
import numpy as np

OPTIMAL, FALLBACK, FAILED = 0, 1, 2
STATUS_NAMES = {OPTIMAL: "optimal", FALLBACK: "infeasible torque: least-squares fallback",
                FAILED: "solver failure"}
CONE_FACETS = 8
FALLBACK_REGULARISATION = 1e-6


@dataclass
class Solution:
    forces: np.ndarray
    status: int
    torque_residual: float        # |W_g f - tau| [N m]
    solve_time: float             # s


def stability_cone(reaction_offset, force_map, tan_anterior, tan_superior):
    """Rows (G, g) of G f <= g keeping the force the head exerts on the glenoid,
    -(F_reaction) = B f - m (a_c - g) =: B f + offset (all in J), inside the polyhedral cone
    around -z_J with half-angle tangents (anterior, superior)."""
    rows, limits = [], []
    for k in range(CONE_FACETS):
        angle = 2 * np.pi * (k + 0.5) / CONE_FACETS
        # outward normal of the facet through the octagon inscribed in the ellipse
        nx, ny = np.cos(angle) / tan_anterior, np.sin(angle) / tan_superior
        half_width = np.cos(np.pi / CONE_FACETS)
        # n . (Gx, Gy) <= half_width * (-Gz)  ->  (nx, ny, half_width) . G <= 0
        normal = np.array([nx, ny, half_width])
        rows.append(normal @ force_map)
        limits.append(-normal @ reaction_offset)
    return np.array(rows), np.array(limits)


class StaticOptimization:
    def __init__(self, pcsa, max_force, min_activation=0.0):
        self.pcsa = np.asarray(pcsa, dtype=float)
        self.max_force = np.asarray(max_force, dtype=float)
        self.min_force = min_activation * self.max_force       # f_min of eq. 13
        stress_weight = (self.max_force / self.pcsa) ** 2          # cost in activations
        self.scale = stress_weight.max()
        self.hessian = 2.0 * np.diag(stress_weight / self.scale)
        self.lower = self.min_force / self.max_force
        self.upper = np.ones_like(self.max_force)
        self.previous = None
        n = self.max_force.size
        # the bounds and senses of eq. 13 without a cone: f_min..f_max, then W_g f = tau
        # (the last rows rewritten by every solve)
        self.bounds_upper, self.bounds_lower = np.r_[self.upper, np.zeros(3)], \
            np.r_[self.lower, np.zeros(3)]
        self.senses = np.r_[np.zeros(n, dtype=np.int32), np.full(3, 5, dtype=np.int32)]
        self.linear = np.zeros(n)

    def solve(self, moment_map, torque, cone=None) -> Solution:
        """Forces for W_g = `moment_map` (3 x n) and tau (3,); optional cone (G, g)."""
        start = time.perf_counter()
        activation, status = self.activations(moment_map * self.max_force, torque, cone)
        forces = np.asarray(activation) * self.max_force
        return Solution(forces, status, residual_norm(moment_map, forces, torque),
                        time.perf_counter() - start)

    def activations(self, a_map, torque, cone=None):
        """(activations, status) for W_g diag(f_max) = `a_map` (3 x n) and tau (3,);
        optional cone (G, g)."""
        n = self.max_force.size
        if cone is None:
            matrix, b_upper, b_lower = a_map, self.bounds_upper, self.bounds_lower
            b_upper[n:] = torque
            b_lower[n:] = torque
            senses = self.senses.copy()            # fresh: DAQP may mark it (warm start)
        else:
            g_rows, g_limits = cone
            matrix = np.vstack([a_map, g_rows * self.max_force])
            b_upper = np.concatenate([self.upper, torque, g_limits])
            b_lower = np.concatenate([self.lower, torque, np.full(len(g_limits), -1e30)])
            senses = np.concatenate([self.senses, np.zeros(len(g_limits), dtype=np.int32)])
        activation, _, flag, _ = daqp.solve(self.hessian, self.linear, matrix, b_upper,
                                            b_lower, senses)
        if flag == 1:
            return activation, OPTIMAL
        activation = self.least_squares(a_map, torque, cone)
        if activation is None:
            return np.clip(np.zeros(n), self.lower, self.upper), FAILED
        return activation, FALLBACK

    def least_squares(self, a_map, torque, cone):
        """Bounded least-squares torque residual (+ a small stress term), cone kept."""
        n = self.max_force.size
        hessian = 2.0 * (a_map.T @ a_map) + FALLBACK_REGULARISATION * self.hessian
        linear = -2.0 * a_map.T @ torque
        if cone is not None:
            g_rows, g_limits = cone
            matrix = g_rows * self.max_force
            b_upper = np.concatenate([self.upper, g_limits])
            b_lower = np.concatenate([self.lower, np.full(len(g_limits), -1e30)])
        else:
            matrix = np.zeros((0, n))
            b_upper, b_lower = self.upper, self.lower
        activation, _, flag, _ = daqp.solve(hessian, linear, matrix, b_upper, b_lower)
        return activation if flag == 1 else None

    def cvxpy_problem(self):
        """The same QP in cvxpy with DPP parameters W_g and tau (reference formulation)."""
        import cvxpy as cp
        n = self.max_force.size
        forces = cp.Variable(n)
        moment_map, torque = cp.Parameter((3, n)), cp.Parameter(3)
        weights = 1.0 / self.pcsa ** 2 / self.scale
        problem = cp.Problem(cp.Minimize(cp.sum(cp.multiply(weights, cp.square(forces)))),
                             [moment_map @ forces == torque, forces >= self.min_force,
                              forces <= self.max_force])
        return problem, forces, moment_map, torque


def residual_norm(moment_map, forces, torque) -> float:
    """|W f - tau|, each row one math.fsum of the products w f and -tau (summed without
    rounding error): it does not depend on how BLAS splits and aligns a product in memory,
    so a restored FMU state replays it bit for bit."""
    forces = np.asarray(forces, dtype=float).tolist()      # floats: the same products
    rows = [math.fsum([*(w * f for w, f in zip(row, forces)), -target])
            for row, target in zip(np.asarray(moment_map).tolist(), np.asarray(torque).tolist())]
    return math.sqrt(math.fsum(r * r for r in rows))
