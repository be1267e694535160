"""The `hht` command line. User mistakes print one line and exit with status 2."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


class UserError(Exception):
    """A mistake in what the user asked for: reported in one line, exit status 2."""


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
        if not Path(path).is_file():
            raise UserError(f"{path}: no such FMU")
        problems = validate_fmu(path)
        print(f"{path}: {'valid' if not problems else f'{len(problems)} problem(s)'}")
        for problem in problems:
            print(f"  - {problem}")
        status = status or (1 if problems else 0)
    return status


def command_press(args) -> int:
    from .press import press_table
    press_table(args.max_depth_mm, args.steps, sys.stdout)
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

    press = commands.add_parser("press", help="press the head into the fossa through the "
                                "CartilageContact FMU and print force, area, strain")
    press.add_argument("--max-depth-mm", type=float, default=1.2)
    press.add_argument("--steps", type=int, default=12)
    press.set_defaults(run=command_press)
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


if __name__ == "__main__":
    sys.exit(main())
