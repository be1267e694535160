"""Protobuf wire bytes of the scene's Foxglove messages (foxglove.FrameTransform, and
foxglove.SceneUpdate of one entity with arrow, sphere and line primitives), written
directly: the bytes the foxglove-sdk's `encode` gives for the same message (proto3: fields
in number order, a scalar equal to zero left out, a submessage that is set written even
when empty, float64 little-endian; tests/test_scene_wire.py compares them message by
message). The muscle lines' points, most of a frame's bytes, are packed by one numpy
record array (`PointEntries`); the constant fields of a primitive are encoded once.
"""
from __future__ import annotations

import functools
import struct

import numpy as np

DOUBLE = struct.Struct("<d")
# double fields 1-3 and 1-4 (x, y, z[, w]; r, g, b, a), none of them zero
THREE, FOUR = struct.Struct("<BdBdBd"), struct.Struct("<BdBdBdBd")
SMALL = [bytes((value,)) for value in range(0x80)]        # one-byte varints and tags
POINTS_FIELD = 5                      # LinePrimitive.points
# a LinePrimitive.points entry of a Point3 whose three coordinates are not zero
POINT_ENTRY = np.dtype([("tag", "u1"), ("length", "u1"), ("x_tag", "u1"), ("x", "<f8"),
                        ("y_tag", "u1"), ("y", "<f8"), ("z_tag", "u1"), ("z", "<f8")])


def varint(value: int) -> bytes:
    """A base-128 varint; a negative value as its 64-bit two's complement."""
    if 0 <= value < 0x80:
        return SMALL[value]
    if 0 <= value < 0x4000:
        return bytes((value & 0x7F | 0x80, value >> 7))
    value &= (1 << 64) - 1
    data = bytearray()
    while value > 0x7F:
        data.append(value & 0x7F | 0x80)
        value >>= 7
    data.append(value)
    return bytes(data)


def submessage(number: int, body: bytes) -> bytes:
    """A length-delimited field (a message, a string) of field number `number` < 16."""
    return SMALL[number << 3 | 2] + varint(len(body)) + body


def text(number: int, value: str) -> bytes:
    return submessage(number, value.encode()) if value else b""


def flag(number: int, value: bool) -> bytes:
    return SMALL[number << 3] + SMALL[1] if value else b""


def doubles(values, first: int = 1) -> bytes:
    """Consecutive double fields from number `first` (x, y, z[, w]; r, g, b, a), those
    equal to zero left out."""
    if first == 1 and all(values):            # the common case: one precompiled struct
        if len(values) == 3:
            return THREE.pack(0x09, values[0], 0x11, values[1], 0x19, values[2])
        if len(values) == 4:
            return FOUR.pack(0x09, values[0], 0x11, values[1], 0x19, values[2], 0x21,
                             values[3])
    return b"".join(SMALL[(first + k) << 3 | 1] + DOUBLE.pack(value)
                    for k, value in enumerate(values) if value != 0.0)


@functools.lru_cache(maxsize=64)
def constant(number: int, values: tuple, first: int = 1) -> bytes:
    """`submessage(number, doubles(values, first))`, or the bare fields for number 0,
    encoded once (sizes, colours, fixed dimensions)."""
    fields = doubles(values, first)
    return submessage(number, fields) if number else fields


def timestamp(time_ns: int) -> bytes:
    """google.protobuf.Timestamp or Duration (seconds, nanos) of a time in ns."""
    seconds, nanos = divmod(time_ns, 1_000_000_000)
    return ((b"\x08" + varint(seconds) if seconds else b"")
            + (b"\x10" + varint(nanos) if nanos else b""))


def pose(position, orientation) -> bytes:
    return submessage(1, doubles(position)) + submessage(2, doubles(orientation))


def frame_transform(stamp: bytes, parent, child, translation, rotation) -> bytes:
    """`stamp`: the encoded `timestamp`."""
    return (submessage(1, stamp) + text(2, parent) + text(3, child)
            + submessage(4, doubles(translation)) + submessage(5, doubles(rotation)))


def sphere(pose_bytes: bytes, size: tuple, color: tuple) -> bytes:
    return submessage(1, pose_bytes) + constant(2, size) + constant(3, color)


def arrow(pose_bytes: bytes, shaft_length: float, shaft_diameter: float,
          head_length: float, head_diameter: float, color: tuple) -> bytes:
    return (submessage(1, pose_bytes) + doubles((shaft_length,), first=2)
            + constant(0, (shaft_diameter, head_length, head_diameter), first=3)
            + constant(6, color))


def line_fields(line_type: int, pose_bytes: bytes, thickness: float,
                scale_invariant: bool) -> bytes:
    """A LinePrimitive's fields before its points (type, pose, thickness, scale_invariant)."""
    return ((b"\x08" + varint(line_type) if line_type else b"") + submessage(2, pose_bytes)
            + doubles((thickness,), first=3) + flag(4, scale_invariant))


def line_color(color: tuple) -> bytes:
    """A LinePrimitive's color field, after its points."""
    return constant(6, color)


def point_entries(points) -> bytes:
    """The LinePrimitive.points entries of (x, y, z) rows, one by one."""
    return b"".join(submessage(POINTS_FIELD, doubles(row)) for row in points)


class PointEntries:
    """The points entries of many rows at once, from a record array whose tags are set
    once; valid for the rows without a zero coordinate (`full`)."""

    def __init__(self, rows: int):
        self.entries = np.zeros(rows, POINT_ENTRY)
        self.entries["tag"] = POINTS_FIELD << 3 | 2
        self.entries["length"] = POINT_ENTRY.itemsize - 2
        for k, name in enumerate("xyz"):
            self.entries[f"{name}_tag"] = (k + 1) << 3 | 1

    def pack(self, points: np.ndarray) -> tuple:
        """(entries of every row back to back, POINT_ENTRY.itemsize bytes each; [is the
        row's entry valid]) of `points` (rows x 3)."""
        if len(points) > len(self.entries):
            self.__init__(len(points))
        entries = self.entries[:len(points)]
        entries["x"], entries["y"], entries["z"] = points.T
        return entries.tobytes(), points.all(axis=1).tolist()


def scene_update(stamp: bytes, frame_id: str, entity_id: str, lifetime: bytes,
                 frame_locked: bool, arrows=(), spheres=(), lines=()) -> bytes:
    """A SceneUpdate of one SceneEntity; `stamp` and `lifetime` the encoded `timestamp`s,
    the primitives their encoded messages."""
    entity = b"".join([submessage(1, stamp), text(2, frame_id), text(3, entity_id),
                       submessage(4, lifetime), flag(5, frame_locked),
                       *[submessage(7, item) for item in arrows],
                       *[submessage(9, item) for item in spheres],
                       *[submessage(11, item) for item in lines]])
    return submessage(2, entity)
