"""ROS 2 CDR (XCDR1, little endian) for the log's FMI-variable messages: one field per
variable, typed as its FMI type: Real, Float64 and Float32 -> float64 (a Float32 widened
exactly), Integer and FMI 2.0 Enumeration -> int32, Int8..UInt64 -> int8..uint64, Boolean
-> bool, String -> string, Binary -> uint8[] (a sequence: ros2msg has no enumerations and
no bytes type). An array "Float64[2,3]" (`fmi_types.log_type`) is a fixed-size ros2 array
of its 6 values in row-major order; a Binary array cannot be logged (ros2msg has no
sequence of sequences).

Primitives are aligned to their size, counted from the end of the 4-byte encapsulation
header; a string is a uint32 length (with its NUL) and the UTF-8 bytes and a NUL, a
sequence a uint32 count and its elements. A message of scalar numbers and Booleans only is
one precompiled `struct` (padding included), so the all-Real messages of the shoulder
cost what they did.
"""
from __future__ import annotations

import struct

from .fmi_types import parse_log_type

HEADER = b"\x00\x01\x00\x00"
# FMI type -> (ros2msg type, struct code, size)
PRIMITIVES = {"Real": ("float64", "d", 8), "Float64": ("float64", "d", 8),
              "Float32": ("float64", "d", 8), "Integer": ("int32", "i", 4),
              "Enumeration": ("int32", "i", 4), "Boolean": ("bool", "?", 1),
              "Int8": ("int8", "b", 1), "UInt8": ("uint8", "B", 1), "Int16": ("int16", "h", 2),
              "UInt16": ("uint16", "H", 2), "Int32": ("int32", "i", 4),
              "UInt32": ("uint32", "I", 4), "Int64": ("int64", "q", 8),
              "UInt64": ("uint64", "Q", 8)}
VARIABLE_SIZE = {"String": "string", "Binary": "uint8[]"}


def ros2_type(log_type: str) -> str:
    """The ros2msg field type of a log type: "float64", "int8[4]", "string", "uint8[]"."""
    kind, count = parse_log_type(log_type)
    if kind == "Binary" and count is not None:
        raise ValueError(f"a {log_type} variable cannot be logged (ros2msg has no arrays "
                         "of sequences)")
    base = VARIABLE_SIZE.get(kind) or PRIMITIVES[kind][0]
    return base + (f"[{count}]" if count is not None else "")


class Layout:
    """Encoder and decoder of one message type, given the log types of its fields."""

    def __init__(self, types):
        self.types = list(types)
        self.fields = [parse_log_type(kind) for kind in self.types]
        for kind in self.types:
            ros2_type(kind)                   # refuses what cannot be logged
        self.fixed = all(kind in PRIMITIVES and count is None for kind, count in self.fields)
        if self.fixed:
            self.data_format = fixed_format(self.types)     # after the header
            self.struct = struct.Struct("<4s" + self.data_format)

    def encode(self, values) -> bytes:
        if self.fixed:
            return self.struct.pack(HEADER, *values)
        parts, offset = [HEADER], 0
        for (kind, count), value in zip(self.fields, values):
            for item in ([value] if count is None else value):
                data, alignment = encode_one(kind, item)
                padding = -offset % alignment
                parts.append(b"\x00" * padding + data)
                offset += padding + len(data)
        return b"".join(parts)

    def decode(self, data: bytes) -> tuple:
        if self.fixed:
            return self.struct.unpack(data)[1:]
        values, offset, body = [], 0, memoryview(data)[4:]
        for kind, count in self.fields:
            items = []
            for _ in range(1 if count is None else count):
                item, offset = decode_one(kind, body, offset)
                items.append(item)
            values.append(items[0] if count is None else items)
        return tuple(values)


def encode_one(kind, value) -> tuple[bytes, int]:
    """(CDR bytes, alignment) of one value."""
    if kind == "String":
        text = str(value).encode("utf-8") + b"\x00"
        return struct.pack("<I", len(text)) + text, 4
    if kind == "Binary":
        return struct.pack("<I", len(value)) + bytes(value), 4
    _, code, size = PRIMITIVES[kind]
    return struct.pack("<" + code, value), size


def decode_one(kind, body, offset) -> tuple:
    """(value, offset after it) of one value at `offset`."""
    if kind in VARIABLE_SIZE:
        offset += -offset % 4
        (length,) = struct.unpack_from("<I", body, offset)
        data = bytes(body[offset + 4:offset + 4 + length])
        value = data[:-1].decode("utf-8") if kind == "String" else data
        return value, offset + 4 + length
    _, code, size = PRIMITIVES[kind]
    offset += -offset % size
    return struct.unpack_from("<" + code, body, offset)[0], offset + size


def fixed_format(types) -> str:
    """struct format of fixed-size fields with CDR alignment padding ('x' bytes)."""
    text, offset = "", 0
    for kind in types:
        _, code, size = PRIMITIVES[kind]
        padding = -offset % size
        text += "x" * padding + code
        offset += padding + size
    return text
