"""The monolithic reference (`hht run SCENARIO --monolithic`): the same physics as one ODE.

The scenario's instances of role motion, arm, contact and controller are built in-process
from the same Python classes their FMUs wrap (MotionProfile, ArmDynamics, CartilageContact,
MuscleController; no FMI), set and read through their public `write`/`read`; the arm's
equations of motion are integrated by scipy (DOP853, tight tolerances) with the contact
evaluated exactly and the scapula moving as the motion's physics says at every right-hand
side (no interface linearisation, no hold, no Taylor polynomial of the scapula), and the
controller sampled and held exactly as in the co-simulation (every step x step_multiple),
reading the motion at its sample instants. The same channels are written to MCAP at every
base step.
"""
from __future__ import annotations

import time as clock

from scipy.integrate import solve_ivp

from components.arm_dynamics.fmu import ArmDynamics
from components.arm_dynamics import kernels
from components.arm_dynamics.plant import StepLoads
from components.cartilage_contact.contact import evaluate_contact
from components.cartilage_contact.fmu import CartilageContact
from components.common.arm_equations import (LINEAR_FORCE, LINEAR_MOMENT, POSITION,
                                             SCAPULA_ORDER, VELOCITY, outputs, set_scapula)
from components.motion_profile.fmu import MotionProfile
from components.muscle_controller.fmu import MuscleController

from orchestrator.graph import analyse
from orchestrator.master import NS, RunSummary, StepRecord, notify, to_ns
from orchestrator.scenario import ScenarioError

from .roles import ARM, CONTACT, CONTROLLER, MOTION, require

# the in-process class of each role's FMU (the classes the FMUs wrap)
CLASSES = {MOTION: MotionProfile, ARM: ArmDynamics, CONTACT: CartilageContact,
           CONTROLLER: MuscleController}
RELATIVE_TOLERANCE, ABSOLUTE_TOLERANCE = 1e-9, 1e-12


def exact_derivative(plant, contact, motion, muscle_force, muscle_moment):
    """f(t, y) of the arm (`kernels.derivative`) with the muscle wrench held, the contact
    wrench of eq. 5 at the current state and the scapula's beta, beta', beta'' of the
    motion's physics at t (the model's Taylor polynomial of order 2 about t)."""
    model = plant.model.copy()
    loads = StepLoads(held_force=muscle_force, held_moment=muscle_moment).packed()

    def derivative(time, state):
        set_scapula(model, time, (*motion(time).scapula[:3], *(0.0,) * (SCAPULA_ORDER - 2)))
        relative_omega = outputs(model, time, state)[0]
        wrench = evaluate_contact(contact, state[POSITION:POSITION + 3],
                                  state[VELOCITY:VELOCITY + 3], relative_omega)
        loads[LINEAR_FORCE:LINEAR_FORCE + 3] = wrench.force
        loads[LINEAR_MOMENT:LINEAR_MOMENT + 3] = wrench.moment
        return kernels.derivative(model, loads, time, state)
    return derivative


class MonolithicRun:
    """Duck-types the parts of `Master` that observers use (logged, time_ns, stop_ns)."""

    def __init__(self, scenario, observers=()):
        self.scenario = scenario
        self.observers = list(observers)
        roles = scenario.roles()
        try:
            require(roles, CLASSES, f"{scenario.path}: --monolithic")
        except ValueError as error:
            raise ScenarioError(str(error)) from None
        self.specs = {role: scenario.component(roles[role]) for role in CLASSES}
        others = [c.name for c in scenario.components if c.role not in CLASSES]
        if others:
            raise ScenarioError(f"{scenario.path}: --monolithic has the physics of the roles "
                                f"{', '.join(CLASSES)} only, not of {', '.join(others)}")
        self.slaves = {}
        for role, spec in self.specs.items():
            cls = CLASSES[role]
            identifier = spec.description.coSimulation.modelIdentifier
            if identifier != cls.__name__:
                raise ScenarioError(f"{scenario.path}: --monolithic builds {cls.__name__} "
                                    f"in-process for role {role}, but {spec.name} is "
                                    f"{identifier}")
            slave = cls(instance_name=spec.name)
            slave.enter_initialization_mode()
            for name, value in spec.parameters.items():
                slave.write(name, value)
            slave.exit_initialization_mode()
            if slave.failure:
                raise ScenarioError(slave.failure)
            self.slaves[role] = slave
        self.logged = scenario.logged_variables()
        self.summary = RunSummary(component_time={s.name: 0.0 for s in scenario.components})
        levels, _ = analyse(scenario.components, scenario.connections)
        by_name = {self.specs[k].name: slave for k, slave in self.slaves.items()}
        self.transfers = [(c, by_name[c.source], by_name[c.target])
                          for c in sorted(scenario.connections, key=levels.get)]

    def notify(self, event, *args):
        notify(self.observers, self.summary, event, *args)

    def exchange(self):
        """Inputs of every slave from the others' outputs, in the master's dependency
        order (graph.analyse), so every direct-feedthrough output is current."""
        self.slaves[ARM].state_changed()                    # its state was set directly
        for connection, source, target in self.transfers:
            target.write(connection.input, source.read(connection.output))

    def snapshot(self):
        values = {}
        for role, slave in self.slaves.items():
            name = self.specs[role].name
            values[name] = {kind: [slave.read(v) for v in self.logged[name][kind]]
                            for kind in ("inputs", "outputs")}
        return values

    def run(self) -> RunSummary:
        wall = clock.perf_counter()
        experiment = self.scenario.experiment
        arm, controller = self.slaves[ARM], self.slaves[CONTROLLER]
        contact = self.slaves[CONTACT].contact
        motion = self.slaves[MOTION]
        plant = arm.plant
        self.time_ns, self.stop_ns = to_ns(experiment["start_time"]), to_ns(experiment["stop_time"])
        step_ns = to_ns(experiment["step"])
        sample_ns = step_ns * self.specs[CONTROLLER].step_multiple
        plant.time = self.time_ns / NS
        controller.time = motion.time = plant.time
        for _ in self.slaves:             # initial values through every chain, as the master
            self.exchange()
        self.summary.initialized = True
        self.notify("start", self)
        self.notify("step", StepRecord(self.time_ns, 0, 0.0, True, 0.0, "initial"),
                    self.snapshot())
        try:
            while self.time_ns < self.stop_ns:
                end_ns = min(self.time_ns + sample_ns, self.stop_ns)
                start = clock.perf_counter()
                if not controller.do_step(self.time_ns / NS, (end_ns - self.time_ns) / NS):
                    raise RuntimeError(controller.failure)
                command = controller.command
                self.summary.component_time[self.specs[CONTROLLER].name] += (
                    clock.perf_counter() - start)
                derivative = exact_derivative(plant, contact, motion.motion, command.force,
                                              command.moment)
                start = clock.perf_counter()
                solution = solve_ivp(derivative, (self.time_ns / NS, end_ns / NS), plant.state,
                                     method="DOP853", rtol=RELATIVE_TOLERANCE,
                                     atol=ABSOLUTE_TOLERANCE, dense_output=True)
                if not solution.success:
                    raise RuntimeError(f"monolithic integration failed: {solution.message}")
                self.summary.component_time[self.specs[ARM].name] += (
                    clock.perf_counter() - start)
                plant.stats.accepted += int(solution.t.size - 1)
                points = list(range(self.time_ns + step_ns, end_ns, step_ns)) + [end_ns]
                previous = self.time_ns
                for point in points:
                    plant.time = point / NS
                    plant.state = solution.y[:, -1] if point == end_ns else solution.sol(point / NS)
                    if not motion.do_step(previous / NS, (point - previous) / NS):
                        raise RuntimeError(motion.failure)
                    self.exchange()
                    self.summary.accepted_steps += 1
                    self.time_ns = point
                    self.notify("step", StepRecord(previous, point - previous, 0.0, True, 0.0),
                                self.snapshot())
                    previous = point
            self.summary.status = "finished"
        except KeyboardInterrupt:
            self.summary.status, self.summary.message = "interrupted", "interrupted by the user"
        except Exception as error:  # noqa: BLE001 - reported like a failing component
            self.summary.status, self.summary.message = "failed", str(error)
        self.summary.simulated_time = (self.time_ns - to_ns(experiment["start_time"])) / NS
        self.summary.wall_time = clock.perf_counter() - wall
        self.notify("finish", self.summary)
        return self.summary
