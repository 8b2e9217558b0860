"""
Messages published per joint state, serialized once and overwritten in place.

The node publishes up to seven messages per JointState (feed-forward, effort command, gravity
compensation, mass matrix; external torque, wrench and collision with effort). Built as
rclpy messages, most of their cost is the constructors and field checks (a JointState: about
15 us to build, 10 us to publish, in one process); serialized once per model, with the
stamp and the numbers written into the bytes per message, a publish costs about 2.5 us. The
rmw's own serialization makes the bytes, so subscribers get exactly the message they would
otherwise. A template that cannot be made (another byte order) leaves the caller to
publish messages.
"""

from __future__ import annotations

import struct

import numpy as np
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension

#: placeholder values the templates are serialized with, found again in the bytes
_STAMP = (0x5EED1234, 0x0BADF00D)
#: the ``stamp`` field of a template: header.stamp (sec, nanosec)
STAMP_FIELD = ('iI', _STAMP)


def placeholders(n: int) -> list[float]:
    """Return ``n`` distinct doubles near 1e-300, a value no real output takes."""
    return [1.0e-300 * (1.0 + 0.1234567 * k) for k in range(n)]


class SerializedTemplate:
    """
    A serialized message whose fixed-size fields are overwritten in place.

    ``fields``: name -> ``(struct format, placeholder values)``; the prototype message carries
    the placeholders, whose bytes must occur exactly once in its serialization (little-endian
    CDR). ``ValueError`` otherwise: the caller publishes messages then.
    """

    def __init__(self, prototype, fields: dict):
        raw = serialize_message(prototype)
        if raw[:2] != b'\x00\x01':  # CDR little endian encapsulation
            raise ValueError('not little-endian CDR')
        self._buffer = bytearray(raw)
        self._fields = {}
        for name, (fmt, values) in fields.items():
            packer = struct.Struct('<' + fmt)
            key = packer.pack(*values)
            at = raw.find(key)
            if at < 0 or raw.find(key, at + 1) >= 0:
                raise ValueError(f'{name}: placeholder not found once')
            self._fields[name] = (packer, at)

    def write(self, name: str, *values) -> None:
        packer, at = self._fields[name]
        packer.pack_into(self._buffer, at, *values)

    def write_array(self, name: str, values: np.ndarray) -> None:
        """Write float64 ``values`` (as many as the field holds) in one copy."""
        packer, at = self._fields[name]
        self._buffer[at:at + packer.size] = np.ascontiguousarray(values, '<f8').tobytes()

    def serialized(self) -> bytes:
        return bytes(self._buffer)


def stamped(msg):
    """``msg`` with the placeholder stamp in its header."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = _STAMP
    return msg


def joint_state_template(names) -> SerializedTemplate:
    """Make a JointState of ``names`` and ``effort`` only (fields ``stamp``, ``values``)."""
    js = stamped(JointState())
    js.name = list(names)
    js.effort = placeholders(len(names))
    fmt = f'{len(names)}d'
    return SerializedTemplate(js, {'stamp': STAMP_FIELD, 'values': (fmt, js.effort)})


def array_template(count: int, rows: int | None = None) -> SerializedTemplate:
    """
    Make a Float64MultiArray of ``count`` values (field ``values``).

    With ``rows``: the row-major layout of a ``rows`` x ``count // rows`` matrix (the mass
    matrix), as ``rows`` / ``cols`` dimensions.
    """
    msg = Float64MultiArray()
    if rows is not None:
        cols = count // rows
        msg.layout.dim = [
            MultiArrayDimension(label='rows', size=rows, stride=count),
            MultiArrayDimension(label='cols', size=cols, stride=cols),
        ]
    msg.data = placeholders(count)
    return SerializedTemplate(msg, {'values': (f'{count}d', msg.data)})
