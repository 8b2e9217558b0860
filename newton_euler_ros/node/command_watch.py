"""
The zero command's own path, without ROS: :class:`CommandWatch` and :class:`Watchdog`.

A torque command and the zero command that ends it are serialised by a lock of their own,
held only while one is published (microseconds), never by work that can take long (a model
rebuild, an annotation, a payload estimate: those hold the node's main lock for up to
seconds). The :class:`Watchdog` thread checks for a stale state on its own clock, so a stall of
the control path, of any cause, still ends in the zero command ``state_timeout`` plus one
check period after the last state.
"""

from __future__ import annotations

import threading
from typing import Callable

from .stack import CommandGate

__all__ = ['CommandWatch', 'Watchdog']


class CommandWatch:
    """
    Torque commands and the zero command, one at a time, in a consistent order.

    A command goes out only while ``allowed()`` holds, checked under the same lock as the
    stale decision: no torque command is ever published after the zero command that
    ended its stretch unless a new state allowed it.
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.gate = CommandGate()

    def command(self, allowed: Callable[[], bool], send: Callable[[], None]) -> bool:
        """Publish a torque command by calling ``send`` if ``allowed()``; True if it went out."""
        with self.lock:
            if not allowed():
                return False
            send()
            self.gate.commanded()
            return True

    def check(self, expired: Callable[[], bool], mode: str, send_zero: Callable[[], None]) -> bool:
        """
        Publish the zero command (``send_zero``) if the commands went stale; True if it did.

        ``expired()`` is evaluated under the lock: a command published meanwhile is seen.
        Nothing to do (no command since the last zero) costs no lock.
        """
        if not self.gate.commanding:
            return False
        with self.lock:
            if not self.gate.expire(expired(), mode):
                return False
            send_zero()
            return True


class Watchdog:
    """A daemon thread that calls ``check`` every ``period`` seconds until :meth:`stop`."""

    def __init__(self, period: float, check: Callable[[], None], name: str = 'ne_stale_check'):
        self.period = period
        self._check = check
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            if self._check() is False:  # the owner is gone (shutdown)
                return

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout: float = 1.0) -> None:
        """End the thread (within one period) and wait for it, up to ``timeout`` [s]."""
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)
