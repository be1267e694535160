"""Declared parameters are enforced: their ranges (modelDescription min/max) by each FMU
itself (fmi2Error naming the parameter, FMI 2.0 §2.2.7) and by the scenario loader before
any FMU is instantiated (one line naming file and field); their fixed variability by
refusing a set after initialisation."""
import pytest
from fmpy import read_model_description

from orchestrator.cli import main
from orchestrator.instance import FmuInstance

COMPONENTS = ("ArmDynamics", "CartilageContact", "MuscleController", "MotionProfile")


def bounded_parameters(fmu):
    """(name, type, value just outside a declared bound) for every bounded parameter."""
    cases = []
    for variable in read_model_description(str(fmu)).modelVariables:
        if variable.causality != "parameter":
            continue
        number = float if variable.type == "Real" else int
        step = 1e-3 if variable.type == "Real" else 1
        if variable.min is not None:
            cases.append((variable.name, number(float(variable.min)) - step))
        if variable.max is not None:
            cases.append((variable.name, number(float(variable.max)) + step))
    return cases


@pytest.mark.parametrize("component", COMPONENTS)
def test_every_declared_bound_is_enforced_by_the_fmu(built_fmus, component):
    fmu = built_fmus / f"{component}.fmu"
    cases = bounded_parameters(fmu)
    assert len(cases) >= 6
    for name, value in cases:
        instance = FmuInstance(fmu, component)
        instance.initialize({name: value})
        with pytest.raises(Exception, match="discard"):
            instance.fmu.doStep(0.0, 0.001)
        assert instance.errors() and name in instance.errors()[0], (name, value)
        assert "declared" in instance.errors()[0]
        instance.close()


def test_the_bounds_are_in_the_model_description(built_fmus):
    def variables(component):
        return {v.name: v for v in read_model_description(
            str(built_fmus / f"{component}.fmu")).modelVariables}
    controller, motion = variables("MuscleController"), variables("MotionProfile")
    assert (controller["min_activation"].min, controller["min_activation"].max) == ("0.0", "1.0")
    assert (controller["muscle_set"].min, controller["muscle_set"].max) == ("0", "1")
    assert (motion["elevation_plane"].min, motion["elevation_plane"].max) == ("0", "2")
    assert (motion["rhythm"].min, motion["rhythm"].max) == ("0", "1")


SCENARIO = """\
components:
  - name: controller
    fmu: MuscleController
    parameters: {{{parameter}}}
experiment: {{stop_time: 0.01, step: 0.005}}
logging: {{output: {out}/never.mcap}}
"""


@pytest.mark.parametrize("parameter, expected", [
    ("min_activation: 1.5", "above its maximum 1.0"),
    ("glenoid_radius: -0.032", "below its minimum 0.0"),
    ("muscle_set: 3", "above its maximum 1"),
    ("muscle_set: 1.5", "Integer parameter, got 1.5"),
    ("stability_constraint: 1", "Boolean parameter, got 1"),
    ("gain_lambda: fast", "Real parameter, got 'fast'"),
])
def test_the_scenario_refuses_a_value_outside_the_declared_range(
        tmp_path, built_fmus, capsys, parameter, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(SCENARIO.format(parameter=parameter, out=tmp_path))
    assert main(["run", str(path), "--quiet"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    name = parameter.split(":")[0]
    assert len(lines) == 1 and str(path) in lines[0], lines
    assert f"parameters.{name}" in lines[0] and expected in lines[0], lines[0]
    assert not (tmp_path / "never.mcap").exists()


def test_an_override_outside_the_range_is_refused(tmp_path, built_fmus, capsys):
    path = tmp_path / "good.yaml"
    path.write_text(SCENARIO.format(parameter="gain_lambda: 10.0", out=tmp_path))
    assert main(["run", str(path), "--quiet", "--set", "controller.min_activation=-0.1"]) == 2
    message = capsys.readouterr().err.strip()
    assert "controller.min_activation=-0.1" in message and "below its minimum 0.0" in message


@pytest.mark.parametrize("component, parameter, value", [
    ("ArmDynamics", "arm_mass", 4.0), ("CartilageContact", "aggregate_modulus", 3e6),
    ("MuscleController", "gain_lambda", 20.0)])
def test_a_fixed_parameter_set_after_initialization_is_refused(built_fmus, component,
                                                               parameter, value):
    instance = FmuInstance(built_fmus / f"{component}.fmu", component)
    instance.initialize()
    instance.fmu.doStep(0.0, 0.001)
    before = instance.get(parameter)
    instance.set({parameter: before})            # an unchanged value is harmless
    instance.fmu.doStep(0.001, 0.001)
    instance.set({parameter: value})
    assert instance.get(parameter) == before
    with pytest.raises(Exception, match="discard"):
        instance.fmu.doStep(0.002, 0.001)
    assert instance.errors() and parameter in instance.errors()[0]
    assert "after initialization" in instance.errors()[0]
    instance.close()
