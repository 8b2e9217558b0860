"""Spinning a node until SIGINT/SIGTERM, and the process entry point :func:`run`."""

from __future__ import annotations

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
    Return rclpy's EventsExecutor, or the SingleThreadedExecutor.

    The EventsExecutor costs about half the CPU per message of the SingleThreadedExecutor,
    whose per-wake-up wait-set rebuild grows with the node's entity count; the
    SingleThreadedExecutor is used where it is missing or ``NEWTON_EULER_EXECUTOR=single``.
    """
    if os.environ.get('NEWTON_EULER_EXECUTOR', 'events') != 'single':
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
        executor.shutdown(timeout_sec=0.2)


_SPINNING = [False]


def _on_sigint(signum, frame):
    """
    Python's SIGINT handler under rclpy's (which chains to it and shuts the context down).

    KeyboardInterrupt as usual, except while spinning, where the shutdown ends the spin loop.
    (Raised inside the EventsExecutor, a KeyboardInterrupt would only be logged as a callback
    error.)
    """
    if not _SPINNING[0]:
        raise KeyboardInterrupt


def run(factory, args=None) -> int:
    """``rclpy.init`` -> node -> spin -> clean shutdown; exit code 0, 1 for a bad configuration."""
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(
                signal.SIGINT, _on_sigint
            )  # before rclpy.init, whose handler chains to it
        try:
            rclpy.init(args=args)
        except Exception as exc:  # e.g. malformed --ros-args
            print(f'[{NODE_NAME}] cannot start: {exc}', file=sys.stderr, flush=True)
            return 2
        node = None
        rc = 0
        try:
            node = factory()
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
        return rc
    except KeyboardInterrupt:  # signal during startup, before rclpy's handlers exist
        return 0
