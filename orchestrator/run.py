"""One run as one call: `run(scenario, overrides) -> RunResult` (what sweeps repeat)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .graph import AlgebraicLoopError, analyse
from .master import Master, RunSummary, capability_problems
from .mcap_log import McapLogger
from .progress import ProgressBar
from .scenario import Scenario, ScenarioError, load_scenario


@dataclass
class RunResult:
    summary: RunSummary
    log_path: Path
    scenario: Scenario


def prepare(scenario_path, overrides=(), output=None) -> Scenario:
    """Load and check a scenario (YAML, or an SSP archive run at a fixed step), including
    its connection graph; ScenarioError if anything is wrong."""
    if str(scenario_path).endswith(".ssp"):
        from .ssp import unpack_for_run
        if not Path(scenario_path).is_file():
            raise ScenarioError(f"{scenario_path}: no such SSP archive")
        scenario_path = unpack_for_run(scenario_path)
    scenario = load_scenario(scenario_path, overrides, output)
    try:
        analyse(scenario.components, scenario.connections)
    except AlgebraicLoopError as error:
        raise ScenarioError(f"{scenario.path}: connections: {error}") from None
    problems = capability_problems(scenario)
    if problems:
        raise ScenarioError(f"{scenario.path}: experiment.algorithm: {problems[0]}")
    return scenario


def run(scenario_path, overrides=(), output=None, progress=False, observers=(),
        monolithic=False) -> RunResult:
    """Run a scenario (co-simulation, or the monolithic reference) with its MCAP log."""
    scenario = prepare(scenario_path, overrides, output)
    log_path = Path(scenario.logging["output"])
    scene = None
    if scenario.logging["scene"]:
        from .scene import ShoulderScene
        scene = ShoulderScene.for_scenario(scenario)
    everyone = [McapLogger(log_path, scenario, scene), *observers]
    if progress:
        everyone.append(ProgressBar())
    if monolithic:
        from .monolithic import MonolithicRun
        summary = MonolithicRun(scenario, everyone).run()
    else:
        summary = Master(scenario, everyone).run()
    return RunResult(summary, log_path, scenario)
