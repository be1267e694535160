"""The whole process: `hht run scenarios/abduction_6dof.yaml` as a subprocess, against the
same command at commit 5202086 (before the compiled kernels), in the same benchmark run.

Baseline set-up: 5202086 is checked out into a temporary git worktree and run from there
with this interpreter (`python -m orchestrator.cli`, the worktree first on sys.path, so its
own orchestrator and components are imported; its FMUs are built into its own fmus/). The
dependencies are this venv's, a superset of 5202086's (it never imports numba), so both
sides run the same numpy, scipy, fmpy and pythonfmu. The runs alternate (baseline, current,
...) and the best of each is compared: the ratio is what counts on a shared machine.

Also: the cold first run (an empty numba cache: every kernel compiled), and the split of a
warm run (start-up = process wall - loop wall; the components' times include their FMI
adapter; the scene = the observers' time minus that of a run without it).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from components.common.jit import CACHE_VARIABLE

BASELINE = "5202086"
SCENARIO = "scenarios/abduction_6dof.yaml"
REPOSITORY = Path(__file__).resolve().parent.parent
REPEATS = 3


def hht_run(folder: Path, log: Path, *extra, environment=None) -> dict:
    """Wall time of one `hht run` process and the parts its summary prints."""
    command = [sys.executable, "-m", "orchestrator.cli", "run", SCENARIO, "--quiet",
               "--out", str(log), *extra]
    start = time.perf_counter()
    result = subprocess.run(command, cwd=folder, capture_output=True, text=True,
                            env={**os.environ, **(environment or {})})
    wall = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} in {folder} failed:\n{result.stderr[-2000:]}")
    loop = re.search(r"in ([\d.]+) s wall", result.stdout)
    split = re.search(r"time split: (.*)", result.stdout)
    parts = dict((name, float(seconds)) for name, seconds in
                 re.findall(r"([\w/]+) ([\d.]+) s", split.group(1))) if split else {}
    return {"process": wall, "loop": float(loop.group(1)) if loop else float("nan"), **parts}


def baseline_worktree(folder: Path) -> Path:
    subprocess.run(["git", "worktree", "add", "--detach", str(folder), BASELINE],
                   cwd=REPOSITORY, check=True, capture_output=True)
    return folder


def describe(label: str, run: dict) -> str:
    parts = ", ".join(f"{name} {seconds:.2f}" for name, seconds in run.items()
                      if name not in ("process", "loop"))
    return (f"{label}: process {run['process']:.2f} s (wall / 7.2 s = "
            f"{run['process'] / 7.2:.2f}), loop {run['loop']:.2f} s, start-up and exit "
            f"{run['process'] - run['loop']:.2f} s; {parts}")


def main():
    with tempfile.TemporaryDirectory(prefix="hht_whole_process_") as temporary:
        temporary = Path(temporary)
        baseline = baseline_worktree(temporary / "baseline")
        try:
            subprocess.run([sys.executable, "-m", "orchestrator.cli", "build"], cwd=baseline,
                           check=True, capture_output=True)
            subprocess.run([sys.executable, "-m", "orchestrator.cli", "build"],
                           cwd=REPOSITORY, check=True, capture_output=True)
            cold = hht_run(REPOSITORY, temporary / "cold.mcap",
                           environment={CACHE_VARIABLE: str(temporary / "empty_cache")})
            print(describe("current, cold numba cache (first run: every kernel compiled)",
                           cold))
            hht_run(REPOSITORY, temporary / "warm_up.mcap")          # the user cache warm
            runs = {"baseline": [], "current": []}
            for _ in range(REPEATS):
                runs["baseline"].append(hht_run(baseline, temporary / "baseline.mcap"))
                runs["current"].append(hht_run(REPOSITORY, temporary / "current.mcap"))
            best = {side: min(found, key=lambda run: run["process"])
                    for side, found in runs.items()}
            print(describe(f"baseline {BASELINE} (best of {REPEATS})", best["baseline"]))
            print(describe(f"current, warm cache (best of {REPEATS})", best["current"]))
            no_scene = hht_run(REPOSITORY, temporary / "no_scene.mcap",
                               "--set", "logging.scene=false")
            scene = best["current"].get("observers/logging", float("nan")) - \
                no_scene.get("observers/logging", float("nan"))
            print(f"  scene (observers with - without it): {scene:.2f} s")
            print(f"ratio current / baseline: process "
                  f"{best['current']['process'] / best['baseline']['process']:.2f}, loop "
                  f"{best['current']['loop'] / best['baseline']['loop']:.2f}")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(baseline)],
                           cwd=REPOSITORY, capture_output=True)


if __name__ == "__main__":
    main()
