"""
The control path (``joint_states``) on a thread of its own.

rclpy's SingleThreadedExecutor rebuilds its wait set in Python over every entity on each
wake-up. The node has about 25 waitables (parameter, lifecycle and effort services, timers,
five subscriptions): spun together, each JointState cost the node 810 us of CPU against 405 us
for a bare echo node, and its p99 latency was 4.1x the echo's (``make bench``). Here the
subscription that carries the control loop sits on an auxiliary node whose entities a daemon
thread waits on itself (:class:`HotPath`; the stale check has a thread of its own,
:mod:`newton_euler_ros.node.command_watch`), whoever spins the node (``ros2 run``, a
test's executor, a container). Even an executor of its own cost that thread about 580 us per
message, 60 of them the callback. The EventsExecutor would be cheaper
per message but keeps one event per received message and needs seconds to minutes to recover
from a flood; a wait set takes only what the depth-limited queue holds.

The auxiliary node ``<node name>_joint_states_subscriber`` (:data:`AUX_SUFFIX`; ``ros2 node
info`` on it shows the subscription) lives in the node's namespace and context; it
has no parameters, services or rosout, and ignores the global ``--ros-args`` (the topic name
is resolved, remappings included, by the node itself). Callbacks on both threads are
serialised by the core's lock, so no callback ever sees a half-applied change.
"""
from __future__ import annotations

from contextlib import ExitStack
import threading
import time

from rclpy.exceptions import InvalidHandle
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

_SPIN_TIMEOUT = 0.1  # [s] bounds how long close() waits for the thread

#: the OS name of the joint_states thread (``top -H``, ``ps -L``; make bench reads its CPU)
THREAD_NAME = 'ne_joint_states'
#: the auxiliary node is named after the node: ``<node name>_joint_states_subscriber``
AUX_SUFFIX = '_joint_states_subscriber'


def _name_os_thread(name: str) -> None:
    """Give the calling thread an OS name (Linux; elsewhere nothing happens)."""
    try:
        with open(f'/proc/self/task/{threading.get_native_id()}/comm', 'w') as comm:
            comm.write(name[:15])
    except OSError:
        pass


class Deadline:
    """
    A periodic callback of the control-path thread, with ``reset()`` as an rclpy timer has.

    Kept by the thread's own wait (its timeout), not by an rcl timer: monotonic time.
    """

    def __init__(self, period: float, callback):
        self.period = period
        self.callback = callback
        self.due = time.monotonic() + period
        self.cancelled = False

    def reset(self) -> None:
        """Start the period again from now."""
        self.due = time.monotonic() + self.period


class HotPath:
    """
    An auxiliary node for the control-loop subscription and timer, waited on by its own thread.

    The thread does what a SingleThreadedExecutor does for these few entities, without its
    per-wake-up machinery (tasks, generators, the wait set rebuilt in Python over every
    entity): it waits on the subscriptions, their QoS events and a wake-up guard condition,
    takes what is ready and calls the callbacks, and runs the :class:`Deadline` callbacks
    that are due. Measured (make bench): the joint_states thread used about 580 us of CPU
    per message with the executor, of which about 60 us are the node's callback.
    """

    def __init__(self, node: Node):
        self.node = node
        self._aux = Node(
            node.get_name() + AUX_SUFFIX,
            namespace=node.get_namespace(),
            context=node.context,
            use_global_arguments=False,
            enable_rosout=False,
            start_parameter_services=False,
            parameter_overrides=[Parameter('start_type_description_service', value=False)],
        )
        #: where the joint_states subscription lives (``/diagnostics`` says it)
        self.subscriber_node = self._aux.get_fully_qualified_name()
        self._wake = self._aux.create_guard_condition(lambda: None)
        self._subscriptions: list = []
        self._deadlines: list[Deadline] = []
        self._closing = False
        self._thread = threading.Thread(
            target=self._spin, name=f'{node.get_name()}_joint_states', daemon=True
        )
        self._thread.start()

    def _spin(self) -> None:
        _name_os_thread(THREAD_NAME)
        context = self.node.context
        while not self._closing and context.ok():
            try:
                self._wait_once(context)
            except Exception:
                if context.ok() and not self._closing:
                    raise
                return

    def _wait_once(self, context) -> None:
        """Wait for the entities (at most until the next deadline); serve what is ready."""
        subs, deadlines = list(self._subscriptions), list(self._deadlines)
        events = [e for s in subs for e in s.event_handlers]
        now = time.monotonic()
        timeout = min([_SPIN_TIMEOUT] + [d.due - now for d in deadlines])
        if timeout > 0.0:
            try:
                self._serve(context, subs, events, timeout)
            except InvalidHandle:  # destroyed since the copy above: the next wait has the rest
                return
        now = time.monotonic()
        for d in deadlines:
            if now >= d.due and not d.cancelled:
                d.due = now + d.period
                d.callback()

    def _serve(self, context, subs: list, events: list, timeout: float) -> None:
        """Wait up to ``timeout`` [s]; take the ready messages and call their callbacks."""
        with ExitStack() as in_use:  # no handle is destroyed while it is waited on
            for entity in [s.handle for s in subs] + events + [self._wake.handle]:
                in_use.enter_context(entity)
            for sub in self._wait(context, subs, events, timeout):
                if sub not in self._subscriptions:  # destroyed while it was waited on
                    continue
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is not None:
                    sub.callback(taken[0])

    def _wait(self, context, subs: list, events: list, timeout: float) -> list:
        """One rcl wait; returns the ready subscriptions (QoS events are handled here)."""
        wait_set = _rclpy.WaitSet(len(subs), 1, 0, 0, 0, len(events), context.handle)
        for sub in subs:
            wait_set.add_subscription(sub.handle)
        wait_set.add_guard_condition(self._wake.handle)
        for event in events:
            event.add_to_wait_set(wait_set)
        wait_set.wait(int(timeout * 1e9))
        for event in events:
            if event.is_ready(wait_set):
                data = event.take_data()
                if data:
                    event.callback(data)
        ready = wait_set.get_ready_entities('subscription')
        return [s for s in subs if s.handle.pointer in ready]

    def subscription(self, msg_type, topic: str, callback, qos):
        """Subscribe ``topic`` as the node would name it (namespace, ``~``, remappings)."""
        name = self.node.resolve_topic_name(topic)
        sub = self._aux.create_subscription(msg_type, name, callback, qos)
        self._subscriptions = self._subscriptions + [sub]
        self._wake.trigger()
        return sub

    def timer(self, period: float, callback) -> Deadline:
        deadline = Deadline(period, callback)
        self._deadlines = self._deadlines + [deadline]
        self._wake.trigger()
        return deadline

    def destroy_subscription(self, sub) -> None:
        self._subscriptions = [s for s in self._subscriptions if s is not sub]
        self._wake.trigger()
        self._aux.destroy_subscription(sub)  # deferred by rclpy while the thread waits on it

    def destroy_timer(self, timer) -> None:
        timer.cancelled = True  # also in a wait that began before this call
        self._deadlines = [d for d in self._deadlines if d is not timer]

    def close(self) -> None:
        """Stop the thread (within about 0.1 s) and destroy the auxiliary node."""
        self._closing = True
        self._wake.trigger()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=5 * _SPIN_TIMEOUT)
        self._aux.destroy_node()


class SameNode:
    """The same interface on the node itself (a stand-in node, e.g. in tests without DDS)."""

    def __init__(self, node):
        self.node = node
        self.subscriber_node = ''

    def subscription(self, msg_type, topic: str, callback, qos):
        return self.node.create_subscription(msg_type, topic, callback, qos)

    def timer(self, period: float, callback):
        return self.node.create_timer(period, callback)

    def destroy_subscription(self, sub) -> None:
        self.node.destroy_subscription(sub)

    def destroy_timer(self, timer) -> None:
        self.node.destroy_timer(timer)

    def close(self) -> None:
        pass
