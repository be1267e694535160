"""The engine (orchestrator/) knows no shoulder: it imports nothing of the application
(shoulder/) or of the components, names none of their FMUs, and runs a scenario of FMUs that
are not ours (the C corpus) without loading any of it (issue 19)."""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.corpus_fmus import build_corpus
from tests.master_fixtures import write_scenario

ENGINE = Path(__file__).resolve().parent.parent / "orchestrator"
APPLICATION_PACKAGES = ("shoulder", "components")
SHOULDER_MODELS = ("ArmDynamics", "CartilageContact", "MuscleController", "MotionProfile")


def imported_modules(path: Path) -> set[str]:
    """Every module an engine file imports, at any depth (lazy imports in functions too)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
    return found


def string_constants(path: Path) -> set[str]:
    return {node.value for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)}


@pytest.mark.parametrize("path", sorted(ENGINE.glob("*.py")), ids=lambda p: p.name)
def test_no_engine_module_imports_the_application(path):
    bad = sorted(m for m in imported_modules(path) if m.split(".")[0] in APPLICATION_PACKAGES)
    assert not bad, f"{path.name} imports {bad}"


@pytest.mark.parametrize("path", sorted(ENGINE.glob("*.py")), ids=lambda p: p.name)
def test_no_engine_module_names_a_shoulder_model(path):
    named = sorted(s for s in string_constants(path) for model in SHOULDER_MODELS if model in s)
    assert not named, f"{path.name} names {named}"


def test_the_checks_see_an_import_inside_a_function(tmp_path):
    """The import check itself: a lazy import of the application is found."""
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from shoulder.report import Run\n    import components.x\n")
    assert imported_modules(probe) == {"shoulder.report", "components.x"}


RUNNER = """
import json, sys
from orchestrator.run import run
result = run(sys.argv[1])
loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('shoulder', 'components')
                or m.startswith('hht_'))
print(json.dumps({"status": result.summary.status, "message": result.summary.message,
                  "loaded": loaded,
                  "steps": result.summary.accepted_steps}))
"""


def test_the_engine_runs_foreign_fmus_without_loading_the_shoulder(tmp_path):
    corpus = build_corpus(tmp_path / "corpus")
    path = write_scenario(tmp_path, "foreign", f"""
components:
  - {{name: a, fmu: {corpus['TypesCounter']}}}
  - {{name: b, fmu: {corpus['TypesCounter']}}}
  - {{name: stop, fmu: {corpus['StepLimited']}}}
connections: ["a.x -> b.u", "a.counter -> b.increment", "a.above -> b.enabled",
              "a.phase -> b.mode", "a.label -> b.prefix", "b.x -> stop.u"]
experiment: {{stop_time: 0.5, step: 0.01, algorithm: fixed}}
logging: {{output: {tmp_path / 'foreign.mcap'}}}
""")
    completed = subprocess.run([sys.executable, "-c", RUNNER, str(path)], capture_output=True,
                               text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    report = json.loads(completed.stdout.strip().splitlines()[-1])
    assert report["status"] == "finished" and report["steps"] > 10, report["message"]
    assert report["loaded"] == [], report["loaded"]
