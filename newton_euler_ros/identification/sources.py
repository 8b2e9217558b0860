"""
Identification data read in chunks: CSV files and rosbag2 recordings (ROS-free).

Every source yields :class:`SampleChunk` objects of at most ``chunk_size`` samples in time
order, so a recording of any length is read with bounded memory.

* CSV (:func:`csv_chunks`): the trajectory format of ``newton_euler torques``
  (:mod:`newton_euler_ros.trajectory_io`: ``t``, ``q_<joint>``, optional ``qd_<joint>``,
  ``qdd_<joint>``) plus the measured ``effort_<joint>`` of every joint. ``qd``/``qdd``
  columns are all-or-none per kind; missing ones are ``None`` in the chunks (data
  preparation differentiates them).
* rosbag2 (:func:`bag_chunks`): a bag folder, ``.mcap`` or ``.db3`` file read with the
  pure-Python ``rosbags`` package, ``sensor_msgs/JointState`` on one topic. Names are mapped
  like the node maps them (:class:`~newton_euler_ros.joint_states.JointStateMerger`: partial
  and reordered messages merged, names of other joints ignored, invalid messages rejected
  with the node's reasons); the effort of each joint comes from the last accepted message
  naming it (a message without effort is rejected as ``joint_states.no_effort``). One
  sample per header stamp: the merged state once every message with that stamp is in
  (unstamped messages use the bag's receive time). ``qd`` is the messages' velocity when
  every accepted message of a chunk had one, else ``None``; ``qdd`` is always ``None``
  (JointState carries no acceleration).

The result of a bag equals the result of the same samples written as CSV
(:func:`write_samples_csv`).
"""

from __future__ import annotations

import collections
import dataclasses
from dataclasses import dataclass
import itertools
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from .bag_errors import bag_messages
from .bag_errors import decode
from .bag_errors import SourceError
from ..joint_states import JointStateMerger
from ..joint_states import model_entries
from ..joint_states import Rejected

__all__ = [
    'SampleChunk',
    'SourceError',
    'DEFAULT_TOPIC',
    'DEFAULT_CHUNK',
    'csv_chunks',
    'bag_chunks',
    'data_chunks',
    'is_bag',
    'write_samples_csv',
    'write_joint_state_bag',
    'BagStats',
    'time_span',
    'windows',
]

DEFAULT_TOPIC = '/joint_states'
#: samples per chunk: 5000 7-joint samples make a 5000 x 7 x 13*7 regressor (25 MB), small
#: enough for two workers and big enough that per-chunk overhead stays under 1 %
DEFAULT_CHUNK = 5000
_KINDS = ('q', 'qd', 'qdd', 'effort')
_TIME_COLUMNS = ('t', 'time')


@dataclass(frozen=True)
class SampleChunk:
    """
    Consecutive samples: ``t`` (N,), ``q``, ``qd``, ``qdd``, ``effort`` (N, n), model order.

    ``qd``/``qdd`` are ``None`` when the data does not carry them. ``start``: index of the
    first sample in its recording. ``own``: for a window (:func:`windows`), the positions of
    the chunk's own samples in it (``None``: all).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None
    qdd: np.ndarray | None
    effort: np.ndarray
    start: int = 0
    own: slice | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])


def is_bag(path) -> bool:
    """
    Tell whether ``path`` is a bag.

    A rosbag2 folder (with ``metadata.yaml``) or a ``.mcap``/``.db3`` file.
    """
    p = Path(path)
    return (p.is_dir() and (p / 'metadata.yaml').is_file()) or p.suffix in ('.mcap', '.db3')


def data_chunks(path, joint_names, *, topic=DEFAULT_TOPIC, chunk_size=DEFAULT_CHUNK, stats=None):
    """Chunks of a CSV file or a rosbag2 recording (:func:`is_bag`), see the module docstring."""
    if is_bag(path):
        return bag_chunks(path, joint_names, topic=topic, chunk_size=chunk_size, stats=stats)
    return csv_chunks(path, joint_names, chunk_size=chunk_size)


# ---------------------------------------------------------------------------- CSV
def csv_columns(header: list[str], joints: tuple, where: str) -> dict:
    """``{(kind, joint index) | ('t', None): column}``; every problem named."""
    known = {name: ('t', None) for name in _TIME_COLUMNS}
    for i, j in enumerate(joints):
        known[j] = ('q', i)
        for kind in _KINDS:
            known[f'{kind}_{j}'] = (kind, i)
    columns: dict = {}
    for c, name in enumerate(header):
        key = known.get(name)
        if key is None:
            raise SourceError(
                f'{where}: column {name!r} is not t, q_/qd_/qdd_/effort_<joint> of the model '
                f'joints {list(joints)}'
            )
        if key in columns:
            raise SourceError(f'{where}: column {name!r} duplicates column {columns[key] + 1}')
        columns[key] = c
    if ('t', None) not in columns:
        raise SourceError(f"{where}: missing column 't' (time in seconds)")
    for kind in ('q', 'effort', 'qd', 'qdd'):
        missing = [j for i, j in enumerate(joints) if (kind, i) not in columns]
        optional = kind in ('qd', 'qdd') and len(missing) == len(joints)
        if missing and not optional:
            raise SourceError(
                f'{where}: missing column(s) '
                + ', '.join(f"'{kind}_{j}'" for j in missing)
                + (' (give qd_/qdd_ for every joint or for none)' if kind in ('qd', 'qdd') else '')
            )
    return columns


#: the longest CSV line read [characters]: a row of numbers for hundreds of joints fits many
#: times over; a file with one gigantic line is refused instead of being read whole
MAX_LINE_CHARS = 1 << 20


def data_lines(fh, first: int = 1) -> Iterator[tuple[int, str]]:
    """
    Yield (line number, text) of the lines that are neither blank nor ``#`` comments.

    :class:`SourceError` for a line longer than :data:`MAX_LINE_CHARS`, read no further.
    """
    number = first - 1
    while True:
        line = fh.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE_CHARS:
            raise SourceError(
                f'line {number}: longer than {MAX_LINE_CHARS} characters (not a table of numbers)'
            )
        if line.strip() and not line.lstrip().startswith('#'):
            yield number, line


def parse_rows(lines: list[tuple[int, str]], width: int, where: str) -> np.ndarray:
    try:
        arr = np.loadtxt([ln for _, ln in lines], delimiter=',', ndmin=2)
    except ValueError:
        raise _first_bad_line(lines, width, where) from None
    if arr.shape[1] != width:
        raise _first_bad_line(lines, width, where)
    bad = ~np.isfinite(arr)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise SourceError(f'{where}: line {lines[r][0]}, field {c + 1}: non-finite value')
    return arr


def _first_bad_line(lines: list[tuple[int, str]], width: int, where: str) -> SourceError:
    """Return the error of the first line without ``width`` numbers (the block did not parse)."""
    for number, line in lines:
        fields = line.rstrip('\r\n').split(',')
        if len(fields) != width:
            return SourceError(
                f'{where}: line {number}: {len(fields)} fields, the header has {width}'
            )
        for k, field in enumerate(fields):
            try:
                float(field)
            except ValueError:
                return SourceError(
                    f'{where}: line {number}, field {k + 1}: not a number: {field.strip()[:40]!r}'
                )
    return SourceError(f'{where}: lines {lines[0][0]}..{lines[-1][0]}: not a table of numbers')


def columns_of(arr: np.ndarray, columns: dict, kind: str, n: int) -> np.ndarray | None:
    if (kind, 0) not in columns:
        return None
    return arr[:, [columns[(kind, i)] for i in range(n)]]


def check_time_increases(t: np.ndarray, previous: float, line_of, where: str) -> None:
    """
    Raise :class:`SourceError` unless ``t`` increases strictly from ``previous`` on.

    ``line_of(k)``: the file line of ``t[k]``, looked up only for the message.
    """
    steps = np.diff(np.concatenate([[previous], t]))
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise SourceError(
            f'{where}: line {line_of(k)}: time {t[k]:g} is not after the previous row (time '
            'must increase strictly)'
        )


def csv_chunks(path, joint_names, *, chunk_size: int = DEFAULT_CHUNK) -> Iterator[SampleChunk]:
    """Chunks of an identification CSV (module docstring); :class:`SourceError` on bad data."""
    joints = tuple(joint_names)
    n = len(joints)
    where = str(path)
    try:
        fh = open(path, newline='')
    except OSError as exc:
        raise SourceError(f'{where}: cannot read: {exc.strerror or exc}') from None
    with fh:
        lines = data_lines(fh)
        first = next(lines, None)
        if first is None:
            raise SourceError(f'{where}: empty file (expected a header row)')
        header = [h.strip() for h in first[1].split(',')]
        columns = csv_columns(header, joints, where)
        start, last_t = 0, -np.inf
        while True:
            block = list(itertools.islice(lines, max(1, int(chunk_size))))
            if not block:
                break
            arr = parse_rows(block, len(header), where)
            t = arr[:, columns[('t', None)]]
            check_time_increases(t, last_t, lambda k: block[k][0], where)
            yield SampleChunk(
                t.copy(),
                *(columns_of(arr, columns, kind, n) for kind in ('q', 'qd', 'qdd', 'effort')),
                start=start,
            )
            start += len(block)
            last_t = float(t[-1])
    if start == 0:
        raise SourceError(f'{where}: no data rows after the header')


def write_samples_csv(path, joint_names, t, q, effort, qd=None, qdd=None) -> None:
    """Write identification samples in the format :func:`csv_chunks` reads (``%.17g``: exact)."""
    names = list(joint_names)
    header = ['t'] + [f'q_{j}' for j in names]
    blocks = [np.asarray(t, dtype=float)[:, None], np.asarray(q, dtype=float)]
    for kind, values in (('qd', qd), ('qdd', qdd), ('effort', effort)):
        if values is not None:
            header += [f'{kind}_{j}' for j in names]
            blocks.append(np.asarray(values, dtype=float))
    np.savetxt(
        path, np.hstack(blocks), fmt='%.17g', delimiter=',', header=','.join(header), comments=''
    )


def _csv_time_span(path, joint_names) -> tuple[float, float]:
    """Return the times of the first and the last data row, reading the head and the tail only."""
    first = next(csv_chunks(path, joint_names, chunk_size=1))  # checks the header too
    with open(path, newline='') as fh:
        header = [h.strip() for h in next(data_lines(fh))[1].split(',')]
    with open(path, 'rb') as fh:
        size = fh.seek(0, 2)
        fh.seek(max(0, size - 65536))  # a row is far shorter than 64 KiB
        tail = fh.read().decode(errors='replace').splitlines()
    last_row = [(0, ln) for ln in tail if ln.strip() and not ln.lstrip().startswith('#')][-1:]
    last = parse_rows(last_row, len(header), str(path))
    column = csv_columns(header, tuple(joint_names), str(path))[('t', None)]
    return float(first.t[0]), float(last[0, column])


def time_span(path, joint_names, *, topic: str = DEFAULT_TOPIC) -> tuple[float, float]:
    """
    ``(first, last)`` sample time of a CSV file or a bag, without reading all of it.

    For a bag: the stamps of the first message and of the last message on ``topic``.
    """
    if not is_bag(path):
        return _csv_time_span(path, joint_names)
    store = _typestore()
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
    """Return an open ``rosbags`` reader (call :func:`_typestore` first: it names the extra)."""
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


# ---------------------------------------------------------------------------- rosbag2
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


def _typestore():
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
    store = _typestore()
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

    store = _typestore()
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


# ---------------------------------------------------------------------------- windows
def join_chunks(parts: Sequence[SampleChunk], start: int) -> SampleChunk:
    """One chunk of consecutive chunks (``None`` columns stay ``None`` if any part lacks them)."""
    if len(parts) == 1:
        return parts[0]

    def cat(name):
        values = [getattr(p, name) for p in parts]
        return None if any(v is None for v in values) else np.concatenate(values)

    return SampleChunk(*(cat(k) for k in ('t', 'q', 'qd', 'qdd', 'effort')), start=start)


def _sliced(chunk: SampleChunk, part: slice) -> SampleChunk:
    def cut(v):
        return None if v is None else v[part]

    first = part.start or 0
    if first < 0:
        first += len(chunk)
    return SampleChunk(
        *(cut(getattr(chunk, k)) for k in ('t', 'q', 'qd', 'qdd', 'effort')),
        start=chunk.start + first,
    )


def windows(chunks: Iterator[SampleChunk], halo: int) -> Iterator[SampleChunk]:
    """
    Extend each chunk by ``halo`` samples of its neighbours on both sides.

    Each chunk extended by ``halo`` samples of its neighbours on both sides (``own``: where
    the chunk's samples are in the window).

    A filter whose output depends on the input within ``halo`` samples then gives, window by
    window, on the ``own`` samples, what it gives on the whole recording. Every chunk but the
    last needs at least ``halo`` samples (:class:`ValueError`); a shorter last one joins the
    one before.
    """
    chunks = iter(chunks)
    if halo <= 0:
        yield from chunks
        return
    current = next(chunks, None)
    before = None
    while current is not None:
        following = next(chunks, None)
        if following is not None and min(len(current), len(following)) < halo:
            after = next(chunks, None)
            if after is not None or len(current) < halo:
                raise ValueError(
                    f'windows: a chunk of {min(len(current), len(following))} samples; every '
                    f'chunk but the last needs at least the halo ({halo} samples)'
                )
            current, following = join_chunks([current, following], current.start), None
        parts = [p for p in (before, current) if p is not None]
        if following is not None:
            parts.append(_sliced(following, slice(0, halo)))
        start = before.start if before is not None else current.start
        ahead = len(before) if before is not None else 0
        own = slice(ahead, ahead + len(current))
        yield dataclasses.replace(join_chunks(parts, start), own=own)
        before = _sliced(current, slice(-halo, None))
        current = following
