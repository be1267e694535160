"""Controller step (muscle geometry + QP) and the QP alone, against a plain cvxpy re-solve
of the same problem in the same run."""
from __future__ import annotations

import cvxpy as cp
import numpy as np

from components.common.rigid_body import ArmInertia
from components.common.shoulder import AbductionProfile, shoulder_geometry
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings

from .common import microseconds_per_call


def main():
    geometry = shoulder_geometry(0.032, 0.030)
    controller = ComputedTorqueController(ControllerSettings(geometry, ArmInertia(),
                                                             AbductionProfile()))
    q = np.concatenate([[1.0, 0.0, 0.0], geometry.seated_head_in_joint])
    rates = np.zeros(6)
    contact = np.array([0.0, 0.0, 300.0])
    step = microseconds_per_call(lambda: controller.command(4.0, q, rates, contact, np.zeros(3)))
    rng = np.random.default_rng(0)
    moment_map = rng.normal(scale=0.03, size=(3, 11))
    torque = moment_map @ (0.3 * controller.optimization.max_force)
    qp = microseconds_per_call(lambda: controller.optimization.solve(moment_map, torque))
    problem, _, moment_parameter, torque_parameter = controller.optimization.cvxpy_problem()
    moment_parameter.value, torque_parameter.value = moment_map, torque
    problem.solve(solver=cp.DAQP)
    cvxpy = microseconds_per_call(lambda: problem.solve(solver=cp.DAQP), repeat=3)
    print(f"controller step (geometry + feedforward + QP): {step / 1e3:7.3f} ms")
    print(f"QP, DAQP directly:                             {qp / 1e3:7.3f} ms")
    print(f"QP, cvxpy re-solve (DPP, DAQP):                {cvxpy / 1e3:7.3f} ms"
          f"  ratio {cvxpy / qp:.1f}x")


if __name__ == "__main__":
    main()
