"""Sweep throughput: runs per minute on 1 and 2 local processes and on a 2-worker Dask
LocalCluster (same 8-point sweep of a short two-mass scenario), with parallel efficiency."""
from __future__ import annotations

import io
import shutil
import tempfile
import time
from pathlib import Path

from orchestrator.sweep import run_sweep
from tests.master_fixtures import build_test_fmus, two_mass_scenario


def main():
    folder = Path(tempfile.mkdtemp(prefix="hht_sweep_bench_"))
    fmus = build_test_fmus(folder / "fmus")
    two_mass_scenario(folder, fmus, "step: 0.0002", name="base", stop=1.0)
    rates = {}
    for label, options in (("1 process", dict(workers=1)), ("2 processes", dict(workers=2)),
                           ("Dask LocalCluster, 2 workers", dict(dask_workers=2))):
        output = folder / label.replace(" ", "_").replace(",", "")
        sweep = folder / "sweep.yaml"
        sweep.write_text(f"""
base: base.yaml
axes:
  - {{parameter: m2.damping, values: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]}}
metrics: [{{channel: m1.position, stat: max}}]
output: {output}
""")
        start = time.perf_counter()
        run_sweep(sweep, stream=io.StringIO(), **options)
        rates[label] = 8 / (time.perf_counter() - start) * 60
        shutil.rmtree(output)
    base = rates["1 process"]
    for label, rate in rates.items():
        workers = 1 if label == "1 process" else 2
        print(f"{label:30s} {rate:6.1f} runs/min  parallel efficiency {rate / base / workers:.2f}")


if __name__ == "__main__":
    main()
