"""Named layouts of the packed arrays the kernels read: each field's start index, generated
from a list of (name, size) in order (no hand-numbered offsets)."""
from __future__ import annotations


def field_starts(fields) -> tuple:
    """The start of each of `fields` ((name, size), ...) packed one after another, then the
    total size: unpack it into the index constants."""
    starts, total = [], 0
    for _, size in fields:
        starts.append(total)
        total += size
    return (*starts, total)
