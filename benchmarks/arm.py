"""ArmDynamics: microseconds per 1 ms do_step through fmpy vs the same work in Python."""
from __future__ import annotations

import numpy as np

from components.arm_dynamics.plant import ArmPlant, PlantSettings, StepLoads
from components.common.rigid_body import ArmInertia
from components.common.shoulder import AbductionProfile, shoulder_geometry
from orchestrator.build import ensure_built
from orchestrator.instance import FmuInstance

from .common import microseconds_per_call

STEP = 1e-3


def main():
    geometry = shoulder_geometry(0.032, 0.030)
    state = np.zeros(12)
    state[3:6] = geometry.seated_head_in_joint
    plant = ArmPlant(PlantSettings(geometry, ArmInertia(), AbductionProfile()), state)
    plant.time = 3.0
    loads = StepLoads(muscle_force=np.array([0.0, 20.0, -300.0]),
                      contact_force=np.array([0.0, 0.0, 300.0]))
    direct = microseconds_per_call(lambda: plant.advance(STEP, loads), repeat=3)
    derivative = plant.derivative(loads)
    rhs = microseconds_per_call(lambda: derivative(3.0, plant.state))

    arm = FmuInstance(ensure_built("ArmDynamics"), "arm")
    arm.initialize()
    clock = {"t": 0.0}

    def fmu_step():
        arm.set({"muscle_force_z": -300.0, "contact_force_z": 300.0})
        arm.fmu.doStep(clock["t"], STEP)
        arm.get_many(["head_position_z", "gh_angle_1"])
        clock["t"] += STEP

    through_fmpy = microseconds_per_call(fmu_step, repeat=3)
    arm.close()
    print(f"right-hand side (eq. 6, 6-DOF):        {rhs:8.1f} us")
    print(f"plant.advance(1 ms), direct Python:    {direct:8.1f} us")
    print(f"do_step(1 ms) + set/get through fmpy:  {through_fmpy:8.1f} us"
          f"  (ratio to direct {through_fmpy / direct:.2f})")


if __name__ == "__main__":
    main()
