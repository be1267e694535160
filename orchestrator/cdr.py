"""ROS 2 CDR (XCDR1, little endian) for the log's FMI-variable messages: one field per
variable, typed as its FMI type: Real -> float64, Integer and Enumeration -> int32,
Boolean -> bool, String -> string (ros2msg has no enumerations).

Primitives are aligned to their size, counted from the end of the 4-byte encapsulation
header; a string is a uint32 length (with its NUL) and the UTF-8 bytes and a NUL. A
message without strings is one precompiled `struct` (padding included), so the all-Real
messages of the shoulder cost what they did.
"""
from __future__ import annotations

import struct

HEADER = b"\x00\x01\x00\x00"
ROS2_TYPES = {"Real": "float64", "Integer": "int32", "Enumeration": "int32",
              "Boolean": "bool", "String": "string"}
FORMATS = {"Real": ("d", 8), "Integer": ("i", 4), "Enumeration": ("i", 4),
           "Boolean": ("?", 1)}


class Layout:
    """Encoder and decoder of one message type, given the FMI types of its fields."""

    def __init__(self, types):
        self.types = list(types)
        self.has_strings = "String" in self.types
        if not self.has_strings:
            self.data_format = fixed_format(self.types)     # after the header
            self.struct = struct.Struct("<4s" + self.data_format)

    def encode(self, values) -> bytes:
        if not self.has_strings:
            return self.struct.pack(HEADER, *values)
        parts, offset = [HEADER], 0
        for kind, value in zip(self.types, values):
            if kind == "String":
                text = str(value).encode("utf-8") + b"\x00"
                padding = -offset % 4
                parts.append(b"\x00" * padding + struct.pack("<I", len(text)) + text)
                offset += padding + 4 + len(text)
            else:
                code, size = FORMATS[kind]
                padding = -offset % size
                parts.append(b"\x00" * padding + struct.pack("<" + code, value))
                offset += padding + size
        return b"".join(parts)

    def decode(self, data: bytes) -> tuple:
        if not self.has_strings:
            return self.struct.unpack(data)[1:]
        values, offset, body = [], 0, memoryview(data)[4:]
        for kind in self.types:
            if kind == "String":
                offset += -offset % 4
                (length,) = struct.unpack_from("<I", body, offset)
                values.append(bytes(body[offset + 4:offset + 3 + length]).decode("utf-8"))
                offset += 4 + length
            else:
                code, size = FORMATS[kind]
                offset += -offset % size
                values.append(struct.unpack_from("<" + code, body, offset)[0])
                offset += size
        return tuple(values)


def fixed_format(types) -> str:
    """struct format of fixed-size fields with CDR alignment padding ('x' bytes)."""
    text, offset = "", 0
    for kind in types:
        code, size = FORMATS[kind]
        padding = -offset % size
        text += "x" * padding + code
        offset += padding + size
    return text
