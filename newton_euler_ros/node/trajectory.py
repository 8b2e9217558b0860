"""
Trajectory annotation, without ROS: a JointTrajectory's points -> inverse-dynamics efforts.

:func:`trajectory_efforts` validates a ``trajectory_msgs/JointTrajectory`` (its
``joint_names`` and ``points``) and returns ``effort`` for every point, in the trajectory's
own joint order, from :func:`newton_euler_ros.trajectory_io.annotate_efforts` (the library
function the CLI ``newton_euler annotate`` uses too). Rejections carry a key of
:data:`TRAJECTORY_REJECTIONS`. Cost: linear in the number of values.

:func:`annotate_serialized` does the same on the CDR bytes of the message and returns the
bytes of the annotated one: rclpy's C code holds the interpreter lock while it converts a
message (a 10^5-point Panda trajectory: 2.1 s to deserialize, 0.8 s to serialize, measured),
and that stalled the joint-state thread; here every step is Python or a bounded slice of
compiled work, so the interpreter switches threads every few milliseconds and a signal
aborts the work at once.
"""

from __future__ import annotations

import struct
from typing import Any, Callable, NamedTuple, Sequence

import numpy as np

from .inputs import Rejected
from .reference_cdr import CdrReader
from .stack import short_names
from ..model import RobotModel
from ..trajectory_io import annotate_efforts

__all__ = ['TRAJECTORY_REJECTIONS', 'annotate_serialized', 'trajectory_efforts']

#: points annotated per compiled call: each call holds the interpreter lock for its length
#: (Panda: about 1 ms per 500 points), between calls the joint-state thread gets it
SLICE_POINTS = 500

#: rejections of ``~/trajectory_in`` (nothing is published for a rejected trajectory)
TRAJECTORY_REJECTIONS = {
    'trajectory.no_points': 'JointTrajectory without points',
    'trajectory.duplicate_name': 'a joint name appears twice',
    'trajectory.unknown_name': 'a joint the model does not have',
    'trajectory.missing_joints': 'not every model joint named',
    'trajectory.length_mismatch': 'positions/velocities/accelerations of a point do not match '
    'joint_names',
    'trajectory.non_finite': 'NaN/Inf in a point',
    'trajectory.too_many_points': 'more points than trajectory.max_points',
    'trajectory.time_decreasing': 'a point has an earlier time_from_start than the one before',
    'trajectory.malformed': 'the serialized message cannot be read',
}


def _field(points: Sequence[Any], name: str, k: int, required: bool) -> np.ndarray:
    """``(N, k)`` values of ``points[*].<name>``; empty velocities/accelerations are zeros."""
    rows = np.zeros((len(points), k))
    for i, p in enumerate(points):
        values = getattr(p, name)
        if len(values) == 0 and not required:
            continue
        if len(values) != k:
            raise Rejected(
                'trajectory.length_mismatch',
                f'points[{i}].{name}: {len(values)} values for {k} joint_names',
            )
        rows[i] = values
    return rows


def trajectory_efforts(model: RobotModel, joint_names: Sequence[str], points) -> np.ndarray:
    """``(len(points), len(joint_names))`` efforts [N m or N], trajectory joint order."""
    names = list(joint_names)
    if not points:
        raise Rejected('trajectory.no_points', 'points: empty')
    check_names(model, names)
    q = _field(points, 'positions', len(names), True)
    qd = _field(points, 'velocities', len(names), False)
    qdd = _field(points, 'accelerations', len(names), False)
    return checked_efforts(model, names, q, qd, qdd)


def check_names(model: RobotModel, names: list) -> None:
    """Raise :class:`Rejected` unless ``names`` names every model joint once and no other."""
    if len(set(names)) != len(names):
        seen, dup = set(), []
        for n in names:
            if n in seen:
                dup.append(n)
            seen.add(n)
        raise Rejected('trajectory.duplicate_name', f'joint_names: {short_names(dup)} given twice')
    index = set(model.joint_names)
    unknown = [n for n in names if n not in index]
    if unknown:
        raise Rejected(
            'trajectory.unknown_name', f'joint_names: {short_names(unknown)} not in the model'
        )
    given = set(names)
    missing = [n for n in model.joint_names if n not in given]
    if missing:
        raise Rejected('trajectory.missing_joints', f'joint_names: {short_names(missing)} missing')


def checked_efforts(
    model: RobotModel, names: list, q, qd, qdd, going: Callable[[], bool] = lambda: True
) -> np.ndarray:
    """
    Return the efforts of finite ``(N, k)`` points, :data:`SLICE_POINTS` per compiled call.

    ``going()`` is asked between slices; False: the work stops (returns None).
    """
    for name, arr in (('positions', q), ('velocities', qd), ('accelerations', qdd)):
        if not np.isfinite(arr).all():
            i, j = np.argwhere(~np.isfinite(arr))[0]
            raise Rejected('trajectory.non_finite', f'points[{i}].{name}[{j}] is not finite')
    efforts = np.empty_like(q)
    for first in range(0, len(q), SLICE_POINTS):
        if not going():
            return None
        part = slice(first, first + SLICE_POINTS)
        with np.errstate(all='ignore'):  # an overflow is reported as a rejection, not on stderr
            efforts[part] = annotate_efforts(model, names, q[part], qd[part], qdd[part])
    if not np.isfinite(efforts).all():
        i, j = np.argwhere(~np.isfinite(efforts))[0]
        raise Rejected('trajectory.non_finite', f'effort of points[{i}][{j}] is not finite')
    return efforts


class SerializedTrajectory(NamedTuple):
    """The fields of a serialized JointTrajectory the annotation reads and writes back."""

    order: str  #: struct byte order of the message ('<' or '>')
    prefix: bytes  #: encapsulation, header and joint_names: copied to the output as they are
    names: list
    q: np.ndarray  #: (N, k) positions
    qd: np.ndarray  #: (N, k) velocities (zeros where a point has none)
    qdd: np.ndarray  #: (N, k) accelerations (zeros where a point has none)
    given: np.ndarray  #: (N, 2) bool: the point has velocities, accelerations
    times: np.ndarray  #: (N, 2) int64: time_from_start (sec, nanosec)


def _point_values(r: CdrReader, i: int, name: str, k: int, required: bool):
    values = r.doubles()
    if len(values) == k or (len(values) == 0 and not required):
        return values
    detail = f'points[{i}].{name}: {len(values)} values for {k} joint_names'
    raise Rejected('trajectory.length_mismatch', detail)


def parse_trajectory(raw: bytes, max_points: int) -> SerializedTrajectory:
    """
    Read a serialized JointTrajectory (XCDR1, either byte order); :class:`Rejected` if bad.

    More points than ``max_points`` are refused before any is read.
    """
    order = {b'\x00\x01': '<', b'\x00\x00': '>'}.get(bytes(raw[:2]))
    if order is None or len(raw) < 4:
        raise Rejected('trajectory.malformed', 'not plain CDR')
    r = CdrReader(raw, order)
    try:
        r.uint32(), r.uint32(), r.string()  # header: stamp, frame_id
        n_names = r.uint32()
        if n_names > len(raw) // 5:  # a name takes at least 5 bytes
            raise ValueError('truncated')
        names = [r.string() for _ in range(n_names)]
        prefix = bytes(raw[:r.at])
        count = r.uint32()
        if count > max_points:
            raise Rejected(
                'trajectory.too_many_points',
                f'points: {count} points, more than trajectory.max_points = {max_points}',
            )
        if count > len(raw) // 24:  # a point takes at least 24 bytes
            raise ValueError('truncated')
        regular = _regular_points(raw, r.at, order, prefix, names, count)
        return regular if regular is not None else _points(r, order, prefix, names, count)
    except (ValueError, UnicodeDecodeError, struct.error) as exc:
        raise Rejected('trajectory.malformed', f'{exc} at byte {r.at} of {len(raw)}') from None


def _points(r: CdrReader, order: str, prefix: bytes, names: list, count: int):
    k = len(names)
    q, qd, qdd = np.zeros((count, k)), np.zeros((count, k)), np.zeros((count, k))
    given = np.zeros((count, 2), dtype=bool)
    times = np.zeros((count, 2), dtype=np.int64)
    for i in range(count):
        q[i] = _point_values(r, i, 'positions', k, True)
        v = _point_values(r, i, 'velocities', k, False)
        a = _point_values(r, i, 'accelerations', k, False)
        r.doubles()  # effort: replaced
        given[i] = len(v) > 0, len(a) > 0
        if given[i, 0]:
            qd[i] = v
        if given[i, 1]:
            qdd[i] = a
        times[i] = r.uint32(), r.uint32()
    times[:, 0] = times[:, 0].astype(np.uint32).view(np.int32)  # sec is signed
    return SerializedTrajectory(order, prefix, names, q, qd, qdd, given, times)


def _layout(start: int, counts) -> tuple[list, int, int]:
    """
    Return where a point's fields lie when it starts at ``start`` (bytes after the header).

    ``counts``: of positions, velocities, accelerations, effort. Returns ``([(count at,
    values at)] per sequence, time_from_start at, size)``, offsets from ``start``; they
    depend on ``start`` modulo 8 only (the doubles are 8-aligned).
    """
    at, fields = start, []
    for count in counts:
        at += -at % 4
        count_at = at
        at += 4
        if count:
            at += -at % 8
        fields.append((count_at - start, at - start))
        at += 8 * count
    at += -at % 4
    return fields, at - start, at + 8 - start


class _Points(NamedTuple):
    """Where ``n`` points of the same lengths lie (offsets after the 4-byte header)."""

    starts: np.ndarray  #: (n,) start of each point
    fields: list  #: per sequence: ((n,) offset of its count, (n,) offset of its values)
    times: np.ndarray  #: (n,) offset of time_from_start
    end: int  #: offset after the last point


def _point_offsets(first: int, counts, n: int) -> _Points:
    """
    Return where ``n`` points of ``counts`` lie from ``first``.

    A point's size depends on its start modulo 8 only, so from the second point on the
    starts repeat with a period of two points (or one).
    """
    layouts = [_layout(first, counts)]  # of point 0, then of the two that repeat
    layouts.append(_layout(first + layouts[0][2], counts))
    layouts.append(_layout(first + layouts[0][2] + layouts[1][2], counts))
    i = np.arange(n)
    kind = np.where(i == 0, 0, 1 + (i - 1) % 2)
    later = np.maximum(i - 1, 0)
    starts = np.where(
        i == 0, first,
        first + layouts[0][2] + (later // 2) * (layouts[1][2] + layouts[2][2])
        + (later % 2) * layouts[1][2],
    )

    def at(pick):
        return starts + np.array([pick(layout) for layout in layouts])[kind]

    fields = [
        (at(lambda x, f=f: x[0][f][0]), at(lambda x, f=f: x[0][f][1]))
        for f in range(len(counts))
    ]
    return _Points(starts, fields, at(lambda x: x[1]), int(starts[-1]) + layouts[kind[-1]][2])


def _regular_points(raw: bytes, at: int, order: str, prefix: bytes, names: list, count: int):
    """
    Read ``count`` points at once with numpy when they all have the lengths of the first.

    A 10^5-point trajectory: tens of ms instead of seconds of per-point Python. None where
    the points differ (the per-point reader handles them) or the bytes do not fit.
    """
    k = len(names)
    if count == 0:
        return None
    r = CdrReader(raw, order)
    r.at = at
    counts = [len(r.doubles()) for _ in range(4)]
    if counts[0] != k or counts[1] not in (0, k) or counts[2] not in (0, k):
        return None
    points = _point_offsets(at - 4, counts, count)  # offsets after the 4-byte header
    if 4 + points.end > len(raw):
        return None
    words = np.frombuffer(raw, order + 'u4', (len(raw) - 4) // 4, 4)
    doubles = np.frombuffer(raw, order + 'f8', (len(raw) - 4) // 8, 4)
    values = []
    for (count_at, values_at), n in zip(points.fields, counts):
        if not (words[count_at // 4] == n).all():
            return None
        index = (values_at // 8)[:, None] + np.arange(n)
        values.append(doubles[index] if n else np.zeros((count, k)))
    time_at = points.times // 4
    times = np.stack([words[time_at].view(order + 'i4'), words[time_at + 1]], axis=1)
    given = np.tile([counts[1] > 0, counts[2] > 0], (count, 1))
    q, qd, qdd = values[0], values[1], values[2]
    return SerializedTrajectory(order, prefix, names, q, qd, qdd, given, times.astype(np.int64))


def check_times(times: np.ndarray) -> None:
    """Raise :class:`Rejected` if a time_from_start is earlier than the one before it."""
    ns = times[:, 0] * 1_000_000_000 + times[:, 1]
    back = np.flatnonzero(np.diff(ns) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise Rejected(
            'trajectory.time_decreasing',
            f'points[{i}].time_from_start {ns[i] * 1e-9:.9g} s is before '
            f'points[{i - 1}].time_from_start {ns[i - 1] * 1e-9:.9g} s',
        )


def _sequence(out: bytearray, order: str, values: np.ndarray | None) -> None:
    """Append a CDR sequence<double> (alignment relative to the 4-byte header)."""
    out += b'\0' * (-(len(out) - 4) % 4)
    out += struct.pack(order + 'I', 0 if values is None else len(values))
    if values is not None and len(values):
        out += b'\0' * (-(len(out) - 4) % 8)
        out += values.astype(order + 'f8', copy=False).tobytes()


def serialize_annotated(t: SerializedTrajectory, efforts: np.ndarray) -> bytes:
    """Return the CDR bytes of the trajectory ``t`` with ``efforts`` in every point."""
    n, k = t.q.shape
    if n and t.given.all(axis=0).tolist() == t.given.any(axis=0).tolist():
        return _serialize_regular(t, efforts)
    out = bytearray(t.prefix)
    out += b'\0' * (-(len(out) - 4) % 4)
    out += struct.pack(t.order + 'I', len(t.q))
    time_format = t.order + 'iI'
    for i in range(len(t.q)):
        _sequence(out, t.order, t.q[i])
        _sequence(out, t.order, t.qd[i] if t.given[i, 0] else None)
        _sequence(out, t.order, t.qdd[i] if t.given[i, 1] else None)
        _sequence(out, t.order, efforts[i])
        out += b'\0' * (-(len(out) - 4) % 4)
        out += struct.pack(time_format, int(t.times[i, 0]), int(t.times[i, 1]))
    return bytes(out)


def annotate_serialized(
    model: RobotModel, raw: bytes, max_points: int, going: Callable[[], bool] = lambda: True
) -> bytes | None:
    """
    Return the serialized annotated trajectory of serialized ``raw`` (None: ``going()`` ended).

    Checks as :func:`trajectory_efforts`, plus :data:`TRAJECTORY_REJECTIONS`'s
    ``too_many_points``, ``time_decreasing`` and ``malformed``.
    """
    t = parse_trajectory(raw, max_points)
    if not len(t.q):
        raise Rejected('trajectory.no_points', 'points: empty')
    check_names(model, t.names)
    check_times(t.times)
    efforts = checked_efforts(model, t.names, t.q, t.qd, t.qdd, going)
    return None if efforts is None else serialize_annotated(t, efforts)


def _serialize_regular(t: SerializedTrajectory, efforts: np.ndarray) -> bytes:
    """:func:`serialize_annotated` with numpy, when every point has the same fields."""
    n, k = t.q.shape
    counts = [k, k * bool(t.given[0, 0]), k * bool(t.given[0, 1]), k]
    count_at = len(t.prefix) - 4 + (-(len(t.prefix) - 4) % 4)  # after the 4-byte header
    points = _point_offsets(count_at + 4, counts, n)
    size = 4 + points.end
    out = np.zeros(size + (-size % 8) + 8, dtype=np.uint8)  # room for whole words
    out[:len(t.prefix)] = np.frombuffer(t.prefix, np.uint8)
    words = out[4:4 + (len(out) - 4) // 4 * 4].view(t.order + 'u4')
    doubles = out[4:4 + (len(out) - 4) // 8 * 8].view(t.order + 'f8')
    words[count_at // 4] = n
    for (at, values_at), count, column in zip(
        points.fields, counts, (t.q, t.qd, t.qdd, efforts)
    ):
        words[at // 4] = count
        if count:
            doubles[(values_at // 8)[:, None] + np.arange(k)] = column
    words[points.times // 4] = t.times[:, 0].astype(np.int32).view(np.uint32)
    words[points.times // 4 + 1] = t.times[:, 1]
    return out[:size].tobytes()
