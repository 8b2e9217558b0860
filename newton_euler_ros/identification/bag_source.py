"""
Identification samples from a rosbag2 recording of ``sensor_msgs/JointState``, in chunks.

Read with the pure-Python ``rosbags`` package (the optional extra ``bag``); joint states are
merged with the node's rules (:mod:`newton_euler_ros.joint_states`), see :mod:`.sources`.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from .bag_errors import bag_messages
from .bag_errors import decode
from .bag_errors import SourceError
from .samples import DEFAULT_CHUNK
from .samples import SampleChunk
from ..joint_states import JointStateMerger
from ..joint_states import model_entries
from ..joint_states import Rejected

DEFAULT_TOPIC = '/joint_states'


@dataclass
class BagStats:
    """What a bag read did: messages read, samples made, messages rejected per reason."""

    messages: int = 0
    samples: int = 0
    rejected: collections.Counter = None
    #: samples dropped because their stamp did not follow the previous sample's
    out_of_order: int = 0
    #: time of the last sample made
    last_t: float = -np.inf

    def __post_init__(self):
        if self.rejected is None:
            self.rejected = collections.Counter()


class EffortMerger(JointStateMerger):
    """
    :class:`JointStateMerger` that also merges ``effort`` (required with every message).

    The effort entries of the model joints are validated with the same rules as position
    before anything is merged, so a message is applied completely or not at all.
    """

    def __init__(self, joint_names: Sequence[str]):
        super().__init__(joint_names)
        self.effort = np.full(len(self.names), np.nan)

    def update_with_effort(self, names, position, velocity, effort, stamp, now) -> None:
        key = tuple(names)
        if key and not len(effort):
            raise Rejected('joint_states.no_effort', 'effort: empty (identification needs it)')
        if len(effort) != len(key):
            raise Rejected(
                'joint_states.length_mismatch',
                f'effort: {len(effort)} values for {len(key)} names',
            )
        if not key:
            raise Rejected('joint_states.empty', 'name: empty')
        _, src, sel, _ = self._plans.get(key) or self._plan(key)
        values = model_entries(effort, 'effort', key, src, len(key))  # checked before merging
        self.update(names, position, velocity, stamp, now)
        self.effort[sel] = values


def typestore():
    """Return the ``rosbags`` type store of ROS 2 Jazzy; :class:`SourceError` without the extra."""
    try:
        from rosbags.typesys import get_typestore
        from rosbags.typesys import Stores
    except ImportError as exc:
        raise SourceError(
            "reading rosbag2 needs the optional extra 'bag' (pure-Python rosbags): "
            "pip install 'newton_euler_ros[bag]'"
        ) from exc
    return get_typestore(Stores.ROS2_JAZZY)


def _connections(reader, topic: str, where: str):
    found = [c for c in reader.connections if c.topic == topic]
    if not found:
        topics = sorted({c.topic for c in reader.connections})
        raise SourceError(f'{where}: no topic {topic!r} (topics: {topics[:20]})')
    wrong = [c.msgtype for c in found if c.msgtype != 'sensor_msgs/msg/JointState']
    if wrong:
        raise SourceError(
            f'{where}: topic {topic!r} has type {wrong[0]}, not sensor_msgs/JointState'
        )
    return found


class _SampleBuffer:
    """Fixed-size arrays filled sample by sample, emptied into a :class:`SampleChunk`."""

    def __init__(self, size: int, n: int):
        self.t = np.empty(size)
        self.q, self.qd, self.effort = (np.empty((size, n)) for _ in range(3))
        self.count = 0
        self.start = 0
        self.velocity_given = True

    def add(self, t: float, merger: EffortMerger) -> None:
        k = self.count
        self.t[k] = t
        self.q[k], self.qd[k], self.effort[k] = merger.q, merger.qd, merger.effort
        self.count += 1

    def full(self) -> bool:
        return self.count == self.t.shape[0]

    def take(self) -> SampleChunk:
        k = self.count
        qd = self.qd[:k].copy() if self.velocity_given else None
        chunk = SampleChunk(
            self.t[:k].copy(), self.q[:k].copy(), qd, None, self.effort[:k].copy(), self.start
        )
        self.start += k
        self.count = 0
        self.velocity_given = True
        return chunk


def bag_chunks(
    path, joint_names, *, topic: str = DEFAULT_TOPIC, chunk_size: int = DEFAULT_CHUNK, stats=None
) -> Iterator[SampleChunk]:
    """Chunks of a rosbag2 recording (module docstring); ``stats``: a :class:`BagStats` to fill."""
    store = typestore()
    where = str(path)
    stats = stats if stats is not None else BagStats()
    merger = EffortMerger(joint_names)
    buffer = _SampleBuffer(max(1, int(chunk_size)), len(merger.names))
    pending = None  # stamp of the messages merged since the last sample
    reader = _open_bag(path)
    try:
        for connection, log_time, raw in bag_messages(
            reader, _connections(reader, topic, where), where
        ):
            msg = decode(store, raw, connection.msgtype, where)
            stats.messages += 1
            t = _stamp_seconds(msg.header.stamp, log_time)
            stamp = t if msg.header.stamp.sec or msg.header.stamp.nanosec else 0.0
            if pending is not None and t != pending:
                _finish_sample(pending, merger, buffer, stats)
                if buffer.full():
                    yield buffer.take()
            try:
                merger.update_with_effort(
                    msg.name, msg.position, msg.velocity, msg.effort, stamp, t
                )
            except Rejected as exc:
                stats.rejected[exc.reason] += 1
                continue
            buffer.velocity_given &= len(msg.velocity) > 0
            pending = t
        if pending is not None:
            _finish_sample(pending, merger, buffer, stats)
        if buffer.count:
            yield buffer.take()
    finally:
        reader.close()
    if stats.samples == 0:
        raise SourceError(
            f'{where}: topic {topic!r}: no complete sample of joints {list(merger.names)} '
            f'({stats.messages} messages, rejected: {dict(stats.rejected)})'
        )


def _finish_sample(t: float, merger: EffortMerger, buffer: _SampleBuffer, stats) -> None:
    """Turn the merged state at stamp ``t`` into a sample once every joint was seen."""
    if not merger.complete:
        return
    last = buffer.t[buffer.count - 1] if buffer.count else stats.last_t
    if t <= last:
        stats.out_of_order += 1
        return
    buffer.add(t, merger)
    stats.samples += 1
    stats.last_t = t


def write_joint_state_bag(
    path,
    joint_names,
    t,
    q,
    effort,
    qd=None,
    *,
    topic: str = DEFAULT_TOPIC,
    storage: str = 'sqlite3',
    groups: Sequence[Sequence[int]] | None = None,
) -> None:
    """
    Write samples as ``sensor_msgs/JointState`` messages into a new rosbag2 folder.

    ``groups``: one message per group and sample, naming the joints of the group in the
    group's order (e.g. ``[[3, 0], [2, 1]]``: two partial, reordered messages per sample);
    default one message with every joint. ``storage``: ``sqlite3`` or ``mcap``. Stamps and
    receive times are ``t``.
    """
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer

    store = typestore()
    names = list(joint_names)
    groups = [list(g) for g in (groups or [range(len(names))])]
    joint_state = store.types['sensor_msgs/msg/JointState']
    header, stamp = store.types['std_msgs/msg/Header'], store.types['builtin_interfaces/msg/Time']
    plugin = {'sqlite3': StoragePlugin.SQLITE3, 'mcap': StoragePlugin.MCAP}[storage]
    q, effort = np.asarray(q, dtype=float), np.asarray(effort, dtype=float)
    qd = None if qd is None else np.asarray(qd, dtype=float)
    with Writer(Path(path), version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(topic, joint_state.__msgtype__, typestore=store)
        for k, time_s in enumerate(np.asarray(t, dtype=float)):
            ns = int(round(time_s * 1e9))
            for g in groups:
                msg = joint_state(
                    header=header(stamp=stamp(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=''),
                    name=[names[i] for i in g],
                    position=q[k, g],
                    velocity=np.empty(0) if qd is None else qd[k, g],
                    effort=effort[k, g],
                )
                writer.write(conn, ns, store.serialize_cdr(msg, joint_state.__msgtype__))


def bag_time_span(path, topic: str) -> tuple[float, float]:
    """Return the stamps of the first and of the last message on ``topic`` of a bag."""
    store = typestore()
    reader = _open_bag(path)
    try:
        conns = _connections(reader, topic, str(path))
        first = next(bag_messages(reader, conns, str(path)), None)
        if first is None:
            raise SourceError(f'{path}: topic {topic!r}: no messages')
        last = None
        for start in (reader.end_time - 1_000_000_000, reader.start_time):
            begin = max(start, reader.start_time)
            for last in bag_messages(reader, conns, str(path), start=begin):
                pass
            if last is not None:
                break
        return _message_time(store, first, str(path)), _message_time(store, last, str(path))
    finally:
        reader.close()


def _open_bag(path):
    """Return an open ``rosbags`` reader (call :func:`typestore` first: it names the extra)."""
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(Path(path))
        reader.open()
    except Exception as exc:  # rosbags raises its own errors, OSError and yaml errors
        raise SourceError(f'{path}: cannot open as rosbag2: {exc}') from None
    return reader


def _message_time(store, message, where: str = 'bag') -> float:
    connection, log_time, raw = message
    return _stamp_seconds(decode(store, raw, connection.msgtype, where).header.stamp, log_time)


def _stamp_seconds(stamp, log_time: int) -> float:
    """
    Return the header stamp of a message in seconds.

    Header stamp [s] (int ns / 1e9: the double nearest it, what a CSV of the same samples
    holds); the receive time for unstamped messages.
    """
    seconds = (stamp.sec * 1_000_000_000 + stamp.nanosec) / 1e9
    return seconds if seconds > 0.0 else log_time / 1e9
