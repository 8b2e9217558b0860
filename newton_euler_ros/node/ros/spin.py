"""Spinning a node until SIGINT/SIGTERM, and the process entry point :func:`run`."""

from __future__ import annotations

import gc
import os
import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor

from .core import NODE_NAME
from ...model import ModelError


def _make_executor():
    """
    Make the executor.

    rclpy's SingleThreadedExecutor; the EventsExecutor with ``NEWTON_EULER_EXECUTOR=events``.

    The EventsExecutor costs about half the CPU per message, but it queues one event per
    message the middleware receives, and a queued event of a best-effort subscription whose
    depth-5 history was overwritten meanwhile still costs a (now empty) take: after a 10 s flood
    from two processes (300,000 messages, 14,000 of them taken) the node stayed at 100 % CPU
    for 10 s more, timers starved (no /diagnostics); the backlog grows with the flood. The
    SingleThreadedExecutor only takes what the history holds and is idle at once
    (``benchmarks/node_latency.py`` reports what each costs in latency).
    """
    if os.environ.get('NEWTON_EULER_EXECUTOR', 'single') == 'events':
        try:
            from rclpy.experimental.events_executor import EventsExecutor

            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def spin_until_shutdown(node) -> None:
    """
    Spin until SIGINT/SIGTERM (rclpy's handlers shut the context down); no traceback.

    ``spin_once`` with a timeout in a loop: ``EventsExecutor.spin()`` without one does not
    return on shutdown in these rclpy wheels. Shutdown wakes the executor, the timeout bounds it.
    """
    executor = _make_executor()
    executor.add_node(node)
    context = node.context
    core = getattr(node, 'core', None)
    _SPINNING[0] = True
    _CORE[0] = core
    try:
        while context.ok():
            executor.spin_once(timeout_sec=0.2)
            if core is not None and core.callback_error is not None:
                raise core.callback_error
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # a signal shut the context down while a callback was running (e.g. mid-publish under
        # a flood: "publisher's context is invalid"): that is a shutdown, not a crash
        if context.ok():
            raise
    finally:
        _SPINNING[0] = False
        _CORE[0] = None
        executor.shutdown(timeout_sec=0.2)


_SPINNING = [False]
_CORE = [None]  # the core of the node being spun (its ``busy`` flag)
_SIGNALLED = [False]


def _on_signal(signum, frame):
    """
    Handle SIGINT and SIGTERM.

    Python's SIGINT/SIGTERM handler under rclpy's (which chains to it and shuts the
    context down): KeyboardInterrupt as usual, except while spinning, where the shutdown ends
    the spin loop. (Raised inside the EventsExecutor, a KeyboardInterrupt would only be logged
    as a callback error.) While one of the node's callbacks runs (parsing a huge URDF takes
    seconds), KeyboardInterrupt aborts it: the node ends within 1 s whatever it is doing.
    """
    _SIGNALLED[0] = True
    core = _CORE[0]
    if core is not None:
        core.stopping = True
    if not _SPINNING[0] or (core is not None and core.busy):
        raise KeyboardInterrupt


def run(factory, args=None) -> int:
    """``rclpy.init`` -> node -> spin -> clean shutdown; exit code 0, 1 for a bad configuration."""
    try:
        # before rclpy.init, whose handlers chain to these
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _on_signal)
        if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            signal.signal(signal.SIGTERM, _on_signal)
        try:
            rclpy.init(args=args)
        except Exception as exc:  # e.g. malformed --ros-args
            print(f'[{NODE_NAME}] cannot start: {exc}', file=sys.stderr, flush=True)
            return 2
        node = None
        rc = 0
        try:
            node = factory()
            # the ~135,000 objects alive now (rclpy, numpy, numba, the model) never become
            # garbage: a full collection over them paused the node for 33 ms
            gc.collect()
            gc.freeze()
            spin_until_shutdown(node)
        except ModelError as exc:
            reason = exc.reason if exc.key == 'configuration' else str(exc)
            print(f'[{NODE_NAME}] invalid configuration: {reason}', file=sys.stderr, flush=True)
            rc = 1
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        if _SIGNALLED[0]:
            node = None
            _exit_now(rc)
        return rc
    except KeyboardInterrupt:  # signal during startup, before rclpy's handlers exist
        return 0


def _exit_now(rc: int) -> None:
    """
    End the process after a signal without the interpreter's teardown.

    Node and context are destroyed already, and tearing down numba/llvmlite and rclpy takes
    0.6 + 0.25 s on the shared test machine (a URDF node then needed 1.1-1.4 s to end on
    SIGTERM). The context is destroyed first: that deletes the DDS participant and its
    shared-memory segments.
    """
    gc.unfreeze()  # frozen at start (run): cycles among them are garbage only now
    gc.collect()  # the node's entities, so that nothing keeps the context in use
    rclpy.get_default_context().destroy()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
