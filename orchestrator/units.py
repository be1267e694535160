"""Units at the edges: values stay SI inside; tables, plots and column names show the
units a biomechanist reads (mm, deg, MPa, cm^2) and name them."""
from __future__ import annotations

# SI unit -> (factor to the display unit, display unit)
DISPLAY = {"m": (1e3, "mm"), "m/s": (1e3, "mm/s"), "m/s2": (1e3, "mm/s2"),
           "rad": (57.29577951308232, "deg"), "rad/s": (57.29577951308232, "deg/s"),
           "rad/s2": (57.29577951308232, "deg/s2"), "Pa": (1e-6, "MPa"), "m2": (1e4, "cm2")}


def display(unit: str | None) -> tuple[float, str]:
    """(factor, unit) to show a quantity of SI `unit` with."""
    return DISPLAY.get(unit or "1", (1.0, unit or "1"))


def labelled(name: str, unit: str | None) -> str:
    """'hht_superior [m]': a column or axis label that says its unit."""
    return f"{name} [{unit or '1'}]"


def suffixed(name: str, unit: str | None) -> str:
    """'hht_superior_at_90_mm': a metric name carrying its display unit."""
    tail = "_" + display(unit)[1].replace("/", "_per_")
    return name if tail == "_1" or name.endswith(tail) else name + tail
