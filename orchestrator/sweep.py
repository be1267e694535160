"""`hht sweep SWEEP.yaml`: one scenario run over many parameter points.

A sweep file names a base scenario, parameter axes (lists, ranges; a full grid, or seeded
random / Latin-hypercube samples over bounds), fixed overrides, the metrics to collect
(a metric set by name, plugins.py, e.g. the shoulder's `report`; or `{channel: inst.var,
stat: min|max|mean|final|at_time|at}`, `at` taking the sample where channel `x` is nearest to
`value`, both in display units) and whether to keep each run's MCAP. Every
point is one `run(scenario, overrides)`; its identity is the sha256 of its resolved
scenario, so a rerun skips the points already in the results table (resume). A failed run
is a row with its error. Points run on a local process pool (one process per core: the
FMUs share one Python interpreter per process) or on Dask (`--scheduler ADDRESS` or
`--dask-workers N`), through the same concurrent.futures interface.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import multiprocessing
import os
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import plugins, yaml_input
from .progress import PointsProgress
from .units import display, suffixed
from .scenario import ScenarioError, load_scenario

@dataclass
class Sweep:
    path: Path
    name: str
    base: Path
    points: list                 # [{parameter: value}]
    overrides: list
    metrics: list
    keep_logs: bool
    output: Path


def error(path, field, message):
    return ScenarioError(f"{path}: {field}: {message}")


def axis_values(path, index, axis):
    if "values" in axis:
        return list(axis["values"])
    if "range" in axis:
        spec = axis["range"]
        return [float(v) for v in np.linspace(spec["start"], spec["stop"], int(spec["num"]))]
    raise error(path, f"axes[{index}]", "needs 'values', 'range' or (for sampling) 'bounds'")


def sample_points(path, axes, sampling):
    names = [a["parameter"] for a in axes]
    kind = sampling.get("kind", "grid")
    if kind == "grid":
        grids = [axis_values(path, i, a) for i, a in enumerate(axes)]
        mesh = np.meshgrid(*[np.arange(len(g)) for g in grids], indexing="ij")
        return [{n: grids[k][int(i)] for k, (n, i) in enumerate(zip(names, combo))}
                for combo in zip(*[m.ravel() for m in mesh])]
    rng = np.random.default_rng(sampling.get("seed", 0))
    count = int(sampling.get("samples", 8))
    for i, axis in enumerate(axes):
        if "bounds" not in axis:
            raise error(path, f"axes[{i}].bounds", f"needed for sampling kind {kind!r}")
    if kind == "random":
        unit = rng.random((count, len(axes)))
    elif kind == "latin-hypercube":
        unit = np.column_stack([(rng.permutation(count) + rng.random(count)) / count
                                for _ in axes])
    else:
        raise error(path, "sampling.kind", f"one of grid, random, latin-hypercube; got {kind!r}")
    return [{a["parameter"]: float(a["bounds"][0] + u * (a["bounds"][1] - a["bounds"][0]))
             for a, u in zip(axes, row)} for row in unit]


def load_sweep(path) -> Sweep:
    path = Path(path)
    _, data, _ = yaml_input.read(path, "sweep")
    if not isinstance(data, dict):
        raise error(path, "(top)", "a sweep must be a mapping")
    for field in ("base", "axes"):
        if field not in data:
            raise error(path, field, "is required")
    base = (path.parent / data["base"]).resolve()
    points = sample_points(path, data["axes"], data.get("sampling", {}))
    output = Path(data.get("output", Path("logs") / "sweeps" / data.get("name", path.stem)))
    return Sweep(path, data.get("name", path.stem), base, points, list(data.get("overrides", [])),
                 metric_specs(path, data.get("metrics", [])), bool(data.get("keep_logs", False)),
                 output)


STATS = {"min": (), "max": (), "mean": (), "final": (), "at_time": ("time",),
         "at": ("x", "value")}


def metric_specs(path, specs) -> list:
    """The sweep's `metrics`, checked: installed metric sets by name, channel statistics
    with the fields their stat needs."""
    if not isinstance(specs, list):
        raise error(path, "metrics", "a list of metric-set names or {channel, stat} mappings")
    for index, spec in enumerate(specs):
        if isinstance(spec, str):
            problem = plugins.unknown("metrics", spec)
            if problem:
                raise error(path, f"metrics[{index}]", problem)
            continue
        if not isinstance(spec, dict) or "channel" not in spec or "." not in str(spec["channel"]):
            raise error(path, f"metrics[{index}]", "needs channel: INSTANCE.VARIABLE")
        stat = spec.get("stat", "max")
        if stat not in STATS:
            raise error(path, f"metrics[{index}].stat", f"one of {', '.join(STATS)}; got "
                        f"{stat!r}")
        for field in STATS[stat]:
            if field not in spec:
                raise error(path, f"metrics[{index}].{field}", f"needed for stat {stat}")
    return list(specs)


def point_overrides(sweep: Sweep, point: dict) -> list:
    return sweep.overrides + [f"{name}={value!r}" for name, value in point.items()]


def point_hash(sweep: Sweep, point: dict) -> str:
    scenario = load_scenario(sweep.base, point_overrides(sweep, point))
    resolved = dict(scenario.resolved)
    resolved.pop("logging", None)
    text = json.dumps(resolved, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def output_units(log, instance) -> dict:
    """{output: unit} of an instance's outputs channel."""
    channel = next(c for c in log.channels.values() if c.topic == f"/{instance}/outputs")
    return dict(zip(json.loads(channel.metadata["variables"]),
                    json.loads(channel.metadata.get("units", "null")) or []))


def channel_metric(log, spec) -> tuple[str, float]:
    """(column name, value) of a `{channel, stat}` metric, in the channel's display unit
    (mm, deg, MPa, ...: units.py), which ends the column's name (`hht_superior_at_90_mm`)."""
    instance, variable = spec["channel"].split(".", 1)
    stat = spec.get("stat", "max")
    times, series = log.series(f"/{instance}/outputs")
    units = output_units(log, instance)
    factor, _ = display(units.get(variable))
    values = np.array(series[variable], dtype=float) * factor
    if stat == "at_time":
        value = float(np.interp(spec["time"], times, values))
    elif stat == "at":               # at the sample where channel `x` is closest to `value`
        x_instance, x_variable = spec["x"].split(".", 1)
        x_units = output_units(log, x_instance)
        x_factor, _ = display(x_units.get(x_variable))
        x = np.array(log.series(f"/{x_instance}/outputs")[1][x_variable], dtype=float) * x_factor
        value = float(values[int(np.argmin(np.abs(x - spec["value"])))])
    else:
        value = float({"min": values.min, "max": values.max, "mean": values.mean,
                       "final": lambda: values[-1]}[stat]())
    return suffixed(spec.get("name", f"{spec['channel']}:{stat}"), units.get(variable)), value


def run_point(task) -> dict:
    """One sweep point, in whatever process the executor chose: a row of the table."""
    from .mcap_log import read_log
    from .run import run
    sweep, point, digest = task
    row = {"hash": digest, **point}
    start = time.perf_counter()
    folder = Path(tempfile.mkdtemp(prefix="hht_sweep_"))
    log_path = (sweep.output / "logs" / f"{digest}.mcap") if sweep.keep_logs else (
        folder / f"{digest}.mcap")
    try:
        # a log only read for the metrics needs no 3D scene
        scene = [] if sweep.keep_logs else ["logging.scene=false"]
        result = run(sweep.base, point_overrides(sweep, point) + scene, log_path)
        row["status"] = result.summary.status
        row["error"] = result.summary.message
        if result.summary.status == "finished":
            log = read_log(log_path)
            for spec in sweep.metrics:
                if isinstance(spec, str):        # a metric set's plug-in by name
                    row.update(plugins.load("metrics", spec)(log_path, log))
                else:
                    name, value = channel_metric(log, spec)
                    row[name] = value
    except Exception as problem:  # noqa: BLE001 - a failed point is a row, not the end
        row["status"], row["error"] = "failed", f"{type(problem).__name__}: {problem}"
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    row["wall_time"] = time.perf_counter() - start
    return row


def read_rows(table: Path) -> list[dict]:
    if not table.exists():
        return []
    with open(table, newline="") as stream:
        return list(csv.DictReader(stream))


def write_rows(table: Path, rows: list[dict]):
    columns = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    with open(table, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def executor_for(scheduler=None, dask_workers=None, workers=None):
    """(executor, closer): a process pool, or a Dask client's concurrent.futures executor.

    Workers are fresh (spawned) processes with single-threaded BLAS: one run per core, and
    no BLAS threads fighting over the same cores (measured: 2 forked workers with default
    BLAS threads ran at 0.2 parallel efficiency)."""
    for name in BLAS_THREADS:
        os.environ.setdefault(name, "1")
    if scheduler or dask_workers:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ScenarioError("--dask-workers/--scheduler need Dask: pip install -e "
                                "'.[dask]' (or run without them: a local process pool)") from None
        if scheduler:
            client = Client(scheduler)
            cluster = None
        else:
            cluster = LocalCluster(n_workers=dask_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)

        def close():
            client.close()
            if cluster is not None:
                cluster.close()
        return client.get_executor(pure=False), close
    pool = ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                               mp_context=multiprocessing.get_context("spawn"))
    return pool, lambda: pool.shutdown()


def run_sweep(path, scheduler=None, dask_workers=None, stream=sys.stderr,
              workers=None) -> tuple[Path, list]:
    from .build import build_all
    sweep = load_sweep(path)
    build_all()                                       # once, before any worker starts
    sweep.output.mkdir(parents=True, exist_ok=True)
    table = sweep.output / "results.csv"
    rows = read_rows(table)
    done = {row["hash"] for row in rows}
    digests = [point_hash(sweep, point) for point in sweep.points]
    tasks = [(sweep, point, digest) for point, digest in zip(sweep.points, digests)
             if digest not in done]
    stream.write(f"{sweep.name}: {len(sweep.points)} points, {len(sweep.points) - len(tasks)} "
                 f"already done, {len(tasks)} to run\n")
    if tasks:
        executor, close = executor_for(scheduler, dask_workers, workers)
        progress = PointsProgress(sweep.name, len(sweep.points), len(sweep.points) - len(tasks),
                                  stream)
        try:
            futures = [executor.submit(run_point, task) for task in tasks]
            for future in as_completed(futures):
                rows.append(future.result())
                write_rows(table, rows)                # every finished point is kept
                progress.point(rows[-1]["status"])
        finally:
            progress.close()
            close()
    order = {digest: k for k, digest in enumerate(digests)}
    rows.sort(key=lambda r: order.get(r["hash"], math.inf))
    write_rows(table, rows)
    plot_axes(sweep, rows)
    return table, rows


def plot_axes(sweep: Sweep, rows: list):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    axes = list(sweep.points[0]) if sweep.points else []
    numeric = [k for k in (rows[0] if rows else {}) if k not in ("hash", "status", "error",
                                                                   "wall_time", *axes)]
    for axis in axes:
        shown = numeric[:6]
        if not shown:
            continue
        figure, panels = plt.subplots(len(shown), 1, figsize=(6, 2 * len(shown)), squeeze=False)
        for panel, metric in zip(panels[:, 0], shown):
            pairs = [(float(r[axis]), float(r[metric])) for r in rows
                     if r.get(metric) not in (None, "") and r.get("status") == "finished"]
            if pairs:
                panel.plot(*zip(*pairs), "o")
            panel.set_ylabel(metric, fontsize=7)
        panels[-1, 0].set_xlabel(axis)
        figure.tight_layout()
        figure.savefig(sweep.output / f"axis_{axis.replace('.', '_')}.png", dpi=90)
        plt.close(figure)

