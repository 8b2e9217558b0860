"""
The node's dynamics path: plain at once, compiled as soon as the kernels are loaded.

:class:`BackendSwitch` runs before the model is built and puts the plain path in place:
nothing waits for the compiled kernels. On a thread of its own it then loads them from the
disk cache (:func:`newton_euler_ros._backend.cache_ready`) once the node is configured
(:meth:`BackendSwitch.release`); with a cold cache it first fills the cache in a child process
(``python -m newton_euler_ros.warm_cache control``, niceness 19, its own process group,
stopped by :meth:`BackendSwitch.stop`). Loading from a warm cache costs 0.65-0.7 s of CPU
(2.2 s wall on a loaded 2-core machine, measured): done before the node was ready it made a
warm start's first answer later than a cold start's (2.9 s against 1.7 s, ``make bench``).
The compiled kernels replace the plain path under the node's lock, between two messages; the
messages meanwhile are served on the plain path, with the same results
(``doc/performance.md``).
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time

from .processes import stop_process_group
from .. import _backend

__all__ = ['BackendSwitch', 'CHILD_MODULE', 'SCOPE']

#: the child's entry point, and what it compiles
CHILD_MODULE = 'newton_euler_ros.warm_cache'
SCOPE = 'control'
#: what the log says to expect of a cold compile (``warmup('control')``: 19 s on a quiet
#: 2-core machine, 100 s while the machine is busy, measured)
COLD_WAIT = '20-100 s'
#: the longest a warm load waits for :meth:`BackendSwitch.release` [s] (a node whose
#: configure failed never releases it; its plain path still switches)
RELEASE_TIMEOUT = 10.0


class BackendSwitch:
    """
    Serve the plain path now and switch to the compiled one when it is ready.

    ``lock``: the lock every use of the dynamics holds (the node's), taken for the switch
    only; ``info``, ``warning``: log functions; ``python``: the child's interpreter.
    """

    def __init__(self, lock, info, warning, python: str = sys.executable):
        self._lock, self._info, self._warning, self._python = lock, info, warning, python
        self._thread: threading.Thread | None = None
        self._child: subprocess.Popen | None = None
        self._stopping = threading.Event()
        self._released = threading.Event()
        self.load_seconds: float | None = None  # the in-process load of the compiled kernels

    def start(self) -> None:
        """
        Put the plain path in place and start the thread of the switch-over (once a process).

        Warm cache: the thread loads the control path's kernels after :meth:`release`. Cold:
        it compiles them in a child first (:meth:`_fill_cache`).
        """
        if self._thread is not None or _backend.backend_state() == 'compiled':
            return
        why = _backend.disabled()
        if why is not None:
            self._stay_plain(why)
            return
        warm = _backend.cache_ready(SCOPE)  # cheap: numba is imported only to load
        _backend.use_plain('until the compiled kernels are loaded', compiling=True)
        self._thread = threading.Thread(
            target=self._run, args=(warm,), name='dynamics_backend', daemon=True
        )
        self._thread.start()

    def release(self) -> None:
        """Say that the node is configured: a load from a warm cache may start now."""
        self._released.set()

    def stop(self) -> None:
        """Stop the child (and its group) and the thread; the path in use stays."""
        self._stopping.set()
        self._released.set()  # a thread waiting to load: stop waiting
        child = self._child
        if child is not None:
            stop_process_group(child, timeout=2.0, new_session=True)
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(5.0)

    def _run(self, warm: bool) -> None:
        why = None if warm else self._fill_cache()
        if why is not None:
            self._stay_plain(why)
            return
        # the load holds the GIL for most of its 0.7 s of CPU: not while the node starts
        self._released.wait(RELEASE_TIMEOUT)
        if self._stopping.is_set():
            self._stay_plain('stopped')
            return
        t0 = time.perf_counter()
        module, why = _backend.load_compiled(SCOPE)
        if module is None or self._stopping.is_set():
            self._stay_plain(why or 'stopped')
            return
        self.load_seconds = time.perf_counter() - t0
        with self._lock:  # between two messages
            _backend.use_compiled(module)
        self._info(
            f'dynamics: compiled path in use (loaded in {self.load_seconds:.2f} s): '
            f'{_backend.jit_status()}'
        )

    def _fill_cache(self) -> str | None:
        """
        Compile the control path into the disk cache in a child: None, or why not.

        The child finds out whether there is a compiled path and a cache folder: this process
        imports nothing of numba while it starts.
        """
        self._info(
            'dynamics: plain path until the compiled kernels are ready: compiling them into '
            f'the cache in a child process (about {COLD_WAIT}, once per install)'
        )
        self._child = subprocess.Popen(
            [self._python, '-m', CHILD_MODULE, SCOPE],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        _, err = self._child.communicate()
        if self._stopping.is_set():
            return 'stopped'
        if self._child.returncode != 0:
            text = err.decode(errors='replace').strip().splitlines()
            rc = self._child.returncode
            return text[-1][:200] if text else f'the compiling child failed (exit {rc})'
        return None

    def _stay_plain(self, why: str) -> None:
        _backend.use_plain(why)
        if why != 'stopped':
            self._warning(f'dynamics: the plain path stays: {why}')
