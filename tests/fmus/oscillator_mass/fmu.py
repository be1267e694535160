"""Mass on a wall spring-damper, driven by an input force: half of a two-mass oscillator.

The step is integrated exactly for the held force (matrix exponential), so a
co-simulation's error is the coupling error alone.
"""
import numpy as np
from scipy.linalg import expm

from ..common.fmi_adapter import ComponentSlave, Variable


class OscillatorMass(ComponentSlave):
    VARIABLES = (
        Variable("force", "input", 0.0, "N", "Force on the mass"),
        Variable("position", "output", 0.0, "m", "Position", depends_on=()),
        Variable("velocity", "output", 0.0, "m/s", "Velocity", depends_on=()),
        Variable("mass", "parameter", 1.0, "kg", "Mass"),
        Variable("stiffness", "parameter", 1.0, "N/m", "Wall spring"),
        Variable("damping", "parameter", 0.0, "N.s/m", "Wall damper"),
        Variable("initial_position", "parameter", 0.0, "m", "x(0)"),
        Variable("initial_velocity", "parameter", 0.0, "m/s", "v(0)"),
    )

    def configure(self, p):
        self.system = np.array([[0.0, 1.0, 0.0],
                                [-p["stiffness"] / p["mass"], -p["damping"] / p["mass"],
                                 1.0 / p["mass"]],
                                [0.0, 0.0, 0.0]])
        self.state = [p["initial_position"], p["initial_velocity"]]

    def compute_outputs(self, inputs):
        return {"position": self.state[0], "velocity": self.state[1]}

    def advance(self, time, step):
        augmented = expm(self.system * step) @ np.array([*self.state, self.values["force"]])
        self.state = [float(augmented[0]), float(augmented[1])]

    def internal_state(self):
        return {"state": list(getattr(self, "state", []))}

    def restore_internal_state(self, state):
        self.state = list(state["state"])
