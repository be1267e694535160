"""Scenario files: YAML -> a checked, resolved `Scenario` (or one clear error line).

A scenario names FMU instances (a component of this project, built on demand, or a path to
any FMI 2.0 CS FMU), their parameters, the connections between them, the experiment
(algorithm and its settings) and what to log. Validation uses the JSON Schema below (also
written for editors by `hht schema`) and then the FMUs' modelDescriptions: every error
names the file, the line and the field.
"""
from __future__ import annotations

import copy
import fnmatch
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from fmpy import read_model_description
from jsonschema import Draft202012Validator

from .build import BuildError, discover, ensure_built
from .errors import UserError

NUMBER = {"type": "number"}
POSITIVE = {"type": "number", "exclusiveMinimum": 0}
SCALAR = {"type": ["number", "integer", "boolean", "string"]}
CONNECTION = r"^\s*[A-Za-z_][\w]*\.[\w{},\[\]]+\s*->\s*[A-Za-z_][\w]*\.[\w{},\[\]]+\s*$"

SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "hht-cosim scenario",
    "type": "object",
    "additionalProperties": False,
    "required": ["components", "experiment"],
    "properties": {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "components": {
            "type": "array", "minItems": 1,
            "items": {
                "type": "object", "additionalProperties": False,
                "required": ["name", "fmu"],
                "properties": {
                    "name": {"type": "string", "pattern": r"^[A-Za-z_]\w*$"},
                    "fmu": {"type": "string", "description":
                            "component model identifier (built by hht build) or .fmu path"},
                    "parameters": {"type": "object", "additionalProperties": SCALAR},
                    "step_multiple": {"type": "integer", "minimum": 1, "description":
                                      "steps every k base steps (multi-rate; with algorithm "
                                      "variable: sampled every k x step, the others "
                                      "stepping variably between its sample instants)"},
                },
            },
        },
        "connections": {
            "type": "array",
            "items": {"type": "string", "pattern": CONNECTION, "description":
                      "'a.out -> b.in'; {x,y,z} expands on both sides in parallel"},
        },
        "experiment": {
            "type": "object", "additionalProperties": False,
            "required": ["stop_time", "step"],
            "properties": {
                "start_time": NUMBER,
                "stop_time": NUMBER,
                "algorithm": {"enum": ["fixed", "variable", "richardson"]},
                "coupling": {"enum": ["gauss-seidel", "jacobi"]},
                "step": POSITIVE,
                "min_step": POSITIVE,
                "max_step": POSITIVE,
                "relative_tolerance": POSITIVE,
                "absolute_tolerance": POSITIVE,
                "rollback": {"type": "boolean"},
                "max_rejections": {"type": "integer", "minimum": 0},
                "max_steps_at_min_step": {"type": "integer", "minimum": 1, "description":
                                          "the run fails when this many steps in a row are "
                                          "accepted at min_step above tolerance (collapse)"},
                "watch": {"type": "array", "items": {"type": "string"}, "description":
                          "connected outputs the error indicator (variable, richardson) "
                          "watches ('instance.output' glob patterns; default all)"},
            },
        },
        "logging": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "output": {"type": "string"},
                "include": {"type": "array", "items": {"type": "string"}},
                "exclude": {"type": "array", "items": {"type": "string"}},
                "decimation": {"type": "integer", "minimum": 1},
                "scene": {"type": "boolean"},
                "scene_interval": POSITIVE,
            },
        },
    },
}

EXPERIMENT_DEFAULTS = dict(start_time=0.0, algorithm="fixed", coupling="gauss-seidel",
                           relative_tolerance=1e-3, absolute_tolerance=1e-6, rollback=True,
                           max_rejections=50, max_steps_at_min_step=100, watch=["*"])
LOGGING_DEFAULTS = dict(include=["*"], exclude=[], decimation=1, scene=False,
                        scene_interval=0.02)


class ScenarioLoader(yaml.SafeLoader):
    """yaml.safe_load, but '1e-3' is a float (PyYAML's YAML 1.1 floats need a dot)."""


ScenarioLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                   |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def safe_load(text):
    return yaml.load(text, Loader=ScenarioLoader)  # noqa: S506 - a SafeLoader subclass


class ScenarioError(UserError):
    """An invalid scenario: the message is one line naming file, line and field."""


@dataclass(frozen=True)
class Connection:
    source: str            # instance
    output: str
    target: str
    input: str

    def __str__(self):
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


@dataclass
class ComponentSpec:
    name: str
    fmu: Path
    description: object            # fmpy ModelDescription
    parameters: dict = field(default_factory=dict)
    step_multiple: int = 1


@dataclass
class Scenario:
    path: Path
    text: str                      # the file as given
    name: str
    components: list
    connections: list
    experiment: dict
    logging: dict
    resolved: dict                 # the scenario after defaults, overrides, expansion

    def component(self, name) -> ComponentSpec:
        return next(c for c in self.components if c.name == name)

    def logged(self, instance: str, variable: str) -> bool:
        name = f"{instance}.{variable}"
        return (any(fnmatch.fnmatchcase(name, p) for p in self.logging["include"])
                and not any(fnmatch.fnmatchcase(name, p) for p in self.logging["exclude"]))

    def watched(self, connection) -> bool:
        """Does the error indicator watch this connection's output?"""
        name = f"{connection.source}.{connection.output}"
        return any(fnmatch.fnmatchcase(name, p) for p in self.experiment["watch"])

    def logged_variables(self) -> dict:
        """{instance: {"inputs": [names], "outputs": [names]}} of the logged variables, in
        modelDescription order."""
        return {spec.name: {kind: [v.name for v in spec.description.modelVariables
                                   if v.causality == causality and self.logged(spec.name, v.name)]
                            for kind, causality in (("inputs", "input"), ("outputs", "output"))}
                for spec in self.components}


class _Located:
    """Maps a JSON-path-like key sequence to the YAML line it came from."""

    def __init__(self, path: Path, text: str):
        self.path = path
        self.root = yaml.compose(text, Loader=ScenarioLoader)

    def line(self, keys) -> int:
        node = self.root
        for key in keys:
            if isinstance(node, yaml.MappingNode):
                match = [v for k, v in node.value if k.value == key]
                if not match:
                    break
                node = match[0]
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) \
                    and key < len(node.value):
                node = node.value[key]
            else:
                break
        return node.start_mark.line + 1 if node is not None else 1

    def error(self, keys, message) -> ScenarioError:
        field_name = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in keys)
        return ScenarioError(f"{self.path}:{self.line(keys)}: {field_name.lstrip('.') or '(top)'}"
                             f": {message}")


def expand(pattern: str) -> list[str]:
    """'head_{x,y,z}' -> ['head_x', 'head_y', 'head_z'] (several groups: product)."""
    parts = re.split(r"\{([^{}]*)\}", pattern)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def parse_override(text: str):
    """'instance.parameter=value' -> (instance, parameter, value parsed as YAML scalar)."""
    match = re.fullmatch(r"([A-Za-z_]\w*)\.([\w\[\],.]+)=(.*)", text)
    if not match:
        raise ScenarioError(f"--set {text}: expected instance.parameter=value")
    try:
        value = safe_load(match.group(3))
    except yaml.YAMLError:
        value = match.group(3)
    return match.group(1), match.group(2), value


def resolve_fmu(reference: str, base: Path) -> Path:
    identifiers = {c.model_identifier for c in discover()}
    if reference in identifiers:
        return ensure_built(reference)
    candidate = Path(reference)
    if not candidate.is_absolute():
        candidate = (base / candidate).resolve()
    if candidate.suffix != ".fmu" or not candidate.is_file():
        raise FileNotFoundError(f"no FMU at {candidate} and no component named {reference!r}"
                                f" (components: {', '.join(sorted(identifiers))})")
    return candidate


def load_scenario(path, overrides=(), output=None) -> Scenario:
    """Read, validate and resolve a scenario file; raise ScenarioError on any mistake."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read scenario ({error.strerror})") from None
    try:
        data = safe_load(text)
        located = _Located(path, text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = f"{mark.line + 1}" if mark else "?"
        raise ScenarioError(f"{path}:{line}: not valid YAML "
                            f"({getattr(error, 'problem', None) or error})") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}:1: (top): a scenario must be a mapping")
    errors = sorted(Draft202012Validator(SCHEMA).iter_errors(data),
                    key=lambda e: (len(e.absolute_path), str(e.absolute_path)))
    if errors:
        error = errors[0]
        keys = list(error.absolute_path)
        if error.validator == "additionalProperties":      # point at the unexpected key
            allowed = error.schema.get("properties", {})
            keys += [next(k for k in error.instance if k not in allowed)]
            raise located.error(keys, "unknown field (allowed: " + ", ".join(allowed) + ")")
        raise located.error(keys, error.message)

    resolved = copy.deepcopy(data)
    experiment = {**EXPERIMENT_DEFAULTS, **data["experiment"]}
    experiment.setdefault("min_step", experiment["step"] * 1e-3)
    experiment.setdefault("max_step", experiment["step"] * 100.0)
    logging = {**LOGGING_DEFAULTS, **data.get("logging", {})}
    if output is not None:
        logging["output"] = str(output)
    logging.setdefault("output", str(Path("logs") / f"{data.get('name', path.stem)}.mcap"))
    resolved["experiment"], resolved["logging"] = experiment, logging
    if experiment["stop_time"] <= experiment["start_time"]:
        raise located.error(["experiment", "stop_time"], "must be after start_time")

    components, names = [], set()
    for index, item in enumerate(data["components"]):
        if item["name"] in names:
            raise located.error(["components", index, "name"], f"duplicate instance {item['name']!r}")
        names.add(item["name"])
        try:
            fmu = resolve_fmu(item["fmu"], path.parent)
            description = read_model_description(str(fmu))
        except (FileNotFoundError, BuildError) as error:
            raise located.error(["components", index, "fmu"], str(error)) from None
        except Exception as error:  # noqa: BLE001 - any unreadable FMU
            raise located.error(["components", index, "fmu"],
                                f"not a readable FMU: {error}") from None
        if description.coSimulation is None:
            raise located.error(["components", index, "fmu"], "not a co-simulation FMU")
        multiple = item.get("step_multiple", 1)
        if multiple > 1 and experiment["algorithm"] == "richardson":
            raise located.error(["components", index, "step_multiple"],
                                "multi-rate needs algorithm: fixed or variable")
        spec = ComponentSpec(item["name"], fmu, description, dict(item.get("parameters", {})),
                             multiple)
        variables = {v.name: v for v in description.modelVariables}
        for name, value in spec.parameters.items():
            if name not in variables or variables[name].causality != "parameter":
                raise located.error(["components", index, "parameters", name],
                                    f"{spec.name} has no parameter {name!r}")
            problem = parameter_value_problem(variables[name], value)
            if problem:
                raise located.error(["components", index, "parameters", name], problem)
        components.append(spec)
        resolved["components"][index]["fmu"] = str(fmu)

    by_name = {c.name: c for c in components}
    for text_override in overrides:
        instance, name, value = parse_override(text_override)
        if instance in ("experiment", "logging"):
            section = experiment if instance == "experiment" else logging
            allowed = SCHEMA["properties"][instance]["properties"]
            if name not in allowed:
                raise ScenarioError(f"--set {text_override}: {instance} has no field {name!r}")
            errors = list(Draft202012Validator(allowed[name]).iter_errors(value))
            if errors:
                raise ScenarioError(f"--set {text_override}: {errors[0].message}")
            section[name] = value
            continue
        if instance not in by_name:
            raise ScenarioError(f"--set {text_override}: no instance {instance!r} in {path}")
        variables = {v.name: v for v in by_name[instance].description.modelVariables}
        if name not in variables or variables[name].causality != "parameter":
            raise ScenarioError(f"--set {text_override}: {instance} has no parameter {name!r}")
        problem = parameter_value_problem(variables[name], value)
        if problem:
            raise ScenarioError(f"--set {text_override}: {problem}")
        by_name[instance].parameters[name] = value
        index = [c.name for c in components].index(instance)
        resolved["components"][index].setdefault("parameters", {})[name] = value

    connections, driven = [], {}
    for index, line in enumerate(data.get("connections", [])):
        left, right = (side.strip() for side in line.split("->"))
        source, output_pattern = left.split(".", 1)
        target, input_pattern = right.split(".", 1)
        outputs, inputs = expand(output_pattern), expand(input_pattern)
        if len(outputs) != len(inputs):
            raise located.error(["connections", index],
                                f"{len(outputs)} outputs but {len(inputs)} inputs")
        for output_name, input_name in zip(outputs, inputs):
            connection = Connection(source, output_name, target, input_name)
            check_connection(connection, by_name, located, ["connections", index])
            if (target, input_name) in driven:
                raise located.error(["connections", index], f"{target}.{input_name} is already"
                                    f" driven by {driven[(target, input_name)]}")
            driven[(target, input_name)] = connection
            connections.append(connection)
    resolved["connections"] = [str(c) for c in connections]
    if experiment["watch"] != EXPERIMENT_DEFAULTS["watch"]:
        sources = {f"{c.source}.{c.output}" for c in connections}
        for index, pattern in enumerate(experiment["watch"]):
            if not fnmatch.filter(sources, pattern):
                message = f"{pattern!r} matches no connected output"
                if experiment["watch"] == data["experiment"].get("watch"):
                    raise located.error(["experiment", "watch", index], message)
                raise ScenarioError(f"--set experiment.watch: {message}")
    return Scenario(path, text, data.get("name", path.stem), components, connections,
                    experiment, logging, resolved)


def parameter_value_problem(variable, value):
    """Why `value` cannot be given to the parameter `variable` (an fmpy ModelVariable):
    wrong type or outside its declared [min, max]; None if it can."""
    expected = {"Real": (int, float), "Integer": (int,), "Boolean": (bool,),
                "String": (str,)}.get(variable.type, ())
    if isinstance(value, bool) and variable.type != "Boolean" or not isinstance(value, expected):
        return f"{variable.type} parameter, got {value!r}"
    if variable.min is not None and value < float(variable.min):
        return f"{value!r} is below its minimum {variable.min}"
    if variable.max is not None and value > float(variable.max):
        return f"{value!r} is above its maximum {variable.max}"
    return None


def check_connection(connection: Connection, components: dict, located: _Located, keys):
    for instance in (connection.source, connection.target):
        if instance not in components:
            raise located.error(keys, f"unknown instance {instance!r} in {connection}")
    outputs = {v.name: v for v in components[connection.source].description.modelVariables}
    inputs = {v.name: v for v in components[connection.target].description.modelVariables}
    source = outputs.get(connection.output)
    target = inputs.get(connection.input)
    if source is None:
        raise located.error(keys, f"{connection.source} has no variable {connection.output!r}")
    if target is None:
        raise located.error(keys, f"{connection.target} has no variable {connection.input!r}")
    if source.causality != "output":
        raise located.error(keys, f"{connection.source}.{connection.output} is "
                            f"{source.causality}, not an output")
    if target.causality != "input":
        raise located.error(keys, f"{connection.target}.{connection.input} is "
                            f"{target.causality}, not an input")
    if source.type != target.type:
        raise located.error(keys, f"type mismatch in {connection}: {source.type} -> {target.type}")
    source_unit, target_unit = getattr(source, "unit", None), getattr(target, "unit", None)
    if source_unit and target_unit and source_unit != target_unit:
        raise located.error(keys, f"unit mismatch in {connection}: {source_unit} -> {target_unit}")
