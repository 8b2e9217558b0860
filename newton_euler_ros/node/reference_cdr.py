"""
The joint names and first point of a serialized ``trajectory_msgs/JointTrajectory``.

The node uses only ``points[0]`` of a ``~/reference``. Deserialized by rclpy, a reference of
10^5 points becomes 10^5 Python objects: ten of them left the node +56 MB (a bare rclpy
subscriber, after ``malloc_trim``), against +19 MB for the same messages taken as bytes.
This reads the CDR bytes (XCDR1, either byte order) up to the end of the first point and no
further (of a name list longer than the model's, only the names that prove it wrong); it
returns None where it cannot (another encoding, more than :data:`MAX_NAMES_HERE` names,
anything inconsistent), and the caller then deserializes the whole message as before.
"""

from __future__ import annotations

import struct
from typing import Callable
from typing import NamedTuple

import numpy as np

from .inputs import Rejected
from .report import clip

#: encapsulation identifiers of plain CDR (XCDR1), big and little endian
_CDR_BE, _CDR_LE = b'\x00\x00', b'\x00\x01'
#: names decoded in Python (~0.5 us each); a longer list is left to rclpy's C code
MAX_NAMES_HERE = 4096


class FirstPoint(NamedTuple):
    """``points[0]`` of a JointTrajectory: the fields the node reads."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


class CdrReader:
    """Bounds-checked CDR reading; alignment is relative to the end of the 4-byte header."""

    def __init__(self, raw: bytes, order: str):
        self.raw, self.order, self.at = raw, order, 4

    def _align(self, size: int) -> None:
        self.at += -(self.at - 4) % size

    def uint32(self) -> int:
        self._align(4)
        if self.at + 4 > len(self.raw):
            raise ValueError('truncated')
        (value,) = struct.unpack_from(self.order + 'I', self.raw, self.at)
        self.at += 4
        return value

    def string(self) -> str:
        size = self.uint32()  # with the terminating NUL
        end = self.at + size
        if size == 0 or end > len(self.raw) or self.raw[end - 1] != 0:
            raise ValueError('bad string')
        text = self.raw[self.at:end - 1].decode('utf-8')
        self.at = end
        return text

    def doubles(self) -> np.ndarray:
        count = self.uint32()
        if count:
            self._align(8)
        end = self.at + 8 * count
        if end > len(self.raw):
            raise ValueError('truncated')
        values = np.frombuffer(self.raw, self.order + 'f8', count, self.at).astype(float)
        self.at = end
        return values


def parse_reference(raw: bytes, keep: int | None = None) -> tuple | None:
    """
    Return ``(joint_names, [points[0]], len(joint_names))`` (``[]`` without points) or None.

    None: not plain CDR, too many names to decode here, or malformed (rclpy decides).
    ``keep``: a list of more names than this is not read further: ``(its first keep + 1
    names, None, its length)`` (the caller rejects it from those; a list of 10^5 names then
    costs microseconds instead of rclpy's 16 ms and the node's checks).
    """
    order = {_CDR_LE: '<', _CDR_BE: '>'}.get(bytes(raw[:2]))
    if order is None or len(raw) < 4:
        return None
    r = CdrReader(raw, order)
    try:
        r.uint32()  # header.stamp.sec
        r.uint32()  # header.stamp.nanosec
        r.string()  # header.frame_id
        count = r.uint32()
        # each string takes at least 5 bytes (its length and a NUL): else not a message
        if keep is not None and keep < count <= len(raw) // 5:
            return [r.string() for _ in range(keep + 1)], None, count
        if count > MAX_NAMES_HERE:
            return None
        names = [r.string() for _ in range(count)]
        if r.uint32() == 0:
            return names, [], count
        point = FirstPoint(r.doubles(), r.doubles(), r.doubles())
        r.doubles()  # effort: read so that a truncated first point is caught
    except (ValueError, UnicodeDecodeError):
        return None
    return names, [point], count


def reference_of(
    raw: bytes, deserialize: Callable[[bytes], object], keep: int | None = None
) -> tuple:
    """
    Return ``(joint_names, points, names in the message)`` of serialized ``raw``.

    ``points``: at least the first; None when the message has more than ``keep`` names
    (``joint_names`` is then its first ``keep + 1``, :func:`parse_reference`).
    ``deserialize`` (rclpy's, for a JointTrajectory) where :func:`parse_reference` cannot;
    bytes it refuses too raise ``Rejected('reference.malformed')``.
    """
    parsed = parse_reference(raw, keep)
    if parsed is not None:
        return parsed
    try:
        msg = deserialize(raw)
    except Exception as exc:  # noqa: BLE001 - rclpy raises several types for bad bytes
        raise Rejected('reference.malformed', clip(f'{len(raw)} bytes: {exc}')) from None
    return msg.joint_names, msg.points, len(msg.joint_names)
