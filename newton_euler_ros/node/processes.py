"""
Stop a child process and everything it started: SIGTERM (or the signal asked for), then SIGKILL.

One implementation for ``make demo``, the benchmarks and the tests: a process started with
``start_new_session=True`` leads a process group of its own (group id = its PID), so what it
started goes down with it. A process that is not a group leader is signalled alone: its group
is the caller's.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

__all__ = ['stop_process_group']


def _own_group(pid: int) -> bool:
    try:
        return os.getpgid(pid) == pid
    except OSError:  # already gone
        return False


def _signal(proc: subprocess.Popen, sig: int, group: bool) -> None:
    try:
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
    except OSError:  # it (or its whole group) ended in the meantime
        pass


def stop_process_group(
    proc: subprocess.Popen,
    sig: int = signal.SIGTERM,
    timeout: float = 5.0,
    *,
    new_session: bool | None = None,
) -> tuple[int | None, float]:
    """
    Stop ``proc`` and its process group.

    Send ``sig`` (to the group when ``proc`` leads one), wait up to ``timeout`` seconds for
    ``proc`` to exit, then SIGKILL the group (or ``proc``). Whatever of the group is still
    alive once ``proc`` has exited is killed too. Returns ``(exit code, seconds until it
    exited)``; the exit code is None when it had to be killed, the seconds are 0.0 when it had
    already exited. ``new_session``: whether ``proc`` was started with
    ``start_new_session=True`` (None: find out, which only works while it runs).
    """
    group = _own_group(proc.pid) if new_session is None else new_session
    if proc.poll() is not None:
        rc, elapsed = proc.returncode, 0.0
    else:
        t0 = time.monotonic()
        _signal(proc, sig, group)
        try:
            rc = proc.wait(timeout)
        except subprocess.TimeoutExpired:
            _signal(proc, signal.SIGKILL, group)
            proc.wait(timeout)
            rc = None
        elapsed = time.monotonic() - t0
    if group:
        # the leader is reaped, its group id cannot be reused while a member lives: only
        # processes it started can still be in it
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except OSError:
            pass
    return rc, elapsed
