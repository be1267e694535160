"""Scenario files: every mistake exits with status 2 and one line naming file and field."""
import json
import subprocess
import sys

import pytest

from orchestrator.cli import main
from orchestrator.scenario import SCHEMA, expand
from tests.master_fixtures import build_test_fmus

BASE = """\
name: base
components:
  - name: m1
    fmu: {fmus}/OscillatorMass.fmu
    parameters: {{initial_position: 1.0}}
  - name: m2
    fmu: {fmus}/CoupledMass.fmu
connections:
  - m1.{{position,velocity}} -> m2.other_{{position,velocity}}
  - m2.coupling_force -> m1.force
experiment: {{stop_time: 0.05, step: 0.01}}
logging: {{output: {out}/base.mcap}}
"""

LOOP = """\
components:
  - {{name: a, fmu: {fmus}/Passthrough.fmu}}
  - {{name: b, fmu: {fmus}/Passthrough.fmu}}
connections: ["a.y -> b.u", "b.y -> a.u"]
experiment: {{stop_time: 1.0, step: 0.1}}
"""

# (what is wrong, edit of the base text, text the one-line error must contain)
MUTATIONS = [
    ("missing components", lambda t: t[:t.index("components:")] + t[t.index("connections:"):],
     "'components' is a required property"),
    ("missing experiment", lambda t: t.split("experiment:")[0], "experiment"),
    ("wrong type", lambda t: t.replace("stop_time: 0.05", "stop_time: soon"),
     "experiment.stop_time"),
    ("unknown field", lambda t: t.replace("name: base", "nam: base"), "nam"),
    ("negative step", lambda t: t.replace("step: 0.01", "step: -0.01"), "experiment.step"),
    ("unknown algorithm", lambda t: t.replace("step: 0.01}", "step: 0.01, algorithm: rk4}"),
     "experiment.algorithm"),
    ("stop before start", lambda t: t.replace("stop_time: 0.05", "stop_time: 0.05, start_time: 1"),
     "experiment.stop_time"),
    ("unknown instance", lambda t: t.replace("m2.coupling_force -> m1.force",
                                             "m3.coupling_force -> m1.force"), "m3"),
    ("unknown variable", lambda t: t.replace("m2.coupling_force", "m2.coupling_forc"),
     "coupling_forc"),
    ("output to output", lambda t: t.replace("m2.coupling_force -> m1.force",
                                             "m2.coupling_force -> m1.position"), "not an input"),
    ("input as source", lambda t: t.replace("m2.coupling_force -> m1.force",
                                            "m1.force -> m2.other_position"), "not an output"),
    ("unit mismatch", lambda t: t.replace("m1.{position,velocity} -> m2.other_{position,velocity}",
                                          "m1.velocity -> m2.other_position"), "unit mismatch"),
    ("count mismatch", lambda t: t.replace("m2.other_{position,velocity}", "m2.other_position"),
     "2 outputs but 1 inputs"),
    ("driven twice", lambda t: t.replace("  - m2.coupling_force -> m1.force",
                                         "  - m2.coupling_force -> m1.force\n"
                                         "  - m2.coupling_force -> m1.force"), "already driven"),
    ("bad FMU path", lambda t: t.replace("CoupledMass.fmu", "Nowhere.fmu"), "components[1].fmu"),
    ("duplicate instance", lambda t: t.replace("name: m2", "name: m1"), "components[1].name"),
    ("unknown parameter", lambda t: t.replace("initial_position: 1.0", "initial_positon: 1.0"),
     "initial_positon"),
    ("not YAML", lambda t: t.replace("components:\n", "components:\n\t- oops\n"), "not valid YAML"),
    ("watch matching nothing", lambda t: t.replace(
        "step: 0.01}", "step: 0.01, algorithm: variable, watch: [m1.nothing*]}"),
     "experiment.watch[0]"),
    ("multi-rate with step doubling", lambda t: t.replace(
        "step: 0.01}", "step: 0.01, algorithm: richardson}").replace(
        "    parameters: {initial_position: 1.0}",
        "    parameters: {initial_position: 1.0}\n    step_multiple: 5"),
     "components[0].step_multiple"),
]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_test_fmus(tmp_path_factory.mktemp("scenario_fmus"))


def base_text(fmus, out):
    return BASE.format(fmus=fmus, out=out)


def one_error_line(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    return status, lines


def test_the_base_scenario_runs(tmp_path, fmus, capsys):
    path = tmp_path / "base.yaml"
    path.write_text(base_text(fmus, tmp_path))
    assert main(["run", str(path), "--quiet"]) == 0


@pytest.mark.parametrize("label, mutate, expected", MUTATIONS, ids=[m[0] for m in MUTATIONS])
def test_each_mistake_gives_status_2_and_one_line(tmp_path, fmus, capsys, label, mutate, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(mutate(base_text(fmus, tmp_path)))
    status, lines = one_error_line(capsys, ["run", str(path), "--quiet"])
    assert status == 2
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and expected in lines[0], lines[0]


def test_line_numbers_point_at_the_field(tmp_path, fmus, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(base_text(fmus, tmp_path).replace("stop_time: 0.05", "stop_time: soon"))
    _, lines = one_error_line(capsys, ["run", str(path)])
    assert f"{path}:11:" in lines[0]


def test_a_real_algebraic_loop_is_refused_naming_the_cycle(tmp_path, fmus, capsys):
    path = tmp_path / "loop.yaml"
    path.write_text(LOOP.format(fmus=fmus))
    status, lines = one_error_line(capsys, ["run", str(path)])
    assert status == 2 and len(lines) == 1
    assert "algebraic loop" in lines[0] and "a.y -> b.u" in lines[0] and "b.y -> a.u" in lines[0]


def test_bad_overrides_and_files(tmp_path, fmus, capsys):
    path = tmp_path / "base.yaml"
    path.write_text(base_text(fmus, tmp_path))
    for argv, expected in ((["run", str(path), "--set", "m2.stifness=3"], "stifness"),
                           (["run", str(path), "--set", "m9.stiffness=3"], "m9"),
                           (["run", str(path), "--set", "nonsense"], "instance.parameter=value"),
                           (["run", str(path), "--set", "experiment.watch=[m1.nothing]"],
                            "--set experiment.watch=[m1.nothing]: 'm1.nothing' matches no connected output"),
                           (["run", str(tmp_path / "none.yaml")], "cannot read"),
                           (["inspect", str(tmp_path / "none.mcap")], "no such log")):
        status, lines = one_error_line(capsys, argv)
        assert status == 2 and len(lines) == 1 and expected in lines[0], (argv, lines)


def test_type_mismatch_is_refused(tmp_path, fmus, built_fmus, capsys):
    path = tmp_path / "types.yaml"
    path.write_text(f"""\
components:
  - {{name: contact, fmu: CartilageContact}}
  - {{name: sink, fmu: {fmus}/Passthrough.fmu}}
connections: ["contact.contact_point_count -> sink.u"]
experiment: {{stop_time: 1.0, step: 0.1}}
""")
    status, lines = one_error_line(capsys, ["run", str(path)])
    assert status == 2 and "type mismatch" in lines[0] and "connections[0]" in lines[0]


def test_no_traceback_reaches_the_user(tmp_path, fmus):
    path = tmp_path / "bad.yaml"
    path.write_text(base_text(fmus, tmp_path).replace("step: 0.01", "step: -1"))
    completed = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path)],
                               capture_output=True, text=True)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert completed.stderr.count("\n") == 1


def test_brace_expansion_and_the_json_schema(tmp_path, capsys):
    assert expand("contact_stiffness_{x,y}{x,z}") == [
        "contact_stiffness_xx", "contact_stiffness_xz", "contact_stiffness_yx",
        "contact_stiffness_yz"]
    target = tmp_path / "schema.json"
    assert main(["schema", "-o", str(target)]) == 0
    assert json.loads(target.read_text()) == SCHEMA
