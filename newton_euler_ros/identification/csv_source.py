"""
Identification samples from a CSV file, in chunks (the format is in :mod:`.sources`).

Every problem of a file is a :class:`~.bag_errors.SourceError` naming the file, the line and
the field; a file is read in chunks of lines, never whole.
"""

from __future__ import annotations

import itertools
from typing import Iterator

import numpy as np

from .bag_errors import SourceError
from .samples import DEFAULT_CHUNK
from .samples import SampleChunk

_KINDS = ('q', 'qd', 'qdd', 'effort')
_TIME_COLUMNS = ('t', 'time')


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


def csv_time_span(path, joint_names) -> tuple[float, float]:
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
