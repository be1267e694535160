"""Compiled kernels against their numpy references, per call, in the same run, on a state
of the paper run (tests/data/paper_run_states.npz, mid-motion)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion, StepLoads
from components.cartilage_contact.contact import ContactParameters, PressureGrid, evaluate_contact
from components.cartilage_contact.kernels import CompiledContact
from components.common.arm_model import ARM_MODEL_PARAMETERS, arm_model
from components.common.shoulder import DEGREE, AbductionProfile
from components.motion_profile.paper import PaperMotion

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

    print(f"{'per call':32s} {'numpy us':>9s} {'compiled us':>12s} {'ratio':>6s}")
    for label, reference, kernel in rows:
        kernel()                                       # loaded from the cache or compiled
        slow, fast = microseconds_per_call(reference), microseconds_per_call(kernel)
        print(f"{label:32s} {slow:9.1f} {fast:12.1f} {slow / fast:6.1f}")


if __name__ == "__main__":
    main()
