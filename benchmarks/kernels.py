"""Compiled kernels against their numpy references, per call, in the same run, on a state
of the paper run (tests/data/paper_run_states.npz, mid-motion)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from components.cartilage_contact.contact import ContactParameters, PressureGrid, evaluate_contact
from components.cartilage_contact.kernels import CompiledContact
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

    contact_in = data["contact_inputs"][ROW]
    position, velocity, omega = contact_in[0:3], contact_in[3:6], contact_in[6:9]
    params = ContactParameters(aggregate_modulus=2.0e6, damping_coefficient=5.0e6)
    compiled, grid = CompiledContact(params, 0.004, 9), PressureGrid(params, 0.004, 9)
    rows.append(("contact wrench + K, D", lambda: evaluate_contact(params, position, velocity,
                                                                   omega),
                 lambda: compiled(position, velocity, omega)))
    rows.append(("pressure grid (81 points)", lambda: grid(position, velocity, omega),
                 lambda: compiled.grid(position, velocity, omega)))

    geometry, inertia = arm_model({v.name: v.start for v in ARM_MODEL_PARAMETERS})
    motion = PaperMotion(geometry, AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5), -0.2, 0, True)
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
