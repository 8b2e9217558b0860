"""
A CSV recording as byte ranges of whole rows, each read by the process that reduces it.

``identify --workers N`` read and parsed the whole CSV in the main process (``np.loadtxt``:
3.8 s of the 3.8 + 3.8 s that 360,000 Panda samples take to parse and reduce), so a second
worker had little left to do. Here the main process only finds where every
``chunk_size``-th data row starts (a newline scan: 0.16 s for the same 212 MB) and each
worker reads, parses and reduces its own range.

A range holds the rows of the chunk :func:`.sources.csv_chunks` makes (the same lines, parsed
by the same ``np.loadtxt``), and its window (:meth:`CsvRange.read`) adds what
:func:`.sources.windows` adds: the last ``halo`` rows of the range before it and the first
``halo`` rows of the one after. So the result does not depend on the number of workers, and a
bag of the same samples still gives the same sums.
"""

from __future__ import annotations

import collections
import dataclasses
from dataclasses import dataclass
import io
import itertools
from typing import Iterator

import numpy as np

from .bag_errors import SourceError
from .csv_source import check_time_increases
from .csv_source import columns_of
from .csv_source import csv_columns
from .csv_source import data_lines
from .csv_source import parse_rows
from .samples import join_chunks
from .samples import SampleChunk

__all__ = ['CsvRange', 'csv_ranges']

#: bytes per read of the newline scan (4 MiB: 0.16 s for 212 MB, larger reads gain nothing)
_SCAN_BLOCK = 1 << 22
_NEWLINE = ord('\n')
#: first bytes of a line that may be blank or a comment (checked one by one; data rows start
#: with a digit, a sign or a point)
_MAYBE_NOT_DATA = np.frombuffer(b' \t\r\n\f\v#', np.uint8)
_KINDS = ('q', 'qd', 'qdd', 'effort')


@dataclass(frozen=True)
class CsvRange:
    """
    Rows ``start``..``start + count`` of a CSV file: bytes ``begin``..``end``.

    ``line``: line number of the first row. ``before``: byte offset of the range before it
    (``None``: the first range); ``after``/``after_line``: end and first line of the range
    after it (``None``: the last). ``halo``: rows of context taken from each neighbour.
    ``fraction``: share of the file's bytes up to ``end`` (progress).
    """

    path: str
    columns: dict
    width: int
    dof: int
    begin: int
    end: int
    line: int
    start: int
    count: int
    halo: int
    before: int | None
    after: int | None
    after_line: int | None
    fraction: float

    def __len__(self) -> int:
        return self.count

    def read(self) -> SampleChunk:
        """Return the range's window: its rows and ``halo`` rows of each neighbour."""
        with open(self.path, 'rb') as fh:
            own, numbers = _rows(fh, self.begin, self.end, self.line, self)
            if len(own) != self.count:
                raise SourceError(f'{self.path}: changed while it was read')
            last = _tail(fh, self.before, self.begin, max(self.halo, 1), self)
            _check_time(self, own, numbers, last)
            parts = [last[len(last) - self.halo:]] if self.halo and len(last) else []
            ahead = len(parts[0]) if parts else 0
            parts.append(own)
            if self.halo and self.after is not None:
                parts.append(_head(fh, self.end, self.after, self.halo, self))
        chunks = [self._chunk(p) for p in parts]
        window = dataclasses.replace(join_chunks(chunks, 0), start=self.start - ahead)
        if not self.halo:
            return window
        return dataclasses.replace(window, own=slice(ahead, ahead + self.count))

    def _chunk(self, arr: np.ndarray) -> SampleChunk:
        t = arr[:, self.columns[('t', None)]]
        kinds = (columns_of(arr, self.columns, k, self.dof) for k in _KINDS)
        return SampleChunk(t.copy(), *kinds)


def _rows(fh, begin: int, end: int, line: int, r: CsvRange) -> tuple[np.ndarray, list]:
    """Return the parsed data rows of bytes ``begin``..``end`` and their line numbers."""
    fh.seek(begin)
    return _text_rows(fh.read(end - begin).decode(), r, line)


def _guess(r: CsvRange, rows: int) -> int:
    """Bytes that hold ``rows`` rows of ``r`` with room to spare."""
    return 2 * rows * -(-(r.end - r.begin) // max(r.count, 1)) + 4096


def _tail(fh, low: int | None, high: int, rows: int, r: CsvRange) -> np.ndarray:
    """
    Return the last ``rows`` data rows of bytes ``low``..``high``.

    Read backwards from ``high``, twice as far each time too few rows came out. Their line
    numbers are unknown here: an error in them is the earlier range's own, raised first
    (results are taken in order).
    """
    if low is None:
        return np.empty((0, r.width))
    size = _guess(r, rows)
    while True:
        at = max(low, high - size)
        fh.seek(at)
        text = fh.read(high - at).decode(errors='replace')
        if at > low:
            text = text[text.find('\n') + 1:] if '\n' in text else ''  # a partial line
        arr, _ = _text_rows(text, r)
        if len(arr) >= rows or at == low:
            return arr[max(len(arr) - rows, 0):]
        size *= 2


def _head(fh, low: int, high: int, rows: int, r: CsvRange) -> np.ndarray:
    """Return the first ``rows`` data rows of bytes ``low``..``high`` (line numbers kept)."""
    size = _guess(r, rows)
    while True:
        at = min(high, low + size)
        fh.seek(low)
        text = fh.read(at - low).decode(errors='replace')
        if at < high:
            text = text[:text.rfind('\n') + 1]  # a partial line
        arr, _ = _text_rows(text, r, r.after_line)
        if len(arr) >= rows or at == high:
            return arr[:rows]
        size *= 2


def _text_rows(text: str, r: CsvRange, line: int = 1) -> tuple[np.ndarray, list]:
    lines = list(data_lines(io.StringIO(text, newline=''), first=line))
    if not lines:
        return np.empty((0, r.width)), []
    return parse_rows(lines, r.width, r.path), [number for number, _ in lines]


def _check_time(r: CsvRange, own: np.ndarray, numbers: list, last: np.ndarray) -> None:
    """Time must increase strictly, from the previous range's last row on."""
    column = r.columns[('t', None)]
    previous = last[-1, column] if len(last) else -np.inf
    check_time_increases(own[:, column], previous, numbers.__getitem__, r.path)


# ---------------------------------------------------------------------------- the scan
def _header(fh, where: str) -> tuple[list, int, int]:
    """Return the header's fields, the byte offset after it and its line number."""
    number = 0
    for raw in iter(fh.readline, b''):
        number += 1
        text = raw.decode()
        if text.strip() and not text.lstrip().startswith('#'):
            return [h.strip() for h in text.split(',')], fh.tell(), number
    raise SourceError(f'{where}: empty file (expected a header row)')


def _is_data(line: bytes) -> bool:
    return bool(line.strip()) and not line.lstrip().startswith(b'#')


def _data_rows(buf: bytes, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Return which of the lines ``buf[starts[k]:ends[k]]`` are data rows."""
    first = np.frombuffer(buf, np.uint8)[starts]  # a line's first byte (its newline if empty)
    keep = ~np.isin(first, _MAYBE_NOT_DATA)
    for k in np.flatnonzero(~keep):
        keep[k] = _is_data(buf[starts[k]:ends[k]])
    return keep


def _row_starts(fh, offset: int, line: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """``(byte offsets, line numbers)`` of the data rows from ``offset`` on, block by block."""
    fh.seek(offset)
    carry = b''
    while True:
        block = fh.read(_SCAN_BLOCK)
        if not block:
            break
        buf = carry + block
        ends = np.flatnonzero(np.frombuffer(buf, np.uint8) == _NEWLINE)
        if not ends.size:
            carry = buf
            continue
        starts = np.concatenate([[0], ends[:-1] + 1])
        keep = _data_rows(buf, starts, ends)
        yield offset + starts[keep], line + np.flatnonzero(keep)
        used = int(ends[-1]) + 1
        offset, line, carry = offset + used, line + ends.size, buf[used:]
    if _is_data(carry):  # the last row without a newline
        yield np.array([offset]), np.array([line])


def _marks(fh, offset: int, line: int, chunk_size: int) -> Iterator[tuple]:
    """
    ``(offset, line, index)`` of every ``chunk_size``-th data row, as the scan finds them.

    Then ``(file size, None, row count)``: the end.
    """
    index = 0
    for offsets, lines in _row_starts(fh, offset, line):
        for k in range((-index) % chunk_size, offsets.size, chunk_size):
            yield int(offsets[k]), int(lines[k]), index + k
        index += offsets.size
    yield fh.seek(0, 2), None, index


def _merged(marks: Iterator[tuple], halo: int) -> Iterator[tuple]:
    """Return the marks with a last chunk shorter than ``halo`` joined to the one before."""
    held, first = next(marks), True
    for mark in marks:
        if mark[1] is None and not first and mark[2] - held[2] < halo:
            yield mark
            return
        yield held
        held, first = mark, False
    yield held


def csv_ranges(path, joint_names, *, chunk_size: int, halo: int) -> Iterator[CsvRange]:
    """
    Yield the ranges of ``chunk_size`` rows of a CSV file (module docstring).

    As :func:`.sources.windows` makes them: a last range shorter than ``halo`` joins the one
    before, and a ``chunk_size`` below ``halo`` is a :class:`ValueError`. Lazily: the first
    ranges are reduced while the scan goes on.
    """
    where, joints, chunk_size = str(path), tuple(joint_names), max(1, int(chunk_size))
    try:
        fh = open(path, 'rb')
    except OSError as exc:
        raise SourceError(f'{where}: cannot read: {exc.strerror or exc}') from None
    with fh:
        header, offset, number = _header(fh, where)
        columns = csv_columns(header, joints, where)
        size = fh.seek(0, 2)
        marks = _merged(_marks(fh, offset, number + 1, chunk_size), halo)
        ahead = collections.deque(itertools.islice(marks, 3))
        if ahead[0][1] is None:
            raise SourceError(f'{where}: no data rows after the header')
        if halo > 0 and ahead[1][1] is not None and chunk_size < halo:
            raise ValueError(
                f'windows: a chunk of {chunk_size} samples; every chunk but the last needs at '
                f'least the halo ({halo} samples)'
            )
        before = None
        while ahead[0][1] is not None:
            (begin, line, start), (end, after_line, stop) = ahead[0], ahead[1]
            yield CsvRange(
                where,
                columns,
                len(header),
                len(joints),
                begin,
                end,
                line,
                start,
                stop - start,
                halo,
                before,
                None if after_line is None else ahead[2][0],
                after_line,
                (end - offset) / max(size - offset, 1),
            )
            before = begin
            ahead.popleft()
            ahead.extend(itertools.islice(marks, 1))
