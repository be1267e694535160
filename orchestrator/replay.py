"""`hht replay LOG --component INSTANCE [--fmu OTHER.fmu] [--set name=value]
[--tolerance REL] [--ignore OUTPUT]`.

Drives one component alone with the inputs recorded in a log and compares its outputs
with the recorded ones: the regression check for a swapped component. For each recorded
step [t_k-1, t_k] the instance gets the inputs recorded at t_k-1, steps, gets the inputs
recorded at t_k (so that direct-feedthrough outputs refer to t_k, as in the log) and its
outputs are compared with those recorded at t_k. That is exact for a stateless component
and for Jacobi runs; for a stateful instance stepped after others in Gauss-Seidel order the
inputs it saw inside the step were partly newer, which shows up as small differences.
The verdict: every output's max |replayed - recorded| / max |recorded| within the stated
tolerance (default 0: bit-identical), outputs matching --ignore left out (wall-clock ones
such as the controller's qp_solve_time).
"""
from __future__ import annotations

import fnmatch
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .instance import open_instance
from .errors import UserError
from .mcap_log import LogError, read_log
from .units import display
from .scenario import number_problem, parameter_value_problem, parse_override
from .yaml_input import cut, shorten


class ReplayError(UserError):
    """The log lacks the component, or the FMU does not fit the recorded channels."""


@dataclass
class ChannelDifference:
    name: str
    max_abs: float        # in the output's SI unit
    max_rel: float        # max |difference| / max |recorded| over the channel
    unit: str = "1"


def replay(log_path, instance_name, fmu=None, overrides=()) -> tuple[list, np.ndarray, dict,
                                                                     str]:
    """(differences per output, times, {output: (recorded, replayed)}, the log's state)."""
    try:
        contents = read_log(log_path)
    except LogError as error:
        raise ReplayError(str(error)) from None
    if not contents.ours or "scenario.resolved.json" not in contents.attachments:
        raise ReplayError(f"{log_path}: not a complete log of hht-cosim (no resolved scenario)")
    topics = {c.topic: c for c in contents.channels.values()}
    inputs_topic, outputs_topic = f"/{instance_name}/inputs", f"/{instance_name}/outputs"
    if outputs_topic not in topics:
        known = sorted({t.split("/")[1] for t in topics if t.endswith("/outputs")})
        raise ReplayError(f"{log_path}: no instance {instance_name!r} in the log "
                          f"(instances: {', '.join(known)})")
    resolved = json.loads(contents.attachments["scenario.resolved.json"])
    spec = next(c for c in resolved["components"] if c["name"] == instance_name)
    path = Path(fmu) if fmu else Path(spec["fmu"])
    if not path.is_file():
        raise ReplayError(f"{path}: no such FMU")
    times, recorded_inputs = (contents.series(inputs_topic) if inputs_topic in topics
                              else (contents.series(outputs_topic)[0], {}))
    output_times, recorded_outputs = contents.series(outputs_topic)
    if len(output_times) != len(times):          # a truncated log: channels cut apart
        count = min(len(output_times), len(times))
        times = times[:count]
        recorded_inputs = {k: v[:count] for k, v in recorded_inputs.items()}
        recorded_outputs = {k: v[:count] for k, v in recorded_outputs.items()}
    instance = open_instance(path, instance_name)     # FMI 2.0 or 3.0
    variables = instance.variables
    missing = [n for n in recorded_inputs if n not in variables
               or variables[n].causality != "input"]
    if missing:
        instance.close()
        raise ReplayError(f"{path}: the FMU has no input(s) {', '.join(missing[:5])} recorded "
                          f"for {instance_name}")
    parameters = dict(spec.get("parameters", {}))
    for text in overrides:
        _, name, value = parse_override(f"{instance_name}.{text}")
        problem = override_problem(variables, instance_name, name, value)
        if problem:
            instance.close()
            raise ReplayError(f"--set {cut(text)}: {problem}")
        parameters[name] = value
    parameters = {k: v for k, v in parameters.items() if k in variables}
    outputs = [n for n in recorded_outputs if n in variables]
    start = resolved["experiment"]["start_time"]
    instance.initialize(parameters, start, resolved["experiment"]["stop_time"])
    input_names = list(recorded_inputs)
    write = instance.writer(input_names)
    read = instance.reader(outputs)
    # Strings and Binary as recorded (numpy's bytes type would drop trailing NUL bytes)
    columns = [recorded_inputs[n] if variables[n].type in ("String", "Binary")
               else np.array(recorded_inputs[n]) for n in input_names]
    replayed = np.empty((len(times), len(outputs)), dtype=object)
    k = 0                                       # the sample a failure is reported at
    try:
        write([c[0] for c in columns])
        replayed[0] = read()
        for k in range(1, len(times)):
            write([c[k - 1] for c in columns])
            instance.fmu.doStep(times[k - 1], times[k] - times[k - 1])
            write([c[k] for c in columns])
            replayed[k] = read()
    except Exception as error:  # noqa: BLE001 - the FMU failed: say where
        raise ReplayError(f"{path}: failed at t = {times[k]:.6g} s: "
                          + ("; ".join(instance.errors()) or str(error))) from None
    finally:
        instance.close()
    differences, pairs = [], {}
    for j, name in enumerate(outputs):
        ours = replayed[:, j]
        if variables[name].type in ("String", "Binary"):    # a mismatch counts 1
            recorded = np.empty(len(times), dtype=object)
            recorded[:] = recorded_outputs[name]
            difference = (ours != recorded).astype(float)
            scale = 1.0
        else:                                   # an FMI 3.0 array: its largest difference
            recorded = np.array(recorded_outputs[name], dtype=float)
            ours = np.array(list(ours), dtype=float)
            difference = np.abs(ours - recorded).reshape(len(times), -1).max(axis=1)
            scale = float(np.abs(recorded).max())
        differences.append(ChannelDifference(name, float(difference.max()),
                                             float(difference.max()) / scale if scale else
                                             float(difference.max()),
                                             getattr(variables[name], "unit", None) or "1"))
        pairs[name] = (recorded, ours)
    return differences, np.array(times), pairs, contents.state()


def override_problem(variables, instance_name, name, value) -> str | None:
    """Why `--set name=value` cannot go to this FMU (the scenario loader's own checks)."""
    variable = variables.get(name)
    if variable is None or variable.causality != "parameter":
        return f"{instance_name} has no parameter {shorten(name)}"
    not_finite = number_problem(value)
    return not_finite[1] if not_finite else parameter_value_problem(variable, value)


def verdict(differences, tolerance=0.0, ignore=()) -> tuple[bool, str]:
    """(passed, one line): every output not matching an `ignore` pattern within the
    relative `tolerance` (0: bit-identical)."""
    judged = [d for d in differences if not any(fnmatch.fnmatchcase(d.name, p) for p in ignore)]
    if not judged:
        raise ReplayError(f"--ignore {' '.join(ignore)}: leaves none of the "
                          f"{len(differences)} outputs to judge")
    failed = sorted((d for d in judged if not d.max_rel <= tolerance), key=lambda d: -d.max_rel)
    criterion = "bit-identical" if tolerance == 0.0 else f"within a relative {tolerance:g}"
    left_out = f" ({len(differences) - len(judged)} ignored)" if len(judged) < len(differences) \
        else ""
    if not failed:
        return True, f"PASS: all {len(judged)} outputs {criterion}{left_out}"
    worst = ", ".join(f"{d.name} {d.max_rel:.3g}" for d in failed[:3])
    return False, (f"FAIL: {len(failed)} of {len(judged)} outputs not {criterion}{left_out}; "
                   f"worst relative differences: {worst}")


def plot(times, pairs, differences, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    worst = sorted(differences, key=lambda d: -d.max_rel)[:4]
    figure, axes = plt.subplots(len(worst) or 1, 1, figsize=(7, 2.2 * max(len(worst), 1)),
                                squeeze=False)
    for axis, item in zip(axes[:, 0], worst):
        recorded, replayed = pairs[item.name]
        if recorded.dtype == object:            # a String output: mismatches, not drawn
            axis.set_ylabel(item.name, fontsize=7)
            continue
        factor, unit = display(item.unit)       # mm, deg, MPa at the edge
        axis.plot(times, recorded * factor, label="recorded")
        axis.plot(times, replayed.astype(float) * factor, "--", label="replayed")
        axis.set_ylabel(f"{item.name}\n[{unit}]", fontsize=7)
        axis.legend(fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
