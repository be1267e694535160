"""Second mass of the two-mass oscillator, holding the coupling spring-damper.

Its coupling force k (x2 - x1) + c (v2 - v1) depends directly on the inputs x1, v1.
"""
import numpy as np
from scipy.linalg import expm

from ..common.fmi_adapter import ComponentSlave, Variable


class CoupledMass(ComponentSlave):
    VARIABLES = (
        Variable("other_position", "input", 0.0, "m", "x1"),
        Variable("other_velocity", "input", 0.0, "m/s", "v1"),
        Variable("coupling_force", "output", 0.0, "N", "Force on mass 1",
                 depends_on=("other_position", "other_velocity")),
        Variable("position", "output", 0.0, "m", "x2", depends_on=()),
        Variable("velocity", "output", 0.0, "m/s", "v2", depends_on=()),
        Variable("mass", "parameter", 1.0, "kg", "Mass"),
        Variable("stiffness", "parameter", 1.0, "N/m", "Coupling spring"),
        Variable("damping", "parameter", 0.0, "N.s/m", "Coupling damper"),
        Variable("initial_position", "parameter", 0.0, "m", "x2(0)"),
        Variable("initial_velocity", "parameter", 0.0, "m/s", "v2(0)"),
    )

    def configure(self, p):
        k, c, m = p["stiffness"], p["damping"], p["mass"]
        self.k, self.c = k, c
        # state (x2, v2, x1, v1) with x1, v1 held over the step
        self.system = np.array([[0.0, 1.0, 0.0, 0.0], [-k / m, -c / m, k / m, c / m],
                                [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
        self.state = [p["initial_position"], p["initial_velocity"]]

    def compute_outputs(self, inputs):
        x2, v2 = self.state
        force = self.k * (x2 - inputs["other_position"]) + self.c * (v2 - inputs["other_velocity"])
        return {"coupling_force": force, "position": x2, "velocity": v2}

    def advance(self, time, step):
        full = expm(self.system * step) @ np.array(
            [*self.state, self.values["other_position"], self.values["other_velocity"]])
        self.state = [float(full[0]), float(full[1])]

    def internal_state(self):
        return {"state": list(getattr(self, "state", []))}

    def restore_internal_state(self, state):
        self.state = list(state["state"])
