"""Static optimisation of the muscle forces (paper eq. 13).

    min  f^T E f    s.t.  W_g f = tau,   f_min <= f <= f_max,    E = diag(1 / PCSA^2)

(sum of squared muscle stresses). Solved in activations a = f / f_max, where the problem
is well scaled (H ~ I), by DAQP directly every step (~10 us); the same problem is
formulated once in cvxpy with DPP parameters (`cvxpy_problem`, the only user of cvxpy: the
FMU does not need it) and the tests prove the two equal. When no forces within the bounds
produce tau, the bounded least-squares residual min |W_g f - tau|^2 + eps f^T E f is
solved instead and reported (status FALLBACK). The constraint rows and their bounds are
this object's arrays (`matrix`, `upper`, `lower`), which the controller's kernels fill
(`kernels.optimisation_maps`).

3-DOF mode (the paper's comparator): the joint reaction must point into the glenoid within
the rim, a polyhedral cone of `CONE_FACETS` planes inscribed in the elliptical cone of the
rim's half angles: linear inequalities G f <= g added to the same QP.
"""
from __future__ import annotations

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
    solve_time: float             # s


def cone_normals(tan_anterior, tan_superior) -> np.ndarray:
    """The facets' outward normals n_k (rows) of the polyhedral stability cone around -z_J:
    the octagon inscribed in the ellipse of the rim's half-angle tangents (anterior,
    superior); the force the head exerts on the glenoid, G, is inside when n_k . G <= 0
    for every k."""
    angles = 2.0 * np.pi * (np.arange(CONE_FACETS) + 0.5) / CONE_FACETS
    # n . (Gx, Gy) <= cos(pi / facets) (-Gz)  ->  (nx, ny, cos(pi / facets)) . G <= 0
    return np.column_stack([np.cos(angles) / tan_anterior, np.sin(angles) / tan_superior,
                            np.full(CONE_FACETS, np.cos(np.pi / CONE_FACETS))])


class StaticOptimization:
    """Eq. 13 for one muscle set: `matrix` rows W_g diag(f_max) (3), then the cone's
    G diag(f_max) (`cone_facets` of them); `upper` and `lower` the activations' bounds,
    then tau (twice: equalities), then the cone's limits g (and no lower bound)."""

    def __init__(self, pcsa, max_force, min_activation=0.0, cone_facets=0):
        self.pcsa = np.asarray(pcsa, dtype=float)
        self.max_force = np.asarray(max_force, dtype=float)
        self.min_force = min_activation * self.max_force       # f_min of eq. 13
        stress_weight = (self.max_force / self.pcsa) ** 2          # cost in activations
        self.scale = stress_weight.max()
        self.hessian = 2.0 * np.diag(stress_weight / self.scale)
        n = self.max_force.size
        self.linear = np.zeros(n)
        self.matrix = np.zeros((3 + cone_facets, n))
        self.upper = np.r_[np.ones(n), np.zeros(3 + cone_facets)]
        self.lower = np.r_[self.min_force / self.max_force, np.zeros(3),
                           np.full(cone_facets, -1e30)]
        self.senses = np.r_[np.zeros(n, dtype=np.int32), np.full(3, 5, dtype=np.int32),
                            np.zeros(cone_facets, dtype=np.int32)]
        self.cone_limits = self.upper[n + 3:]

    def solve(self, moment_map, torque) -> Solution:
        """Forces for W_g = `moment_map` (3 x n) and tau (3,), no cone."""
        start = time.perf_counter()
        self.matrix[:3] = moment_map * self.max_force
        activation, status = self.activations(torque)
        return Solution(np.asarray(activation) * self.max_force, status,
                        time.perf_counter() - start)

    def activations(self, torque):
        """(activations, status) of the problem in `matrix`, `upper`, `lower` with tau."""
        n = self.max_force.size
        self.upper[n:n + 3] = torque
        self.lower[n:n + 3] = torque
        activation, _, flag, _ = daqp.solve(self.hessian, self.linear, self.matrix, self.upper,
                                            self.lower, self.senses.copy())  # DAQP marks it
        if flag == 1:
            return activation, OPTIMAL
        activation = self.least_squares(torque)
        if activation is None:
            return np.clip(np.zeros(n), self.lower[:n], self.upper[:n]), FAILED
        return activation, FALLBACK

    def least_squares(self, torque):
        """Bounded least-squares torque residual (+ a small stress term), cone kept."""
        n = self.max_force.size
        a_map = self.matrix[:3]
        hessian = 2.0 * (a_map.T @ a_map) + FALLBACK_REGULARISATION * self.hessian
        linear = -2.0 * a_map.T @ torque
        keep = np.r_[np.arange(n), np.arange(n + 3, self.upper.size)]   # bounds and cone
        activation, _, flag, _ = daqp.solve(hessian, linear, np.ascontiguousarray(
            self.matrix[3:]), self.upper[keep], self.lower[keep])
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
