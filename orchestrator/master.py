"""The co-simulation master: the FMI 2.0 CS instances of a run, their value exchange, saved
states and observers; what advances it in time is an algorithm (algorithms.py).

Time is integer nanoseconds and the stop time is hit exactly. Algorithms (scenario
`experiment.algorithm`):

* fixed       constant step; instances may step at a multiple of it (multi-rate);
* variable    error indicator per connection: the output at the end of the step against
              the input its consumer was given, i.e. the output of time t extrapolated
              with zero order (FMUs here cannot interpolate inputs),
              |y(t+h) - y(t)| / (atol nominal + rtol |y(t+h)|), nominal the output's
              declared nominal value (FMI 2.0, default 1); a PI controller sets the next
              step, and a step with indicator > 1 is rejected and rolled back through the
              FMU state (fmi2Get/SetFMUstate) when `rollback` is on;
* richardson  step doubling: one step of 2h against two of h from the same state, their
              difference as the error estimate (the reference mode).

Coupling: Gauss-Seidel (each instance steps with the newest outputs of those before it in
`graph.stepping_order`) or Jacobi (every instance steps with the values of time t).
Observers hear of accepted steps, rejected attempts and rollbacks; rejected attempts never
enter the main series. Each accepted step carries its instances' fmi2DoStep calls
(`InstanceStep`: the communication point and step size passed, and the inputs set inside
the step, those fed by instances that stepped before in Gauss-Seidel order), so that a
replay (replay.py) drives one instance as the master did.

How a run ends (`RunSummary.status`): "finished" at stop_time; "terminated" when an FMU
ends the simulation early (fmi2Discard with fmi2Terminated, FMI 2.0 §4.2.3: the run stops
at its fmi2LastSuccessfulTime, as fmpy's simulate_fmu does); "failed" on an FMU error, a
discard no smaller step resolves, an exhausted rejection budget or steps that collapse
(`experiment.max_steps_at_min_step` accepted in a row at min_step above tolerance); and
"interrupted" on SIGINT/SIGTERM, taken between two steps (never inside an FMU call).
The error indicator watches continuous Real outputs only: discrete-time outputs (Integer,
Boolean, Enumeration, String, or variability discrete) jump by design.
"""
from __future__ import annotations

import math
import signal
import threading
import time as clock
from dataclasses import dataclass, field

from fmpy.fmi1 import FMICallException

from .graph import analyse, feedthrough
from .instance import FmuInstance

NS = 1_000_000_000
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class ComponentFailure(Exception):
    """An FMU failed (error status, or a discard that no smaller step resolves)."""


class SimulationTerminated(Exception):
    """An FMU asked to end the simulation (fmi2Terminated) at `time_ns`."""

    def __init__(self, instance: str, time_ns: int):
        super().__init__(f"{instance} ended the simulation at t = {time_ns / NS:.9g} s")
        self.instance, self.time_ns = instance, time_ns


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the run stops at the last accepted step."""

    def __init__(self, signal_number: int):
        super().__init__(f"interrupted by {signal.Signals(signal_number).name}")
        self.signal_number = signal_number


def capability_problems(scenario) -> list[str]:
    """What the experiment asks of an FMU that its modelDescription says it cannot do
    (fmi2Get/SetFMUstate for rollback and Richardson, variable communication steps)."""
    experiment, problems = scenario.experiment, []
    algorithm = experiment["algorithm"]
    needs_state = algorithm == "richardson" or (algorithm == "variable" and experiment["rollback"])
    for spec in scenario.components:
        capabilities = spec.description.coSimulation
        if needs_state and not capabilities.canGetAndSetFMUstate:
            problems.append(f"{spec.name} cannot save its state (canGetAndSetFMUstate is "
                            f"false): algorithm {algorithm} needs it (use rollback: false or "
                            "algorithm: fixed)")
        if algorithm != "fixed" and not capabilities.canHandleVariableCommunicationStepSize \
                and spec.step_multiple == 1:
            problems.append(f"{spec.name} takes fixed communication steps only "
                            "(canHandleVariableCommunicationStepSize is false): give it a "
                            "step_multiple (sampled at a fixed period) or use algorithm: fixed")
    return problems


def discrete_time(variable) -> bool:
    """An output that changes only at events or samples (FMI 2.0 variability or type)."""
    return variable.type != "Real" or variable.variability in ("discrete", "fixed", "tunable",
                                                               "constant")


def to_ns(seconds: float) -> int:
    return int(round(seconds * NS))


def group(connections, key) -> dict:
    """{key(c): [connections with that key]}, in first-seen order."""
    groups = {}
    for connection in connections:
        groups.setdefault(key(connection), []).append(connection)
    return groups


@dataclass
class InstanceStep:
    """One fmi2DoStep of an instance inside an accepted step: its own communication point
    and step (a sampled instance's step may span several of the master's), and the values
    of `Master.inputs_set_in_step[instance]` as they were set for it."""
    instance: str
    time_ns: int
    step_ns: int
    inputs: list


@dataclass
class StepRecord:
    time_ns: int          # start of the step
    step_ns: int
    error: float          # error indicator (0 for fixed steps)
    accepted: bool
    wall_time: float      # seconds spent on the attempt
    kind: str = "step"    # "step", "rejected", "discarded", "richardson-probe"
    instance_steps: list = field(default_factory=list)   # [InstanceStep] of an accepted one


@dataclass
class RunSummary:
    status: str = "running"            # "finished", "terminated", "failed", "interrupted"
    message: str = ""
    accepted_steps: int = 0
    rejected_steps: int = 0
    above_tolerance_steps: int = 0     # accepted at min_step (or budget) with indicator > 1
    signal_number: int = 0             # the signal that interrupted the run
    initialized: bool = False          # every FMU instantiated and initialised
    simulated_time: float = 0.0
    wall_time: float = 0.0
    component_time: dict = field(default_factory=dict)   # in the FMU's calls: step, get, set
    observer_time: float = 0.0

    @property
    def master_time(self) -> float:
        """Wall time neither in the FMUs' calls nor in the observers: the master's own."""
        return self.wall_time - sum(self.component_time.values()) - self.observer_time

    @property
    def real_time_factor(self) -> float:
        return self.wall_time / self.simulated_time if self.simulated_time > 0 else math.nan


class Observer:
    """Told of what the master does; override what you need."""

    def start(self, master: "Master") -> None: ...
    def step(self, record: StepRecord, values: dict) -> None: ...
    def rejected(self, record: StepRecord, values: dict | None) -> None: ...
    def rollback(self, time_ns: int, attempted_ns: int) -> None: ...
    def message(self, time_ns: int, instance: str, status: int, text: str) -> None: ...
    def finish(self, summary: RunSummary) -> None: ...


class Transfer:
    """Outputs of `source` read and set as inputs of `target`; skipped while those outputs
    are unchanged since this transfer last read them: `source` neither stepped nor
    restored (its entry in `versions`) and none of the inputs they depend on set since
    (FMI 2.0 ModelStructure: the transfers setting such an input are told to `forget`,
    `invalidates` lists them). `forget` also after a target's state is restored (its
    inputs with it)."""

    __slots__ = ("source", "target", "read", "write", "versions", "seen", "invalidates",
                 "outputs", "inputs", "input_names", "values")

    def __init__(self, source, target, read, write, versions, outputs, inputs):
        self.source, self.target, self.read, self.write = source, target, read, write
        self.versions, self.seen = versions, None
        self.outputs, self.inputs = list(outputs), set(inputs)     # the variables it moves
        self.input_names = list(inputs)                            # ... in order
        self.invalidates = ()
        self.values = None             # what it set last, in the order of `outputs`

    def __call__(self):
        versions = self.versions
        if versions[self.source] == self.seen:
            return
        self.seen = versions[self.source]
        self.values = self.read()
        self.write(self.values)
        for reader in self.invalidates:
            reader.seen = None

    def forget(self):
        self.seen = None


def notify(observers, summary: RunSummary, event, *args):
    """Call `event` on every observer, timing it into `summary.observer_time`."""
    start = clock.perf_counter()
    for observer in observers:
        getattr(observer, event)(*args)
    summary.observer_time += clock.perf_counter() - start


class Master:
    def __init__(self, scenario, observers=(), algorithm=None):
        """`algorithm`: a factory `algorithm(master)` of what advances the run
        (algorithms.py; default: the scenario's experiment.algorithm)."""
        from .algorithms import ALGORITHMS
        self.scenario = scenario
        self.algorithm = algorithm or ALGORITHMS[scenario.experiment["algorithm"]]
        self.observers = list(observers)
        self.exchange_levels, self.order = analyse(scenario.components, scenario.connections)
        self.experiment = scenario.experiment
        self.instances: dict[str, FmuInstance] = {}
        self.summary = RunSummary(component_time={c.name: 0.0 for c in scenario.components})
        # how often each instance has changed (stepped, given inputs, restored): `Transfer`
        self.versions = {c.name: 0 for c in scenario.components}
        self.transfers: list[Transfer] = []
        self.logged = scenario.logged_variables()
        self.signal_received = 0
        base_ns = to_ns(self.experiment["step"])
        # multi-rate: instances that step every step_multiple base steps (fixed), or that
        # are sampled at that period while the others step variably in between (variable)
        self.periods = {c.name: c.step_multiple * base_ns for c in scenario.components
                        if c.step_multiple > 1}
        # Gauss-Seidel: the inputs an instance is given inside a step, from the instances
        # stepped before it (the others keep their values of the step's start)
        earlier = {name: set(self.order[:k]) for k, name in enumerate(self.order)}
        jacobi = self.experiment["coupling"] == "jacobi"
        self.inputs_set_in_step = {
            c.name: [] if jacobi else [k.input for k in scenario.connections
                                       if k.target == c.name and k.source in earlier[c.name]]
            for c in scenario.components}
        self.pending_steps: list[InstanceStep] = []    # the fmi2DoStep calls of this step
        levels = sorted(set(self.exchange_levels.values()))
        self.exchange_plan = [[c for c in scenario.connections if self.exchange_levels[c] == lv]
                              for lv in levels]

    # ----- observers -------------------------------------------------------------------
    def notify(self, event, *args):
        notify(self.observers, self.summary, event, *args)

    def drain_messages(self, time_ns):
        """Hand every FMU message to the observers; the error texts, each with the name
        of its instance unless the FMU put it there itself."""
        failures = []
        for name, instance in self.instances.items():
            for status, text in instance.messages:
                self.notify("message", time_ns, name, status, text)
                if status >= 3:
                    failures.append(text if text.startswith(f"{name}:") else f"{name}: {text}")
            instance.messages.clear()
        return failures

    def warn(self, time_ns, text):
        """A message of the master's own to the observers (status warning)."""
        self.notify("message", time_ns, "master", 1, text)

    def check_interrupt(self):
        if self.signal_received:
            raise Interrupted(self.signal_received)

    # ----- value exchange ----------------------------------------------------------------
    def timed(self, name, call):
        """`call`, its wall time counted to instance `name` (an FMU computes its outputs
        when they are read, and takes its inputs when they are set)."""
        times = self.summary.component_time

        def timed_call(*args):
            start = clock.perf_counter()
            result = call(*args)
            times[name] += clock.perf_counter() - start
            return result
        return timed_call

    def reader(self, name, outputs):
        return self.timed(name, self.instances[name].reader(outputs))

    def compile_transfers(self, connections) -> list:
        """[Transfer] per (source, target) pair of `connections`."""
        pairs = group(connections, lambda c: (c.source, c.target))
        transfers = []
        for (source, target), items in pairs.items():
            outputs, inputs = [c.output for c in items], [c.input for c in items]
            transfers.append(Transfer(source, target, self.reader(source, outputs),
                                      self.timed(target, self.instances[target].writer(inputs)),
                                      self.versions, outputs, inputs))
        self.transfers += transfers
        return transfers

    def link_transfers(self):
        """Each transfer's `invalidates`: the transfers reading outputs of its target that
        depend directly on an input it sets (graph.feedthrough)."""
        direct = {spec.name: feedthrough(spec.description) for spec in self.scenario.components}
        depends = {reader: set().union(*(direct[reader.source][output]
                                         for output in reader.outputs))
                   for reader in self.transfers}
        for writer in self.transfers:
            writer.invalidates = tuple(reader for reader in self.transfers
                                       if reader.source == writer.target
                                       and not writer.inputs.isdisjoint(depends[reader]))

    def compile(self):
        """Precompute every transfer and read the loop needs (no lookups per step)."""
        self.steppers = {name: instance.stepper() for name, instance in self.instances.items()}
        # one Transfer per level and (source, target) pair, shared by the exchange of every
        # level and the inbound exchange before an instance steps (Gauss-Seidel): a value
        # read for one is not read again for the other
        self.level_transfers = [self.compile_transfers(group) for group in self.exchange_plan]
        self.inbound_transfers = {name: [transfer for level in self.level_transfers
                                         for transfer in level if transfer.target == name]
                                  for name in self.order}
        self.link_transfers()
        # where each of `inputs_set_in_step` is found: (transfer, position in its values)
        where = {(transfer.target, name): (transfer, k) for transfer in self.transfers
                 for k, name in enumerate(transfer.input_names)}
        self.set_in_step = {name: [where[name, input_name]
                                   for input_name in self.inputs_set_in_step[name]]
                            for name in self.order}
        # what the error indicator watches: the connections `experiment.watch` names, but
        # not those of sampled instances (piecewise constant by design, their jumps are
        # not coupling errors)
        watched = [c for c in self.scenario.connections
                   if c.source not in self.periods and self.scenario.watched(c)
                   and not discrete_time(self.instances[c.source].variables[c.output])]
        self.nominals = {c: float(self.instances[c.source].variables[c.output].nominal or 1.0)
                         for c in watched}
        self.coupling_readers = [
            (self.reader(source, [c.output for c in items]), items)
            for source, items in group(watched, lambda c: c.source).items()]
        # ... or their values in a snapshot, when every one is logged
        logged_outputs = {name: self.logged[name]["outputs"] for name in self.instances}
        self.coupling_in_snapshot = (
            [(c, c.source, logged_outputs[c.source].index(c.output)) for c in watched]
            if all(c.output in logged_outputs[c.source] for c in watched) else None)
        self.snapshot_readers = {
            name: (self.reader(name, self.logged[name]["inputs"] + self.logged[name]["outputs"]),
                   len(self.logged[name]["inputs"])) for name in self.instances}

    def exchange(self, transfers=None):
        """Set inputs from outputs in level order (consistent direct feedthrough)."""
        for group in (self.level_transfers if transfers is None else [transfers]):
            for transfer in group:
                transfer()

    def coupling_values(self, snapshot=None) -> dict:
        """{connection: value} of the connections the error indicator watches (taken from
        `snapshot`, one of the same time, when it has them all)."""
        if snapshot is not None and self.coupling_in_snapshot is not None:
            return {connection: snapshot[source]["outputs"][index]
                    for connection, source, index in self.coupling_in_snapshot}
        values = {}
        for read, connections in self.coupling_readers:
            values.update(zip(connections, read()))
        return values

    def snapshot(self) -> dict:
        """{instance: {"inputs": [...], "outputs": [...]}}: values of the logged variables,
        in the order of `self.logged`."""
        values = {}
        for name, (read, split) in self.snapshot_readers.items():
            row = read()
            values[name] = {"inputs": row[:split], "outputs": row[split:]}
        return values

    # ----- stepping ------------------------------------------------------------------------
    def step_instance(self, name, time_ns, step_ns):
        """fmi2DoStep of one instance; True for OK/warning, False for a discard. An error
        (or a discard with an error logged) is a ComponentFailure; a discard with
        fmi2Terminated set is SimulationTerminated at the FMU's last successful time."""
        self.versions[name] += 1
        start = clock.perf_counter()
        status = self.steppers[name](time_ns / NS, step_ns / NS)
        self.summary.component_time[name] += clock.perf_counter() - start
        if status <= 1:
            return True
        failures = self.drain_messages(time_ns)
        if failures:
            raise ComponentFailure(failures[0])
        if status > 2:
            raise ComponentFailure(f"{name}: fmi2DoStep returned fmi2{STATUS[status]} at "
                                   f"t = {time_ns / NS:.9g} s")
        instance = self.instances[name]
        if instance.terminated():
            last = instance.last_successful_time()
            end_ns = to_ns(last) if last is not None else time_ns
            raise SimulationTerminated(name, min(max(end_ns, time_ns), time_ns + step_ns))
        return False

    def step_all(self, time_ns, step_ns, sampled=None) -> bool:
        """One communication step of every instance, of `step_ns`, but those in `sampled`:
        {name: their own step now, or None if they do not step now} (multi-rate);
        False if any discarded."""
        # Inputs are consistent at `time_ns` (exchanged at the end of the last step, or
        # restored with the FMU state after a rollback).
        jacobi = self.experiment["coupling"] == "jacobi"
        for name in self.order:
            own = sampled.get(name, step_ns) if sampled else step_ns
            if own is None:
                continue
            if not jacobi:
                self.exchange(self.inbound_transfers[name])
            self.pending_steps.append(InstanceStep(name, time_ns, own, [
                transfer.values[k] for transfer, k in self.set_in_step[name]]))
            if not self.step_instance(name, time_ns, own):
                return False
        self.exchange()
        return True

    def sampled_steps(self, time_ns, next_sample) -> dict:
        """{name: own step or None} of the multi-rate instances at `time_ns`, given when
        each samples next (`next_sample`, updated)."""
        steps = {}
        for name, period in self.periods.items():
            if time_ns >= next_sample[name]:
                steps[name] = min(period, self.stop_ns - time_ns)
                next_sample[name] = time_ns + steps[name]
            else:
                steps[name] = None
        return steps

    def save_states(self):
        return {name: instance.fmu.getFMUstate() for name, instance in self.instances.items()}

    def restore_states(self, states):
        for name, state in states.items():
            self.versions[name] += 1
            self.instances[name].fmu.setFMUstate(state)
        for transfer in self.transfers:
            transfer.forget()
        self.pending_steps.clear()             # the attempt is undone

    def free_states(self, states):
        for name, state in states.items():
            self.instances[name].fmu.freeFMUstate(state)

    # ----- main loop ------------------------------------------------------------------------
    def setup(self):
        """Instantiate and initialise every FMU (its messages reach the observers, which
        are started before), then propagate the initial values."""
        start_time = self.experiment["start_time"]
        for spec in self.scenario.components:
            self.check_interrupt()
            try:
                instance = FmuInstance(spec.fmu, spec.name, description=spec.description)
            except RuntimeError as error:
                raise ComponentFailure(str(error)) from None
            self.instances[spec.name] = instance
            try:
                instance.initialize(spec.parameters, start_time, self.experiment["stop_time"])
            except FMICallException as error:
                self.fail_if_errors(self.time_ns, f"{spec.name}: initialization failed "
                                                  f"({error})")
            self.fail_if_errors(self.time_ns, None)
        self.compile()
        # initial values through every chain of connections; in initialization mode an
        # output may depend on more inputs than its step-mode dependencies (InitialUnknowns),
        # so every pass reads every output again
        for _ in self.instances:
            for transfer in self.transfers:
                transfer.forget()
            self.exchange()
        self.fail_if_errors(self.time_ns, None)
        self.summary.initialized = True

    def run(self) -> RunSummary:
        """The whole run; every ending is a status in the summary, the observers always
        hear `finish`, and every FMU is freed with its extraction folder."""
        wall_start = clock.perf_counter()
        self.time_ns = to_ns(self.experiment["start_time"])
        self.stop_ns = to_ns(self.experiment["stop_time"])
        handlers = self.catch_signals()
        started = False
        try:
            self.notify("start", self)
            started = True
            self.setup()
            self.notify("step", StepRecord(self.time_ns, 0, 0.0, True, 0.0, "initial"),
                        self.snapshot())
            self.algorithm(self).run()
            self.summary.status = "finished"
        except SimulationTerminated as ending:
            self.end_early(ending)
        except ComponentFailure as error:
            self.summary.status, self.summary.message = "failed", str(error)
        except Interrupted as error:
            self.summary.status, self.summary.signal_number = "interrupted", error.signal_number
            self.summary.message = f"{error} at t = {self.time_ns / NS:.9g} s"
        except (FMICallException, OSError) as error:
            where = "an FMU call" if isinstance(error, FMICallException) else \
                ("the log" if started else "starting the observers")
            self.summary.status, self.summary.message = "failed", f"{where}: {error}"
        finally:
            self.restore_signals(handlers)
            self.summary.simulated_time = (self.time_ns - to_ns(self.experiment["start_time"])) / NS
            failed = self.summary.status == "failed"
            for instance in self.instances.values():
                try:
                    instance.close(terminate=not failed)
                except Exception:  # noqa: BLE001 - a failed FMU may refuse terminate
                    pass
            self.summary.wall_time = clock.perf_counter() - wall_start
            self.notify("finish", self.summary)
        return self.summary

    def end_early(self, ending: SimulationTerminated):
        """An FMU ended the simulation: the last sample at its last successful time (the
        values there: every instance stepped to it when the states allowed a redo, see
        `end_on_time`, else each instance's newest values)."""
        self.drain_messages(ending.time_ns)
        self.summary.status, self.summary.message = "terminated", str(ending)
        if ending.time_ns > self.time_ns:
            self.exchange()
            self.accept(StepRecord(self.time_ns, ending.time_ns - self.time_ns, 0.0, True, 0.0,
                                   "terminated"))

    def end_on_time(self, states, ending: SimulationTerminated):
        """Redo the step that an FMU ended part-way, with every instance, up to the time
        it ended at (the instances stepped before it in this step went further)."""
        self.restore_states(states)
        self.notify("rollback", self.time_ns, ending.time_ns - self.time_ns)
        try:
            self.step_all(self.time_ns, ending.time_ns - self.time_ns)
        except SimulationTerminated:
            pass

    def catch_signals(self) -> dict:
        """SIGINT and SIGTERM set a flag the loop reads between steps (an exception raised
        inside an FMU's own Python code would become fmi2Fatal); main thread only."""
        if threading.current_thread() is not threading.main_thread():
            return {}

        def received(number, frame):
            self.signal_received = number
        return {number: signal.signal(number, received)
                for number in (signal.SIGINT, signal.SIGTERM)}

    @staticmethod
    def restore_signals(handlers):
        for number, handler in handlers.items():
            signal.signal(number, handler)

    def accept(self, record, values=None):
        self.summary.accepted_steps += 1
        self.time_ns = record.time_ns + record.step_ns
        # the fmi2DoStep calls that started in it (Richardson accepts two halves at once)
        ended = sum(1 for call in self.pending_steps if call.time_ns < self.time_ns)
        record.instance_steps = self.pending_steps[:ended]
        del self.pending_steps[:ended]
        self.notify("step", record, values if values is not None else self.snapshot())
        self.check_interrupt()

    def fail_if_errors(self, time_ns, message):
        failures = self.drain_messages(time_ns)
        if failures:
            raise ComponentFailure(failures[0])
        if message:
            raise ComponentFailure(message)
