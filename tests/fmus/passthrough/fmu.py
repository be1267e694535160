"""y = u + offset: the trivial FMU of the master-overhead benchmark and exchange tests."""
from ..common.fmi_adapter import ComponentSlave, Variable


class Passthrough(ComponentSlave):
    VARIABLES = (
        Variable("u", "input", 0.0, "1", "Input"),
        Variable("y", "output", 0.0, "1", "u + offset"),
        Variable("offset", "parameter", 0.0, "1", "Added to the input"),
    )

    def compute_outputs(self, inputs):
        return {"y": inputs["u"] + self.values["offset"]}
