"""Controller sample (feedforward, muscle paths, QP) per muscle set and mode as the FMU runs
it, the QP alone against a plain cvxpy re-solve of the same problem, and (`--cold`) the
first sample of each in a fresh process with an empty numba cache (its compilation)."""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import cvxpy as cp
import numpy as np

from components.common.arm_model import ArmInertia
from components.common.motion import THORAX_SCAPULAR_PLANE
from components.common.shoulder import AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import (ComputedTorqueController,
                                                     ControllerSettings, pack_inputs)

from .common import microseconds_per_call

MODES = {"default set": {}, "Seth 2019 set": {"muscle_set": 1},
         "3-DOF stability cone": {"stability_constraint": True}}


def controller_and_inputs(mode: str):
    """A controller of `mode` and the packed inputs of a paper-run state at 4 s."""
    geometry = shoulder_geometry(0.032, 0.030)
    motion = PaperMotion(geometry, AbductionProfile(), -0.2, THORAX_SCAPULAR_PLANE, True)(4.0)
    q = np.concatenate([motion.gh_angles, geometry.seated_head_in_joint])
    inputs = pack_inputs(q, np.zeros(6), np.array([0.0, 0.0, 300.0]), np.zeros(3),
                         (motion.gh_angles, motion.gh_angle_rates,
                          motion.gh_angle_accelerations), motion.scapula[:3])
    controller = ComputedTorqueController(ControllerSettings(
        geometry, ArmInertia(), min_activation=0.01, **MODES[mode]))
    return controller, inputs


def first_sample(mode: str) -> None:
    """One cold first sample (run in a child process): its wall and CPU time."""
    controller, inputs = controller_and_inputs(mode)
    wall, cpu = time.perf_counter(), time.process_time()
    controller.sample(4.0, inputs)
    print(f"{time.perf_counter() - wall:.2f} {time.process_time() - cpu:.2f}")


def cold_first_samples() -> None:
    for mode in MODES:
        with tempfile.TemporaryDirectory() as cache:
            result = subprocess.run(
                [sys.executable, "-m", "benchmarks.controller", "--first-sample", mode],
                capture_output=True, text=True, check=True,
                env={**os.environ, "HHT_NUMBA_CACHE_DIR": cache})
        wall, cpu = result.stdout.split()
        print(f"first sample, empty numba cache, {mode + ':':22s} {float(wall):6.1f} s "
              f"(CPU {float(cpu):5.1f} s)")


def main():
    if "--first-sample" in sys.argv:
        return first_sample(sys.argv[-1])
    if "--cold" in sys.argv:
        cold_first_samples()
    for mode in MODES:
        controller, inputs = controller_and_inputs(mode)
        controller.sample(4.0, inputs)                 # loaded from the cache or compiled
        step = microseconds_per_call(lambda: controller.sample(4.0, inputs))
        print(f"controller sample, {mode + ':':22s}        {step / 1e3:7.3f} ms")
    controller = controller_and_inputs("default set")[0]
    rng = np.random.default_rng(0)
    moment_map = rng.normal(scale=0.03, size=(3, 11))
    torque = moment_map @ (0.3 * controller.optimization.max_force)
    qp = microseconds_per_call(lambda: controller.optimization.solve(moment_map, torque))
    problem, _, moment_parameter, torque_parameter = controller.optimization.cvxpy_problem()
    moment_parameter.value, torque_parameter.value = moment_map, torque
    problem.solve(solver=cp.DAQP)
    cvxpy = microseconds_per_call(lambda: problem.solve(solver=cp.DAQP), repeat=3)
    print(f"QP, DAQP directly:                             {qp / 1e3:7.3f} ms")
    print(f"QP, cvxpy re-solve (DPP, DAQP):                {cvxpy / 1e3:7.3f} ms"
          f"  ratio {cvxpy / qp:.1f}x")


if __name__ == "__main__":
    main()
