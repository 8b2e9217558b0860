"""
Map-reduce over chunks of samples: in this process, in local worker processes, or on Dask.

``map_reduce(function, state, chunks)`` returns ``function(state, chunk_1) +
function(state, chunk_2) + ...``, added **in chunk order** whatever runs the chunks, so the
result does not depend on the number of workers beyond each chunk's round-off (the same
additions in the same order; a worker's BLAS may sum a product in another order than this
process's: 1e-16 relative). ``state`` (the model and what every chunk needs) is sent to each
worker once, the chunks are streamed: at most ``2 x workers`` chunks are in flight, so
memory stays bounded by the chunk size whatever the length of the data.

* ``workers=0`` (default): in this process, no pool.
* ``workers=N``: a :class:`concurrent.futures.ProcessPoolExecutor` of N processes on this
  machine, with one BLAS thread each, forked from a server process that imported the
  library and loaded its compiled kernels once (:func:`start_workers`; ``spawn`` where there
  is no forkserver). Each chunk is read where it is reduced when it can be (CSV ranges).
* ``scheduler='tcp://host:8786'`` (or a ``distributed.Client``): the same map-reduce on a Dask
  cluster (optional extra ``dask``: ``dask.distributed``); the chunks are read here and sent
  to the cluster, ``state`` is scattered to every worker once.
"""

from __future__ import annotations

import collections
from concurrent.futures import ProcessPoolExecutor
import contextlib
import multiprocessing
from multiprocessing import forkserver
import os
from typing import Any, Callable, Iterable

__all__ = ['map_reduce', 'MapReduceError', 'start_workers']

#: the state of a local worker process, set once by the pool initializer
_WORKER_STATE: list = []
#: one BLAS thread per worker process (N processes on N cores): with the default of one per
#: core in each, 1 h of Panda data took 222 s of CPU with 2 workers against 156 s with one
#: process, for the same wall time (OpenBLAS threads competing for the two cores)
ONE_BLAS_THREAD = {'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}


#: imported once by the forkserver, so that every worker forked from it starts warm
_WARM_MODULE = 'newton_euler_ros.identification._worker_warmup'


class MapReduceError(RuntimeError):
    """The parallel backend could not be used (e.g. ``dask.distributed`` missing)."""


def _set_worker_state(state) -> None:
    _WORKER_STATE[:] = [state]


def _call_with_worker_state(function, chunk):
    return function(_WORKER_STATE[0], chunk)


def _ordered_sum(submit: Callable, chunks: Iterable, in_flight: int, progress):
    """Sum of the futures' results in submission order, ``in_flight`` futures at a time."""
    pending: collections.deque = collections.deque()
    total = None
    done = 0

    def take():
        nonlocal total, done
        value = pending.popleft().result()
        total = value if total is None else total + value
        done += 1
        if progress is not None:
            progress(done, value)

    for chunk in chunks:
        if len(pending) >= in_flight:
            take()
        pending.append(submit(chunk))
    while pending:
        take()
    if total is None:
        raise ValueError('map_reduce: no chunks')
    return total


class _Immediate:
    """A computed value behind the future interface (the in-process path)."""

    def __init__(self, value):
        self._value = value

    def result(self):
        return self._value


@contextlib.contextmanager
def _dask_submit(function, state, scheduler):
    """``(submit, chunks in flight)`` on a Dask cluster: twice its thread count in flight."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise MapReduceError(
            "--scheduler needs the optional extra 'dask' (dask.distributed): "
            "pip install 'newton_euler_ros[dask]'"
        ) from exc
    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler) if own else scheduler
    except OSError as exc:
        raise MapReduceError(f'--scheduler {scheduler!r}: cannot connect: {exc}') from None
    try:
        shared = client.scatter(state, broadcast=True)
        threads = max(1, sum(client.nthreads().values()))
        yield lambda chunk: client.submit(function, shared, chunk, pure=False), 2 * threads
    finally:
        if own:
            client.close()


def map_reduce(
    function: Callable[[Any, Any], Any],
    state: Any,
    chunks: Iterable,
    *,
    workers: int = 0,
    scheduler=None,
    progress: Callable[[int, Any], None] | None = None,
):
    """
    ``Σ function(state, chunk)`` over ``chunks``, added in order (module docstring).

    ``function`` must be a module-level function (it is pickled to the workers), its results
    support ``+``. ``progress(chunks done, that chunk's result)`` is called after each chunk
    is added.
    """
    if workers < 0:
        raise ValueError(f'workers: must be >= 0, got {workers}')
    if scheduler is not None:
        with _dask_submit(function, state, scheduler) as (submit, in_flight):
            return _ordered_sum(submit, chunks, in_flight, progress)
    if workers == 0:
        return _ordered_sum(lambda c: _Immediate(function(state, c)), chunks, 1, progress)
    context = start_workers()
    with _environment(ONE_BLAS_THREAD), ProcessPoolExecutor(
        workers, mp_context=context, initializer=_set_worker_state, initargs=(state,)
    ) as pool:
        return _ordered_sum(
            lambda c: pool.submit(_call_with_worker_state, function, c),
            chunks,
            2 * workers,
            progress,
        )


def start_workers():
    """
    Start the process that local workers are forked from, if it is not running yet.

    A fresh process (so it reads :data:`ONE_BLAS_THREAD`) that imports the library and loads
    the reduction's compiled kernels once, while this process goes on: call it early (the
    command does, before it computes the base parameters). Forked from it, a worker starts
    its first chunk at once instead of 1.3 s later (0.85 s of it numba's cache), and a cold
    cache is compiled once, not by every worker. Returns the multiprocessing context to
    start workers with (``spawn`` where there is no forkserver).
    """
    if 'forkserver' not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context('spawn')  # fresh processes read the thread settings
    context = multiprocessing.get_context('forkserver')
    context.set_forkserver_preload([_WARM_MODULE])
    with _environment(ONE_BLAS_THREAD):
        forkserver.ensure_running()
    return context


@contextlib.contextmanager
def _environment(values: dict):
    """
    Update ``os.environ`` with ``values`` inside the block.

    ``os.environ`` updated by ``values`` inside the block (for the processes started in
    it; this process's libraries read theirs at import).
    """
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
