"""The main job's speed: co-simulation vs the monolithic reference, in the same run.

Uses the full 150 deg scenario for the co-simulation and, to keep the benchmark short,
the first 1.5 s of both (0.5 s rest, 1 s of motion) for the head-to-head ratio (the
monolithic run takes ~16 s per simulated second here)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"
# the baseline in the same run: the paper's RKF45 in the arm, at the tolerances it needs
RKF45 = ["arm.integrator=0", "arm.relative_tolerance=1e-4", "arm.absolute_tolerance=1e-6"]


def describe(label, summary):
    print(f"{label}: {summary.wall_time:.1f} s wall for {summary.simulated_time} s"
          f" (wall / 7.2 s = {summary.wall_time / 7.2:.2f}), {summary.accepted_steps} macro"
          " steps")
    parts = ", ".join(f"{name} {seconds:.1f} s"
                      for name, seconds in summary.component_time.items())
    print(f"  split: {parts}, logging {summary.observer_time:.1f} s,"
          f" master {summary.master_time:.1f} s")


def main():
    folder = Path(tempfile.mkdtemp(prefix="hht_paper_bench_"))
    full = run(SCENARIO, (), folder / "full.mcap").summary
    describe("full 6-DOF co-simulation", full)
    baseline = run(SCENARIO, RKF45, folder / "rkf45.mcap").summary
    describe("  the same with RKF45 in the arm (baseline)", baseline)
    print(f"  ratio to the baseline: {full.wall_time / baseline.wall_time:.2f}")
    short = ["experiment.stop_time=1.5"]
    cosim = run(SCENARIO, short, folder / "cosim.mcap").summary
    reference = run(SCENARIO, short, folder / "reference.mcap", simulator="monolithic").summary
    print(f"first 1.5 s: co-simulation {cosim.wall_time:.1f} s, monolithic {reference.wall_time:.1f}"
          f" s: co-simulation / monolithic = {cosim.wall_time / reference.wall_time:.2f}")


if __name__ == "__main__":
    main()
