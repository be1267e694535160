"""Step control on the paper's scenario: the variable-step master (error indicator, PI,
rollback; the controller on its 5-ms instants) against the scenario's fixed multi-rate
steps, in the same run, over the first 3 s (0.5 s rest, 2.5 s of the abduction)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"
SHORT = ["experiment.stop_time=3.0"]
VARIABLE = ["experiment.algorithm=variable", "experiment.relative_tolerance=1e-2",
            "experiment.absolute_tolerance=1e-2", "experiment.max_step=0.01"]


def main():
    folder = Path(tempfile.mkdtemp(prefix="hht_step_control_bench_"))
    fixed = run(SCENARIO, SHORT, folder / "fixed.mcap").summary
    variable = run(SCENARIO, SHORT + VARIABLE, folder / "variable.mcap").summary
    for label, summary in (("fixed 2.5 ms (baseline)", fixed), ("variable, tol 1e-2", variable)):
        print(f"{label:24s} {summary.wall_time:6.2f} s wall, {summary.accepted_steps:5d} steps"
              f" accepted, {summary.rejected_steps:4d} rejected")
    print(f"variable / fixed wall time: {variable.wall_time / fixed.wall_time:.2f}")


if __name__ == "__main__":
    main()
