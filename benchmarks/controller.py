"""Controller sample (feedforward, muscle geometry, QP) compiled as the FMU runs it and in
numpy (the reference), and the QP alone against a plain cvxpy re-solve of the same problem,
in the same run."""
from __future__ import annotations

import cvxpy as cp
import numpy as np

from components.common.rigid_body import ArmInertia
from components.common.motion import THORAX_SCAPULAR_PLANE
from components.common.shoulder import AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings

from .common import microseconds_per_call


def main():
    geometry = shoulder_geometry(0.032, 0.030)
    motion = PaperMotion(geometry, AbductionProfile(), -0.2, THORAX_SCAPULAR_PLANE, True)(4.0)
    desired = (motion.gh_angles, motion.gh_angle_rates, motion.gh_angle_accelerations)
    q = np.concatenate([motion.gh_angles, geometry.seated_head_in_joint])
    rates = np.zeros(6)
    contact = np.array([0.0, 0.0, 300.0])
    steps = {}
    for compiled in (True, False):
        controller = ComputedTorqueController(ControllerSettings(
            geometry, ArmInertia(), gain_lambda=10.0, compiled=compiled))
        controller.command(4.0, q, rates, contact, np.zeros(3), desired, motion.scapula[:3])
        steps[compiled] = microseconds_per_call(lambda: controller.command(
            4.0, q, rates, contact, np.zeros(3), desired, motion.scapula[:3]))
    rng = np.random.default_rng(0)
    moment_map = rng.normal(scale=0.03, size=(3, 11))
    torque = moment_map @ (0.3 * controller.optimization.max_force)
    qp = microseconds_per_call(lambda: controller.optimization.solve(moment_map, torque))
    problem, _, moment_parameter, torque_parameter = controller.optimization.cvxpy_problem()
    moment_parameter.value, torque_parameter.value = moment_map, torque
    problem.solve(solver=cp.DAQP)
    cvxpy = microseconds_per_call(lambda: problem.solve(solver=cp.DAQP), repeat=3)
    print(f"controller sample, compiled (the FMU's):        {steps[True] / 1e3:7.3f} ms")
    print(f"controller sample, numpy reference:            {steps[False] / 1e3:7.3f} ms"
          f"  ratio {steps[False] / steps[True]:.1f}x")
    print(f"QP, DAQP directly:                             {qp / 1e3:7.3f} ms")
    print(f"QP, cvxpy re-solve (DPP, DAQP):                {cvxpy / 1e3:7.3f} ms"
          f"  ratio {cvxpy / qp:.1f}x")


if __name__ == "__main__":
    main()
