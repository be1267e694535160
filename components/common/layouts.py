"""Named layouts of the packed arrays the kernels read: each field's start index, generated
from the fields' sizes in order (no hand-numbered offsets)."""
from __future__ import annotations


def layout(*sizes) -> tuple:
    """The start of each of consecutive fields of `sizes` in a packed array, then its size."""
    starts = [0]
    for size in sizes:
        starts.append(starts[-1] + size)
    return tuple(starts)


def field_starts(fields) -> tuple:
    """`layout` of `fields` ((name, size), ...): unpack it into the index constants."""
    return layout(*(size for _, size in fields))
