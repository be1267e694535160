"""The FMI variable types the master moves, FMI 2.0 and 3.0 alike: which are floating-point,
which integers (and their range), which arrays, and the type string a log channel records
(`log_type`: the FMI type, with the array's dimensions, as in "Float64[2,3]").

FMI 2.0: Real, Integer (32 bit), Enumeration (32 bit), Boolean, String. FMI 3.0 (§2.4.7):
Float32, Float64, Int8..UInt64, Enumeration (Int64), Boolean, String, Binary, Clock, each
scalar or an array (`<Dimension>`, values in row-major order). Clocks are refused
(`unsupported`).
"""
from __future__ import annotations

import math
import re

FLOATS = ("Real", "Float64", "Float32")
# integer type -> (least, one past the greatest value)
INTEGER_RANGES = {"Integer": (-2 ** 31, 2 ** 31),
                  **{f"Int{bits}": (-2 ** (bits - 1), 2 ** (bits - 1)) for bits in (8, 16, 32, 64)},
                  **{f"UInt{bits}": (0, 2 ** bits) for bits in (8, 16, 32, 64)}}
ARRAY_TYPE = re.compile(r"^(\w+)\[([0-9,]+)\]$")


def value_type(variable, fmi_version: str = "2.0") -> str:
    """The type its values have: an FMI 3.0 Enumeration is an Int64, FMI 2.0's an Integer
    (32 bit, logged as its own "Enumeration")."""
    return "Int64" if variable.type == "Enumeration" and fmi_version.startswith("3") \
        else variable.type


def shape(variable) -> tuple:
    """The array's dimensions (their start values), () for a scalar."""
    return tuple(getattr(variable, "shape", None) or ())


def size(variable) -> int:
    """How many values it holds (1 for a scalar)."""
    return math.prod(shape(variable))


def is_float(variable) -> bool:
    return variable.type in FLOATS


def integer_range(variable, fmi_version: str = "2.0"):
    """(least, one past the greatest) value of an integer type, or None."""
    return INTEGER_RANGES.get("Integer" if variable.type == "Enumeration"
                              and not fmi_version.startswith("3")
                              else value_type(variable, fmi_version))


def log_type(variable, fmi_version: str = "2.0") -> str:
    """Its type in a log channel's metadata: "Float64", "Int8[4]", "Float64[2,3]"."""
    dims = shape(variable)
    return value_type(variable, fmi_version) + (f"[{','.join(map(str, dims))}]" if dims else "")


def parse_log_type(text: str) -> tuple[str, int | None]:
    """("Float64", 6) from "Float64[2,3]", ("Real", None) from a scalar's "Real"."""
    match = ARRAY_TYPE.match(text)
    if match is None:
        return text, None
    return match.group(1), math.prod(int(n) for n in match.group(2).split(","))


def unsupported(variable) -> str | None:
    """Why the master cannot move this variable, or None."""
    if variable.type == "Clock" or getattr(variable, "clocks", None):
        return (f"{variable.name} is a clock or clocked variable (FMI 3.0 clocks are not "
                "supported by hht's master)")
    for dimension in getattr(variable, "dimensions", None) or ():
        if dimension.variable is not None and dimension.variable.variability == "tunable":
            return (f"{variable.name} has a tunable dimension ({dimension.variable.name}; "
                    "arrays of fixed size only)")
    return None
