"""Compiled kernels against their numpy references, per call, in the same run, on a state
of the paper run (tests/data/paper_run_states.npz, mid-motion). The contact has no numpy
twin (its kernels are its one implementation): benchmarks/contact.py times it."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion, StepLoads
from components.common.arm_model import ARM_MODEL_PARAMETERS, arm_model
from components.common.rigid_body import ArmInertia
from components.common.shoulder import DEGREE, AbductionProfile
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings

from .common import microseconds_per_call

STATES = Path(__file__).resolve().parent.parent / "tests" / "data" / "paper_run_states.npz"
ROW = 200                                    # t = 5.0 s, 108 deg of elevation


def main():
    data = np.load(STATES)
    time = float(data["time"][ROW])
    rows = []

    geometry, inertia = arm_model({v.name: v.start for v in ARM_MODEL_PARAMETERS})
    motion = PaperMotion(geometry, AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5), -0.2, 0, True)
    settings = PlantSettings(geometry, inertia, False, 3e-3, 3e-5, 0.0025, "rosenbrock23")
    out, row = data["arm_outputs"][ROW], data["arm_inputs"][ROW]
    state = np.concatenate([out[0:3], out[6:9], out[3:6], out[9:12]])
    loads = StepLoads(row[0:3], row[3:6], row[6:9], row[9:12], row[12:21].reshape(3, 3),
                      row[21:30].reshape(3, 3), row[30:33], row[33:36])

    def arm_step(compiled_path):
        plant = ArmPlant(replace(settings, compiled=compiled_path), state)
        scapula = ScapulaMotion(time, motion.scapula(time))

        def step():                                    # always from the logged state
            plant.time, plant.state, plant.substep = time, state, 0.0025
            plant.scapula = scapula
            plant.advance(0.005, loads)
        return step
    rows.append(("arm: one 5-ms step (W-method)", arm_step(False), arm_step(True)))

    controller_settings = ControllerSettings(geometry, ArmInertia(), min_activation=0.01,
                                             rate_filter_time_constant=0.05)
    sample_at = motion(time)
    desired = (sample_at.gh_angles, sample_at.gh_angle_rates, sample_at.gh_angle_accelerations)
    controller_in = data["controller_inputs"][ROW]
    q, rates = np.r_[controller_in[0:3], controller_in[6:9]], np.r_[controller_in[3:6],
                                                                     controller_in[9:12]]

    def sample(compiled_path):
        controller = ComputedTorqueController(replace(controller_settings,
                                                      compiled=compiled_path))
        return lambda: controller.command(time, q, rates, controller_in[12:15],
                                          controller_in[15:18], desired, sample_at.scapula[:3])
    rows.append(("controller sample (with DAQP)", sample(False), sample(True)))

    print(f"{'per call':32s} {'numpy us':>9s} {'compiled us':>12s} {'ratio':>6s}")
    for label, reference, kernel in rows:
        kernel()                                       # loaded from the cache or compiled
        slow, fast = microseconds_per_call(reference), microseconds_per_call(kernel)
        print(f"{label:32s} {slow:9.1f} {fast:12.1f} {slow / fast:6.1f}")


if __name__ == "__main__":
    main()
