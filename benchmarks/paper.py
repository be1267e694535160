"""The main job's speed: co-simulation vs the monolithic reference, in the same run.

Uses the full 150 deg scenario for the co-simulation and, to keep the benchmark short,
the first 1.5 s of both (0.5 s rest, 1 s of motion) for the head-to-head ratio (the
monolithic run takes ~16 s per simulated second here)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"


def main():
    folder = Path(tempfile.mkdtemp(prefix="hht_paper_bench_"))
    full = run(SCENARIO, (), folder / "full.mcap").summary
    print(f"full 6-DOF co-simulation: {full.wall_time:.1f} s wall for {full.simulated_time} s"
          f" (wall/sim {full.real_time_factor:.2f}), {full.accepted_steps} macro steps")
    parts = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in full.component_time.items())
    master = full.wall_time - sum(full.component_time.values()) - full.observer_time
    print(f"  split: {parts}, logging {full.observer_time:.1f} s, master {master:.1f} s")
    short = ["experiment.stop_time=1.5"]
    cosim = run(SCENARIO, short, folder / "cosim.mcap").summary
    reference = run(SCENARIO, short, folder / "reference.mcap", monolithic=True).summary
    print(f"first 1.5 s: co-simulation {cosim.wall_time:.1f} s, monolithic {reference.wall_time:.1f}"
          f" s: co-simulation / monolithic = {cosim.wall_time / reference.wall_time:.2f}")


if __name__ == "__main__":
    main()
