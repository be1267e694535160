"""Does the host's Python have what an FMU needs? (standard library only: it runs first)

An FMU's entry class carries its requirements as (module, pip line) pairs, written by
`hht build` from the modules packed into it (orchestrator/fmu_requirements.py). They are
checked at fmi2Instantiate, before any of them is imported: a kernel module imported
lazily would otherwise fail only in initialization, which a host may not show.
"""
from __future__ import annotations

import importlib.metadata
import importlib.util
import operator
import re
import sys

COMPARISONS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt,
               "==": operator.eq, "!=": operator.ne}
REQUIREMENT = re.compile(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(.*)")


def release(version: str) -> tuple:
    """The leading numbers of a version ("0.50.0dev0" -> (0, 50, 0))."""
    return tuple(int(part) for part in re.match(r"\d+(?:\.\d+)*", version).group().split("."))


def version_problem(line: str) -> str | None:
    """Why the installed distribution of pip line `line` does not satisfy it, or None
    (also None for a specifier this simple reading does not understand)."""
    name, specifiers = REQUIREMENT.match(line).groups()
    try:
        installed = importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None                       # importable without metadata: take it as it is
    for specifier in filter(None, (s.strip() for s in specifiers.split(","))):
        match = re.fullmatch(r"(>=|<=|==|!=|<|>)\s*([0-9][0-9A-Za-z.]*)", specifier)
        if match is None:
            continue
        wanted = release(match.group(2))
        have = release(installed)[:len(wanted)]
        if not COMPARISONS[match.group(1)](have, wanted):
            return f"{name} {installed} is installed, the FMU needs {line}"
    return None


def unmet(requirements) -> list[tuple[str, str]]:
    """[(pip line, what is wrong)] of the (module, pip line) pairs this Python does not
    satisfy: a module it cannot find, or a version outside the bounds."""
    problems = []
    for module, line in requirements:
        if importlib.util.find_spec(module) is None:
            problems.append((line, f"no module named {module}"))
        else:
            problem = version_problem(line)
            if problem:
                problems.append((line, problem))
    return problems


def message(identifier: str, problems, all_lines) -> str:
    """One paragraph for the host's log: what is missing and the pip line that fixes it."""
    return (f"{identifier} FMU: the host Python ({sys.executable}, {sys.prefix}) cannot run "
            f"it: {'; '.join(why for _, why in problems)}. Install what the FMU needs with: "
            "pip install " + " ".join(f'"{line}"' for line in all_lines)
            + f" (the FMU's resources/requirements.txt: pip install -r requirements.txt, "
            f"or pythonfmu deploy -f {identifier}.fmu)")


def refuse_unless_met(identifier: str, requirements, slave_arguments: dict,
                      import_error: ImportError | None = None) -> None:
    """Raise ImportError (pythonfmu's fmi2Instantiate then returns NULL) when this Python
    lacks a requirement or could not import the component, after sending the message to
    the host's logger with status fmi2Error, or to stderr when that cannot be reached."""
    problems = unmet(requirements)
    if not problems and import_error is None:
        return
    if not problems:
        problems = [("", f"importing the component failed: {import_error!r}")]
    text = message(identifier, problems, [line for _, line in requirements])
    from .host_log import ERROR, HostLogger
    host = HostLogger.of(slave_arguments.get("logger"), slave_arguments.get("instance_name", ""))
    if host is not None:
        host.log(ERROR, "logStatusError", text)
    else:
        print(text, file=sys.stderr, flush=True)
    raise ImportError(text, name=import_error.name if import_error else None)
