"""Step control on the paper's scenario (variable steps, error indicator on the head
position and the contact force, rollback; the controller on its 5-ms instants) against
fixed 2.5-ms multi-rate steps and against an indicator watching every connected output,
in the same run, over the first 3 s (0.5 s rest, 2.5 s of the abduction)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"
SHORT = ["experiment.stop_time=3.0"]
FIXED = ["experiment.algorithm=fixed"]
WATCH_ALL = ["experiment.watch=['*']"]


def main():
    folder = Path(tempfile.mkdtemp(prefix="hht_step_control_bench_"))
    fixed = run(SCENARIO, SHORT + FIXED, folder / "fixed.mcap").summary
    scenario = run(SCENARIO, SHORT, folder / "scenario.mcap").summary
    watch_all = run(SCENARIO, SHORT + WATCH_ALL, folder / "watch_all.mcap").summary
    for label, summary in (("fixed 2.5 ms (baseline)", fixed), ("step control (scenario)", scenario),
                           ("watching every output", watch_all)):
        print(f"{label:24s} {summary.wall_time:6.2f} s wall, {summary.accepted_steps:5d} steps"
              f" accepted, {summary.rejected_steps:4d} rejected, ratio to the baseline "
              f"{summary.wall_time / fixed.wall_time:.2f}")


if __name__ == "__main__":
    main()
