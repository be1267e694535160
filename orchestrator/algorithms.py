"""The master algorithms (scenario `experiment.algorithm`): how a run advances in time.

Each algorithm drives a `master.Master` (the instances, the value exchange, the saved
states and the observers: libcosim's split of algorithm, slaves and observers) from its
start to its stop time, ending on the exact stop time in integer nanoseconds:

* FixedStep    constant steps, multi-rate instances at multiples of them;
* VariableStep error indicator per watched connection (the output at the end of the step
               against the zero-order extrapolation its consumer was given), PI step control,
               rejected steps rolled back through the FMU states;
* Richardson   step doubling: one step of 2h against two of h from the same state.
"""
from __future__ import annotations

import math
import time as clock

from .master import NS, ComponentFailure, SimulationTerminated, StepRecord, to_ns

PI_INTEGRAL, PI_PROPORTIONAL, SAFETY = 0.3, 0.4, 0.9   # Gustafsson PI, estimate O(h)
MIN_FACTOR, MAX_FACTOR = 0.2, 2.0


def error_indicator(predicted: dict, actual: dict, nominals: dict, atol, rtol) -> float:
    """max over connections of |actual - predicted| / (atol nominal + rtol |actual|)."""
    worst = 0.0
    for connection, guess in predicted.items():
        value = actual[connection]
        if isinstance(value, (bool, str)):
            continue
        worst = max(worst, abs(value - guess)
                    / (atol * nominals[connection] + rtol * abs(value)))
    return worst


class Algorithm:
    """Advances a master's run; `run()` returns at the stop time or raises how it ended
    (ComponentFailure, SimulationTerminated, master.Interrupted)."""

    def __init__(self, master):
        self.master = master
        self.experiment = master.experiment

    def run(self) -> None:
        raise NotImplementedError


class FixedStep(Algorithm):
    """Constant communication steps of experiment.step."""

    def run(self):
        m = self.master
        step_ns = to_ns(self.experiment["step"])
        next_sample = dict.fromkeys(m.periods, m.time_ns)
        while m.time_ns < m.stop_ns:
            start = clock.perf_counter()
            h = min(step_ns, m.stop_ns - m.time_ns)
            ok = m.step_all(m.time_ns, h, m.sampled_steps(m.time_ns, next_sample))
            m.fail_if_errors(m.time_ns, None if ok else
                             f"an FMU discarded the step at t = {m.time_ns / NS:.9g} s "
                             "(fixed steps cannot retry it)")
            m.accept(StepRecord(m.time_ns, h, 0.0, True, clock.perf_counter() - start))


class StepControl(Algorithm):
    """What the error-controlled algorithms share: the PI step proposal, the step bounds
    and the count of steps accepted above tolerance."""

    def __init__(self, master):
        super().__init__(master)
        self.above_in_a_row = 0        # accepted steps above tolerance in a row (collapse)

    def propose(self, h, error, previous_error):
        error = max(error, 1e-10)
        factor = SAFETY * error ** -PI_INTEGRAL * (previous_error / error) ** PI_PROPORTIONAL
        return h * min(MAX_FACTOR, max(MIN_FACTOR, factor))

    def clip(self, h):
        m = self.master
        experiment = self.experiment
        h = min(max(h, to_ns(experiment["min_step"])), to_ns(experiment["max_step"]))
        return max(1, min(int(h), m.stop_ns - m.time_ns))

    def track_tolerance(self, error, why):
        """Before accepting a step: one with indicator > 1 (accepted for `why`) is counted
        and warned about at the first; `max_steps_at_min_step` of them in a row fail the
        run (collapsed steps); one within tolerance ends the row."""
        m = self.master
        if error <= 1.0:
            self.above_in_a_row = 0
            return
        m.summary.above_tolerance_steps += 1
        self.above_in_a_row += 1
        if m.summary.above_tolerance_steps == 1:
            m.warn(m.time_ns, f"step at t = {m.time_ns / NS:.9g} s accepted with error "
                              f"indicator {error:.4g} > 1 ({why}); later ones are counted in "
                              "the run summary")
        limit = self.experiment["max_steps_at_min_step"]
        if self.above_in_a_row > limit:
            raise ComponentFailure(
                f"steps collapsed at t = {m.time_ns / NS:.9g} s: {self.above_in_a_row} steps "
                f"in a row accepted with the error indicator above 1 ({why}; min_step "
                f"{self.experiment['min_step']:g} s, experiment.max_steps_at_min_step = "
                f"{limit})")


class VariableStep(StepControl):
    """Variable steps; multi-rate instances keep their sample instants (the steps end on
    them) and their outputs, discrete in time, are left out of the error indicator, which
    watches the connected continuous outputs `experiment.watch` names."""

    def run(self):
        m = self.master
        experiment = self.experiment
        atol, rtol = experiment["absolute_tolerance"], experiment["relative_tolerance"]
        rollback = experiment["rollback"]
        h = self.clip(to_ns(experiment["step"]))
        previous_error, rejections = 1.0, 0
        next_sample = dict.fromkeys(m.periods, m.time_ns)
        held = m.coupling_values()
        while m.time_ns < m.stop_ns:
            start = clock.perf_counter()
            states = m.save_states() if rollback else None
            sample_times = dict(next_sample)
            sampled = m.sampled_steps(m.time_ns, sample_times)
            taken = min([h] + [t - m.time_ns for t in sample_times.values()])
            try:
                ok = m.step_all(m.time_ns, taken, sampled)
            except SimulationTerminated as ending:
                if states and m.time_ns < ending.time_ns < m.time_ns + taken:
                    m.end_on_time(states, ending)
                m.free_states(states or {})
                raise
            except BaseException:
                m.free_states(states or {})
                raise
            values = m.snapshot() if ok else None
            actual = m.coupling_values(values) if ok else None
            error = error_indicator(held, actual, m.nominals, atol, rtol) if ok else math.inf
            at_minimum = taken <= to_ns(experiment["min_step"])
            budget_left = rejections < experiment["max_rejections"]
            if error > 1.0 and rollback and not at_minimum and budget_left:
                record = StepRecord(m.time_ns, taken, error, False,
                                    clock.perf_counter() - start,
                                    "rejected" if ok else "discarded")
                m.restore_states(states)
                m.free_states(states)
                m.summary.rejected_steps += 1
                rejections += 1
                m.notify("rejected", record, values)
                m.notify("rollback", m.time_ns, taken)
                h = self.clip(self.propose(taken, error, previous_error) if ok else taken // 4)
                continue
            m.free_states(states or {})
            if not ok:
                why = ("no rollback" if not rollback else "at min_step" if at_minimum else
                       f"max_rejections ({experiment['max_rejections']}) exhausted")
                raise ComponentFailure(f"an FMU discarded the step at t = "
                                       f"{m.time_ns / NS:.9g} s ({why})")
            m.fail_if_errors(m.time_ns, None)
            self.track_tolerance(error, "no rollback" if not rollback else "at min_step"
                                 if at_minimum else "max_rejections exhausted")
            next_sample = sample_times
            m.accept(StepRecord(m.time_ns, taken, error, True, clock.perf_counter() - start),
                     values)
            held = actual
            rejections = 0
            # a step cut short by a sample instant does not shrink the next one
            h_next = max(self.propose(taken, error, previous_error),
                         h if taken < h and error <= 1.0 else 0)
            previous_error = max(error, 1e-4)
            if m.time_ns < m.stop_ns:
                h = self.clip(h_next)


class Richardson(StepControl):
    """Step doubling (the reference mode)."""

    def run(self):
        m = self.master
        experiment = self.experiment
        atol, rtol = experiment["absolute_tolerance"], experiment["relative_tolerance"]
        h = self.clip(to_ns(experiment["step"]))
        previous_error = 1.0
        while m.time_ns < m.stop_ns:
            start = clock.perf_counter()
            half = max(1, h // 2)
            states = m.save_states()
            try:
                full_ok = m.step_all(m.time_ns, 2 * half)
                full = m.coupling_values() if full_ok else None
                probe = StepRecord(m.time_ns, 2 * half, 0.0, False,
                                   clock.perf_counter() - start, "richardson-probe")
                m.notify("rejected", probe, m.snapshot() if full_ok else None)
                m.restore_states(states)
                m.notify("rollback", m.time_ns, 2 * half)
                ok = m.step_all(m.time_ns, half)
                m.fail_if_errors(m.time_ns, None if ok else "an FMU discarded a half step")
                first_half = StepRecord(m.time_ns, half, 0.0, True,
                                        clock.perf_counter() - start)
                first_values = m.snapshot()
                ok = m.step_all(m.time_ns + half, half)
                m.fail_if_errors(m.time_ns, None if ok else "an FMU discarded a half step")
            except BaseException:
                m.free_states(states)
                raise
            error = (error_indicator(full, m.coupling_values(), m.nominals, atol, rtol)
                     if full_ok else math.inf)
            at_minimum = h <= to_ns(experiment["min_step"])
            if error > 1.0 and not at_minimum:
                m.restore_states(states)
                m.free_states(states)
                m.summary.rejected_steps += 1
                m.notify("rollback", m.time_ns, 2 * half)
                h = self.clip(self.propose(h, error, previous_error))
                continue
            m.free_states(states)
            self.track_tolerance(error, "at min_step")
            first_half.error = error
            m.accept(first_half, first_values)
            m.accept(StepRecord(m.time_ns, half, error, True, clock.perf_counter() - start))
            h_next = 2 * self.propose(half, error, previous_error)
            previous_error = max(error, 1e-4)
            if m.time_ns < m.stop_ns:
                h = self.clip(h_next)


ALGORITHMS = {"fixed": FixedStep, "variable": VariableStep, "richardson": Richardson}
