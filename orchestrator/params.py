"""`hht params SCENARIO`: every instance's parameters with unit, default, bounds and the
value the scenario (with its --set overrides) gives them; `*` marks a quantity the
scenario shares between instances (its `parameters:` and `shared_parameters`)."""
from __future__ import annotations


def parameter_rows(scenario) -> list[dict]:
    """One row per instance parameter, in modelDescription order."""
    shared = set(scenario.resolved.get("parameters", {})) | set(
        scenario.resolved.get("shared_parameters", []))
    rows = []
    for spec in scenario.components:
        for variable in spec.description.modelVariables:
            if variable.causality != "parameter":
                continue
            bounds = "" if variable.min is None and variable.max is None else \
                f"[{variable.min if variable.min is not None else ''}, " \
                f"{variable.max if variable.max is not None else ''}]"
            rows.append({"instance": spec.name, "parameter": variable.name,
                         "type": variable.type, "unit": getattr(variable, "unit", None) or "",
                         "default": "" if variable.start is None else str(variable.start),
                         "bounds": bounds,
                         "value": repr(spec.parameters[variable.name])
                         if variable.name in spec.parameters else "",
                         "shared": variable.name in shared,
                         "description": variable.description or ""})
    return rows


def format_rows(rows, width=100) -> list[str]:
    lines = [f"{'instance.parameter':42s} {'unit':7s} {'default':>10s} {'bounds':16s} "
             f"{'scenario':>10s}  description"]
    for row in rows:
        name = f"{row['instance']}.{row['parameter']}" + ("*" if row["shared"] else "")
        line = (f"{name:42s} {row['unit']:7s} {row['default']:>10s} {row['bounds']:16s} "
                f"{row['value']:>10s}  {row['description']}")
        lines.append(line[:width + 60])
    return lines
