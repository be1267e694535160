"""ArmDynamics: microseconds per 1 ms do_step through fmpy vs the same work in Python."""
from __future__ import annotations

import numpy as np

from components.arm_dynamics.plant import ArmPlant, PlantSettings, StepLoads
from components.cartilage_contact.contact import ContactParameters, evaluate_contact
from components.common.rigid_body import ArmInertia
from components.common.shoulder import shoulder_geometry
from orchestrator.build import ensure_built
from orchestrator.instance import FmuInstance

from .common import microseconds_per_call

STEP = 1e-3
EXCHANGE = 2.5e-3          # the paper scenario's communication step and tolerances
TOLERANCES = dict(relative_tolerance=3e-3, absolute_tolerance=3e-5, max_substep=EXCHANGE)


def pressed_head_exchanges(integrator, steps=40):
    """(us per 2.5-ms advance, sub-steps per advance) of the head pressed into the eq. 5
    contact by 400 N, the contact's K and D handed over as in the co-simulation."""
    geometry = shoulder_geometry(0.032, 0.030)
    state = np.zeros(12)
    state[3:6] = geometry.seated_head_in_joint + (0.0, 0.0, -0.81e-3)   # near its rest
    plant = ArmPlant(PlantSettings(geometry, ArmInertia(gravity=0.0), integrator=integrator,
                                   **TOLERANCES), state)
    contact = ContactParameters()

    def exchange():
        position, velocity = plant.state[3:6].copy(), plant.state[9:12].copy()
        omega = plant.observables()[0]
        plant.advance(EXCHANGE, StepLoads.from_contact(
            evaluate_contact(contact, position, velocity, omega), position, velocity,
            (0.0, 0.0, -400.0)))
    for _ in range(steps):                  # settle first
        exchange()
    before = plant.stats.accepted + plant.stats.rejected
    advances = {"n": 0}

    def counted():
        exchange()
        advances["n"] += 1
    microseconds = microseconds_per_call(counted, repeat=3)
    substeps = (plant.stats.accepted + plant.stats.rejected - before) / advances["n"]
    return microseconds, substeps


def main():
    geometry = shoulder_geometry(0.032, 0.030)
    state = np.zeros(12)
    state[3:6] = geometry.seated_head_in_joint
    plant = ArmPlant(PlantSettings(geometry, ArmInertia()), state)      # scapula at rest, as
    #                                                     the FMU's with its inputs unconnected
    plant.time = 3.0
    loads = StepLoads(held_force=np.array([0.0, 20.0, -300.0]),
                      linear_force=np.array([0.0, 0.0, 300.0]))
    direct = microseconds_per_call(lambda: plant.advance(STEP, loads), repeat=3)
    derivative = plant.derivative(loads)
    rhs = microseconds_per_call(lambda: derivative(3.0, plant.state))

    arm = FmuInstance(ensure_built("ArmDynamics"), "arm")
    arm.initialize()
    clock = {"t": 0.0}

    def fmu_step():
        arm.set({"load_1_force_z": -300.0, "load_2_force_z": 300.0})
        arm.fmu.doStep(clock["t"], STEP)
        arm.get_many(["head_position_z", "gh_angle_1"])
        clock["t"] += STEP

    through_fmpy = microseconds_per_call(fmu_step, repeat=3)
    arm.close()
    rkf45, rkf45_substeps = pressed_head_exchanges("rkf45")
    rosenbrock, rosenbrock_substeps = pressed_head_exchanges("rosenbrock23")
    print(f"right-hand side (eq. 6, 6-DOF):        {rhs:8.1f} us")
    print(f"plant.advance(1 ms), direct Python:    {direct:8.1f} us")
    print(f"do_step(1 ms) + set/get through fmpy:  {through_fmpy:8.1f} us"
          f"  (ratio to direct {through_fmpy / direct:.2f})")
    print("pressed head, contact + 2.5-ms advance at the paper scenario's tolerances:")
    print(f"  RKF45 (baseline):   {rkf45:8.1f} us, {rkf45_substeps:.2f} sub-steps")
    print(f"  Rosenbrock 2(3) W:  {rosenbrock:8.1f} us, {rosenbrock_substeps:.2f} sub-steps"
          f"  (ratio to RKF45 {rosenbrock / rkf45:.2f})")


if __name__ == "__main__":
    main()
