"""
Identification from recordings of any length: chunks → normal equations, reduced by ``+``.

:func:`reduce_recordings` reads CSV files and bags (:mod:`.sources`) in chunks, extends
each chunk by the samples its filter needs (:func:`.sources.windows`; a CSV file is split
into byte ranges that the process reducing each one reads itself, :mod:`.csv_ranges`),
prepares it (derivatives when the data have none), splits it at the recording's validation
time and reduces both parts to
:class:`~newton_euler_ros.identification.normal.NormalEquations`; the chunks' reductions are
added in order (:func:`.mapreduce.map_reduce`: this process, local worker processes or a
Dask cluster). Memory: O(n·r²) for the sums plus a few chunks, whatever the length of the
data. The held-out part of a recording is its last ``validate`` fraction in time.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import sys
import time
from typing import Callable, Sequence

import numpy as np

from . import sources
from .base import BaseParameters
from .csv_ranges import csv_ranges
from .csv_ranges import CsvRange
from .mapreduce import map_reduce
from .normal import normal_equations
from .normal import NormalEquations
from .normal import predict
from .normal import Samples
from ..model import RobotModel

__all__ = [
    'Reduction',
    'Recording',
    'reduce_recordings',
    'held_out_prediction',
    'progress_printer',
]


@dataclass(frozen=True, eq=False)
class Reduction:
    """Normal equations of the fit part and of the held-out part of the data."""

    fit: NormalEquations
    held_out: NormalEquations

    def __add__(self, other: 'Reduction') -> 'Reduction':
        return Reduction(self.fit + other.fit, self.held_out + other.held_out)

    @property
    def count(self) -> int:
        return self.fit.count + self.held_out.count


@dataclass(frozen=True)
class Recording:
    """
    A data file with its sample times and its validation split.

    One data file: its path, sample times ``first``..``last`` and the validation time
    ``split`` (samples at or after it are held out).
    """

    path: str
    first: float
    last: float
    split: float


@dataclass(frozen=True, eq=False)
class _Setup:
    """What every chunk needs (sent to each worker once)."""

    model: RobotModel
    base: BaseParameters
    cutoff: float | None


def _samples(setup: _Setup, window: sources.SampleChunk) -> Samples:
    """
    Return the window's own samples, prepared if needed.

    The window's own samples: as they are when they carry qd and qdd and no cutoff is
    asked for, else prepared (:func:`.preparation.prepare`: filtered and differentiated).
    """
    if window.qd is not None and window.qdd is not None and setup.cutoff is None:
        return Samples(window.t, window.q, window.qd, window.qdd, window.effort)
    from .preparation import prepare

    prepared = prepare(
        window.t, window.q, window.effort, qd=window.qd, qdd=window.qdd, cutoff=setup.cutoff
    )
    if window.own is None:
        return prepared
    own = window.t[window.own]  # the chunk's samples (preparation keeps the times as they are)
    return prepared.select((prepared.t >= own[0]) & (prepared.t <= own[-1]))


#: context of a window on each side, in filter edges (:func:`.preparation.edge_samples`): the
#: qdd of a window differs from the whole recording's by 1.7e-4, 7.7e-7, 1.5e-8 (relative to
#: its peak) with 1, 2, 3 edges of context (Fourier motion, 10 Hz cutoff, 1 kHz)
HALO_EDGES = 3


def _halo(first: sources.SampleChunk, cutoff) -> int:
    """
    Return the halo a window needs.

    Samples of context a window needs on each side (0: the data are used as they are).
    """
    if first.qd is not None and first.qdd is not None and cutoff is None:
        return 0
    from .preparation import DEFAULT_CUTOFF
    from .preparation import edge_samples

    if len(first) < 2:
        raise ValueError('a recording without qd/qdd needs more than one sample')
    rate = 1.0 / float(np.median(np.diff(first.t)))
    return HALO_EDGES * edge_samples(rate, DEFAULT_CUTOFF if cutoff is None else cutoff)


def _read(window) -> sources.SampleChunk:
    """Return the window itself, or the window of a CSV range read now (in the worker)."""
    return window.read() if isinstance(window, CsvRange) else window


def _reduce_window(setup: _Setup, task) -> Reduction:
    window, split = task
    samples = _samples(setup, _read(window))
    held = samples.t >= split
    model, base = setup.model, setup.base

    def part(mask) -> NormalEquations:
        if not mask.any():
            return NormalEquations.zero(base, model.dof)
        return normal_equations(model, samples.select(mask), base)

    return Reduction(part(~held), part(held))


def recording(path, joint_names, *, validate: float, topic: str) -> Recording:
    """Return the :class:`Recording` of ``path`` with its last ``validate`` fraction held out."""
    if not 0.0 <= validate < 1.0:
        raise ValueError(f'validate: expected a fraction in [0, 1), got {validate}')
    first, last = sources.time_span(path, joint_names, topic=topic)
    split = last - validate * (last - first) if validate > 0.0 else math.inf
    return Recording(str(path), first, last, split)


def _tasks(
    recordings: Sequence[Recording], joint_names, *, topic, chunk_size, cutoff, stats, progress
):
    """
    ``(window or CSV range, split time)`` of every chunk of every recording, in order.

    A CSV file is read here only to find its ranges (:mod:`.csv_ranges`): whoever reduces a
    range reads it.
    """
    spans = [max(r.last - r.first, 0.0) for r in recordings]
    before, samples_before = 0.0, 0
    for rec, span in zip(recordings, spans):
        for window in _windows(rec, joint_names, topic, chunk_size, cutoff, stats):
            yield window, rec.split
            if progress is not None:
                read = before + min(span, _read_span(window, rec, span))
                samples = samples_before + window.start + len(window)
                progress(read / sum(spans) if sum(spans) > 0.0 else 1.0, samples)
        before += span
        samples_before += window.start + len(window)


def _windows(rec: Recording, joint_names, topic, chunk_size, cutoff, stats):
    """Return the windows of a bag, the ranges of a CSV file (the first chunk gives the halo)."""
    chunks = sources.data_chunks(
        rec.path, joint_names, topic=topic, chunk_size=chunk_size, stats=stats.get(rec.path)
    )
    first = next(chunks)
    halo = _halo(first, cutoff)
    if sources.is_bag(rec.path):
        return sources.windows(_chained(first, chunks), halo)
    chunks.close()
    return csv_ranges(rec.path, joint_names, chunk_size=chunk_size, halo=halo)


def _read_span(window, rec: Recording, span: float) -> float:
    """Seconds of the recording read up to the end of ``window`` (for a range: by bytes)."""
    if isinstance(window, CsvRange):
        return window.fraction * span
    return float(window.t[-1]) - rec.first


def _chained(first, rest):
    yield first
    yield from rest


def reduce_recordings(
    model: RobotModel,
    base: BaseParameters,
    paths: Sequence,
    *,
    validate: float = 0.0,
    topic: str = sources.DEFAULT_TOPIC,
    cutoff: float | None = None,
    chunk_size: int = sources.DEFAULT_CHUNK,
    workers: int = 0,
    scheduler=None,
    progress: Callable[[float, int], None] | None = None,
) -> tuple[Reduction, list[Recording], dict]:
    """
    Reduce every recording in ``paths`` (module docstring).

    ``workers``: worker processes (0: this process), see :func:`.mapreduce.map_reduce`.
    Returns ``(reduction, recordings, bag statistics by path)``. ``cutoff``: low-pass cutoff
    [Hz] of the preparation for data without derivatives. ``progress(fraction of the data
    read, samples read)`` after each chunk is read.
    """
    recordings = [recording(p, model.joint_names, validate=validate, topic=topic) for p in paths]
    stats = {r.path: sources.BagStats() for r in recordings if sources.is_bag(r.path)}
    tasks = _tasks(
        recordings,
        model.joint_names,
        topic=topic,
        chunk_size=chunk_size,
        cutoff=cutoff,
        stats=stats,
        progress=progress,
    )
    setup = _Setup(model, base, cutoff)
    total = map_reduce(_reduce_window, setup, tasks, workers=workers, scheduler=scheduler)
    return total, recordings, stats


def progress_printer(label: str, stream=None, every: float = 2.0):
    """
    Return a progress callback that prints to ``stream``.

    A ``progress(fraction, samples)`` printing ``label: 34 % (1.2 M samples), 12 s`` on
    ``stream`` (stderr) at most every ``every`` seconds, and at 100 %.
    """
    stream = stream if stream is not None else sys.stderr
    start = time.monotonic()
    last = [-math.inf]

    def report(fraction: float, samples: int) -> None:
        now = time.monotonic()
        if now - last[0] < every and fraction < 1.0:
            return
        last[0] = now
        print(
            f'{label}: {100.0 * fraction:.0f} % ({samples / 1e6:.2f} M samples), '
            f'{now - start:.0f} s',
            file=stream,
            flush=True,
        )

    return report


def held_out_prediction(
    model: RobotModel,
    base: BaseParameters,
    beta,
    recordings: Sequence[Recording],
    held_out_count: int,
    *,
    topic: str = sources.DEFAULT_TOPIC,
    cutoff: float | None = None,
    chunk_size: int = sources.DEFAULT_CHUNK,
    max_points: int = 20000,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the measured and the predicted effort at held-out samples.

    ``(t, measured, predicted)`` effort at every k-th held-out sample of ``recordings``,
    ``k`` such that at most ``max_points`` of the ``held_out_count`` remain (for plots).

    ``predicted``: :func:`.normal.predict` (``Y_b β`` + known torques, the identified model's
    effort). Reads the recordings again, in this process.
    """
    beta = np.asarray(beta, dtype=float)
    step = max(1, math.ceil(held_out_count / max_points))
    setup = _Setup(model, base, cutoff)
    tasks = _tasks(
        recordings,
        model.joint_names,
        topic=topic,
        chunk_size=chunk_size,
        cutoff=cutoff,
        stats={},
        progress=None,
    )
    parts, seen = [], 0
    for task, split in tasks:
        window = _read(task)
        if window.t[-1] < split:
            continue
        samples = _samples(setup, window)
        held = np.flatnonzero(samples.t >= split)
        picked = held[(seen + np.arange(held.size)) % step == 0]
        seen += held.size
        if picked.size:
            kept = samples.select(picked)
            parts.append((kept.t, kept.effort, predict(model, base, beta, kept)))
    if not parts:
        raise ValueError('no held-out samples (validate: a fraction > 0 of the data)')
    t, measured, predicted = (np.concatenate([p[k] for p in parts]) for k in range(3))
    return t, measured, predicted
