"""Integrates its input; fails (fmi2Error logged, then fmi2Discard) from `fail_at` on.
(A discard without an error would read as a termination request: pythonfmu sets
fmi2Terminated on every discard; the C corpus's StepLimited discards without one.)"""
from ..common.fmi_adapter import ComponentError, ComponentSlave, Variable


class FailingComponent(ComponentSlave):
    VARIABLES = (
        Variable("u", "input", 0.0, "1", "Input"),
        Variable("y", "output", 0.0, "1", "Integral of u", depends_on=()),
        Variable("fail_at", "parameter", 1e9, "s", "Time from which every step fails"),
    )

    def configure(self, p):
        self.integral = 0.0

    def compute_outputs(self, inputs):
        return {"y": self.integral}

    def advance(self, time, step):
        if time + step > self.values["fail_at"]:
            raise ComponentError("fail_at", f"failing as asked at t = {time + step:.6g} s")
        self.integral += self.values["u"] * step

    def internal_state(self):
        return {"integral": getattr(self, "integral", 0.0)}

    def restore_internal_state(self, state):
        self.integral = state["integral"]
