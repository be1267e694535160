"""`hht sweep` of the paper's 6-DOF scenario on 2 local workers: seconds per point and the
projected 1,000-point total (12 full 7.7-s runs over contact.aggregate_modulus, logs not
kept). A worker's first point also pays its start (numba's set-up, the FMUs' extraction
and imports); the steady rate leaves those first points out."""
from __future__ import annotations

import csv
import io
import tempfile
import time
from pathlib import Path

from orchestrator.sweep import run_sweep

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "abduction_6dof.yaml"
POINTS, WORKERS = 12, 2


def main():
    with tempfile.TemporaryDirectory(prefix="hht_sweep_paper_") as folder:
        sweep = Path(folder) / "sweep.yaml"
        sweep.write_text(f"""
base: {SCENARIO}
axes:
  - {{parameter: contact.aggregate_modulus, range: {{start: 1.6e6, stop: 2.7e6, num: {POINTS}}}}}
metrics: [report]
output: {Path(folder) / "out"}
""")
        start = time.perf_counter()
        table = run_sweep(sweep, stream=io.StringIO(), workers=WORKERS).table
        total = time.perf_counter() - start
        with open(table, newline="") as stream:
            rows = list(csv.DictReader(stream))
    walls = sorted(float(row["wall_time"]) for row in rows)
    steady = sum(walls[:-WORKERS]) / (len(walls) - WORKERS) / WORKERS     # per point, 2 workers
    finished = sum(row["status"] == "finished" for row in rows)
    print(f"{len(rows)} points ({finished} finished) in {total:.1f} s on {WORKERS} workers: "
          f"{total / len(rows):.2f} s per point overall, {steady:.2f} s per point steady "
          f"(a worker's point {steady * WORKERS:.2f} s); 1,000 points: "
          f"{(total - len(rows) * steady + 1000 * steady) / 60:.1f} min projected")


if __name__ == "__main__":
    main()
