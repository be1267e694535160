"""The `hht` command line. User mistakes print one line and exit with status 2."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .errors import UserError


def command_build(args) -> int:
    from .build import BuildError, build_all
    try:
        results = build_all(force=args.force, only=args.component or None)
    except BuildError as error:
        raise UserError(f"build failed: {error}") from None
    for identifier, rebuilt in results.items():
        print(f"{identifier:18s} {'built' if rebuilt else 'up to date'}  fmus/{identifier}.fmu")
    return 0


def command_validate(args) -> int:
    from fmpy.validation import validate_fmu
    status = 0
    for path in args.fmu:
        require_file(path, "FMU")
        problems = validate_fmu(path)
        print(f"{path}: {'valid' if not problems else f'{len(problems)} problem(s)'}")
        for problem in problems:
            print(f"  - {problem}")
        status = status or (1 if problems else 0)
    return status


def command_run(args) -> int:
    from .progress import summary_lines
    from .run import run
    result = run(args.scenario, args.set or (), args.out, progress=not args.quiet,
                 monolithic=args.monolithic)
    for line in summary_lines(result.summary):
        print(line)
    print(f"log: {result.log_path}")
    return {"finished": 0, "interrupted": 130}.get(result.summary.status, 1)


def command_inspect(args) -> int:
    from .mcap_log import read_log
    contents = open_log(args.log, read_log)
    print(f"{args.log}: {'TRUNCATED (read up to the last complete record)' if contents.truncated else 'complete'}")
    print(f"{'topic':32s} {'encoding':9s} {'messages':>9s} {'first [s]':>11s} {'last [s]':>11s}")
    for channel in sorted(contents.channels.values(), key=lambda c: c.topic):
        rows = contents.messages.get(channel.topic, [])
        first = f"{rows[0][0] / 1e9:11.6f}" if rows else " " * 11
        last = f"{rows[-1][0] / 1e9:11.6f}" if rows else " " * 11
        print(f"{channel.topic:32s} {channel.message_encoding:9s} {len(rows):9d} {first} {last}")
    print("attachments: " + ", ".join(sorted(contents.attachments)))
    for name, values in sorted(contents.metadata.items()):
        print(f"metadata {name}: " + ", ".join(f"{k}={v}" for k, v in sorted(values.items())))
    return 0


def command_export(args) -> int:
    import csv
    from .mcap_log import read_log
    contents = open_log(args.log, read_log)
    folder = Path(args.csv)
    folder.mkdir(parents=True, exist_ok=True)
    written = 0
    for channel in contents.channels.values():
        if channel.message_encoding != "cdr":
            continue
        times, series = contents.series(channel.topic)
        path = folder / (channel.topic.strip("/").replace("/", "__") + ".csv")
        with open(path, "w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(["time_s", *series])
            for k, t in enumerate(times):
                writer.writerow([repr(t), *(repr(v[k]) for v in series.values())])
        written += 1
    print(f"wrote {written} CSV files to {folder}")
    return 0


def command_schema(args) -> int:
    import json
    from .scenario import SCHEMA
    text = json.dumps(SCHEMA, indent=2) + "\n"
    if args.output:
        Path(args.output).write_text(text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return 0


def require_file(path, kind):
    if not Path(path).is_file():
        raise UserError(f"{path}: no such {kind}")


def open_log(path, reader):
    require_file(path, "log")
    try:
        return reader(path)
    except Exception as error:  # noqa: BLE001 - not an MCAP file at all
        raise UserError(f"{path}: not a readable MCAP log ({error})") from None


def command_paper(args) -> int:
    """The main job: the 6-DOF abduction (progress bar), the 3-DOF comparator, the report."""
    from .progress import summary_lines
    from .report import write_report
    from .run import run
    results = []
    suffix = "" if args.muscles == "epfl_vhp" else f"_{args.muscles}"
    for scenario, progress in ((f"scenarios/abduction_6dof{suffix}.yaml", True),
                               (f"scenarios/abduction_3dof{suffix}.yaml", False)):
        result = run(scenario, args.set or (), progress=progress and not args.quiet)
        print(f"{scenario}: " + "; ".join(summary_lines(result.summary)[:2]))
        if result.summary.status != "finished":
            return 1
        results.append(result)
    folder, _ = write_report(results[0].log_path, results[1].log_path)
    sys.stdout.write((folder / "report.md").read_text())
    print(f"logs: {results[0].log_path}, {results[1].log_path}")
    print(f"report: {folder}/ (fig4_hht.png, fig5_contact_force.png, fig6_pressure_maps.png,"
          " fig7_peak_strain.png, metrics.json, report.md)")
    return 0


def command_report(args) -> int:
    from .report import write_report
    for path in (args.log, args.against):
        if path:
            require_file(path, "log")
    try:
        folder, _ = write_report(args.log, args.against)
    except ValueError as error:
        raise UserError(str(error)) from None
    sys.stdout.write((folder / "report.md").read_text())
    print(f"report: {folder}/ (fig4_hht.png, fig5_contact_force.png, fig6_pressure_maps.png,"
          " fig7_peak_strain.png, metrics.json, report.md)")
    return 0


def command_replay(args) -> int:
    from .replay import plot, replay
    require_file(args.log, "log")
    differences, times, pairs = replay(args.log, args.component, args.fmu, args.set or ())
    print(f"{'output':34s} {'max |diff|':>12s} {'max rel':>10s}")
    for item in differences:
        print(f"{item.name:34s} {item.max_abs:12.4g} {item.max_rel:10.3g}")
    figure = Path(args.log).with_name(f"{Path(args.log).stem}_replay_{args.component}.png")
    plot(times, pairs, differences, figure)
    identical = sum(1 for d in differences if d.max_abs == 0.0)
    print(f"{identical} of {len(differences)} outputs bit-identical; plot: {figure}")
    return 0


def command_export_ssp(args) -> int:
    from .ssp import export_ssp
    print(f"wrote {export_ssp(args.scenario, args.output, args.set or ())}")
    return 0


def command_sweep(args) -> int:
    from .sweep import run_sweep
    table, rows = run_sweep(args.sweep, args.scheduler, args.dask_workers)
    failed = sum(1 for r in rows if r.get("status") != "finished")
    print(f"{len(rows)} points ({failed} failed): {table}")
    return 0


def command_moment_arms(args) -> int:
    from .figures import plot_moment_arms
    print(f"wrote {plot_moment_arms(args.output)}")
    return 0


def command_press(args) -> int:
    from .press import press_table
    press_table(args.max_depth_mm, args.steps, sys.stdout)
    return 0


def command_import_osim(args) -> int:
    from components.muscle_controller.osim_import import OsimImportError, write_muscle_file
    require_file(args.model, "OpenSim model")
    output = args.output or f"muscles_{Path(args.model).stem}.json"
    try:
        data = write_muscle_file(args.model, output)
    except OsimImportError as error:
        raise UserError(str(error)) from None
    muscles = sorted({line["muscle"] for line in data["lines"]})
    print(f"wrote {output}: {len(data['lines'])} lines in {len(muscles)} muscles "
          f"({len(data['provenance']['skipped_not_glenohumeral'])} muscles not crossing the "
          "glenohumeral joint skipped)")
    return 0


def command_compare_muscles(args) -> int:
    from .figures import plot_hht_compared, plot_moment_arms_compared
    for path in (args.default_log, args.seth_log):
        require_file(path, "log")
    folder = Path(args.output)
    folder.mkdir(parents=True, exist_ok=True)
    print(f"wrote {plot_hht_compared([('EPFL VHP set', args.default_log), ('Seth 2019 set', args.seth_log)], folder / 'fig4_hht_muscle_sets.png')}")
    print(f"wrote {plot_moment_arms_compared(folder / 'moment_arms_muscle_sets.png')}")
    return 0


def parser() -> argparse.ArgumentParser:
    main = argparse.ArgumentParser(prog="hht", description="hht-cosim: FMI co-simulation of "
                                   "humeral head translations (Sarshari et al. 2017)")
    commands = main.add_subparsers(dest="command", required=True)

    build = commands.add_parser("build", help="build components/ into fmus/*.fmu")
    build.add_argument("component", nargs="*", help="model identifiers (default: all)")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.set_defaults(run=command_build)

    validate = commands.add_parser("validate", help="check FMUs with fmpy's validation")
    validate.add_argument("fmu", nargs="+")
    validate.set_defaults(run=command_validate)

    run = commands.add_parser("run", help="run a scenario, logging every channel to MCAP")
    run.add_argument("scenario")
    run.add_argument("--out", help="MCAP path (default: the scenario's logging.output)")
    run.add_argument("--set", action="append", metavar="INSTANCE.PARAMETER=VALUE",
                     help="override a parameter (repeatable)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--monolithic", action="store_true",
                     help="the same physics as one ODE (scipy): the reference run")
    run.set_defaults(run=command_run)

    inspect = commands.add_parser("inspect", help="channels, counts, time range of a log")
    inspect.add_argument("log")
    inspect.set_defaults(run=command_inspect)

    export = commands.add_parser("export", help="write a log's numeric channels as CSV")
    export.add_argument("log")
    export.add_argument("--csv", required=True, metavar="DIR")
    export.set_defaults(run=command_export)

    schema = commands.add_parser("schema", help="the JSON Schema of scenario files")
    schema.add_argument("-o", "--output")
    schema.set_defaults(run=command_schema)

    paper = commands.add_parser("paper", help="the main job: 150 deg abduction, 6-DOF and "
                                "3-DOF, and the report against the paper")
    paper.add_argument("--set", action="append", metavar="INSTANCE.PARAMETER=VALUE")
    paper.add_argument("--quiet", action="store_true")
    paper.set_defaults(run=command_paper)

    report = commands.add_parser("report", help="the paper's figures and numbers from a log")
    report.add_argument("log")
    report.add_argument("--against", help="the 3-DOF run's log (Fig. 5, force difference)")
    report.set_defaults(run=command_report)

    replay = commands.add_parser("replay", help="drive one component with a log's recorded "
                                 "inputs and compare its outputs with the recorded ones")
    replay.add_argument("log")
    replay.add_argument("--component", required=True, metavar="INSTANCE")
    replay.add_argument("--fmu", help="replay this FMU in the component's place")
    replay.add_argument("--set", action="append", metavar="PARAMETER=VALUE")
    replay.set_defaults(run=command_replay)

    ssp = commands.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive")
    ssp.add_argument("scenario")
    ssp.add_argument("-o", "--output", required=True)
    ssp.add_argument("--set", action="append", metavar="INSTANCE.PARAMETER=VALUE")
    ssp.set_defaults(run=command_export_ssp)

    sweep = commands.add_parser("sweep", help="run a scenario over many parameter points")
    sweep.add_argument("sweep")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    sweep.add_argument("--dask-workers", type=int, metavar="N",
                       help="start a local Dask cluster of N worker processes")
    sweep.set_defaults(run=command_sweep)

    arms = commands.add_parser("moment-arms", help="plot every muscle's abduction moment arm")
    arms.add_argument("-o", "--output", default="docs/moment_arms.png")
    arms.set_defaults(run=command_moment_arms)

    press = commands.add_parser("press", help="press the head into the fossa through the "
                                "CartilageContact FMU and print force, area, strain")
    press.add_argument("--max-depth-mm", type=float, default=1.2)
    press.add_argument("--steps", type=int, default=12)
    press.set_defaults(run=command_press)

    osim = commands.add_parser("import-osim", help="write the glenohumeral muscles of an "
                               "OpenSim model (.osim) as the project's muscle data file")
    osim.add_argument("model", help="the .osim file")
    osim.add_argument("-o", "--output", help="muscle data file (default: "
                      "muscles_<model>.json here)")
    osim.set_defaults(run=command_import_osim)
    commands.choices["paper"].add_argument(
        "--muscles", choices=("epfl_vhp", "seth2019"), default="epfl_vhp",
        help="muscle set: scenarios/abduction_{6,3}dof[_seth2019].yaml")
    compare = commands.add_parser("compare-muscles", help="Fig. 4 and the moment arms of the "
                                  "default and the Seth 2019 muscle sets side by side")
    compare.add_argument("default_log")
    compare.add_argument("seth_log")
    compare.add_argument("-o", "--output", default="docs/results")
    compare.set_defaults(run=command_compare_muscles)
    return main


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except UserError as error:
        print(f"hht: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hht: interrupted", file=sys.stderr)
        return 130


def console_main():
    """The `hht` command: main(), then an exit that skips the interpreter's teardown. The
    pythonfmu FMUs run in this process, and once in ~45 full runs here the teardown after a
    finished run aborted with "corrupted double-linked list" (the log already complete;
    pythonfmu issue #228 reports the same after fmpy simulations). Everything is written and
    closed by then, so nothing is lost by skipping it."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    console_main()
