"""
Identification samples in chunks: :class:`SampleChunk`, and windows of chunks with a halo.

Every source (:mod:`newton_euler_ros.identification.sources`) yields chunks of at most
``chunk_size`` samples in time order; :func:`windows` extends each by samples of its
neighbours, so a filter run window by window gives what it gives on the whole recording.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Iterator, Sequence

import numpy as np

#: samples per chunk: 5000 7-joint samples make a 5000 x 7 x 13*7 regressor (25 MB), small
#: enough for two workers and big enough that per-chunk overhead stays under 1 %
DEFAULT_CHUNK = 5000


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
