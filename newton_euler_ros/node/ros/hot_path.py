"""
The control path (``joint_states`` and the stale check) on an executor and thread of its own.

rclpy's SingleThreadedExecutor rebuilds its wait set in Python over every entity on each
wake-up. The node has about 25 waitables (parameter, lifecycle and effort services, timers,
five subscriptions): spun together, each JointState cost the node 810 us of CPU against 405 us
for a bare echo node, and its p99 latency was 4.1x the echo's (``make bench``). Here the
subscription that carries the control loop and the 50 Hz stale check sit on a hidden auxiliary
node, spun by a SingleThreadedExecutor of their own on a daemon thread, whoever spins the node
itself (``ros2 run``, a test's executor, a container). The EventsExecutor would be cheaper per
message but keeps one event per received message and needs seconds to minutes to recover
from a flood; a SingleThreadedExecutor takes only what the depth-limited queue holds.

The auxiliary node ``_<node name>_joint_states`` lives in the node's namespace and context; it
has no parameters, services or rosout, and ignores the global ``--ros-args`` (the topic name
is resolved, remappings included, by the node itself). Callbacks on both threads are
serialised by the core's lock, so no callback ever sees a half-applied change.
"""

from __future__ import annotations

import threading

from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

_SPIN_TIMEOUT = 0.1  # [s] bounds how long close() waits for the thread


#: the OS name of the joint_states thread (``top -H``, ``ps -L``; make bench reads its CPU)
THREAD_NAME = 'ne_joint_states'


def _name_os_thread(name: str) -> None:
    """Give the calling thread an OS name (Linux; elsewhere nothing happens)."""
    try:
        with open(f'/proc/self/task/{threading.get_native_id()}/comm', 'w') as comm:
            comm.write(name[:15])
    except OSError:
        pass


class HotPath:
    """An auxiliary node for the control-loop subscription and timer, spun on its own thread."""

    def __init__(self, node: Node):
        self.node = node
        self._aux = Node(
            f'_{node.get_name()}_joint_states',
            namespace=node.get_namespace(),
            context=node.context,
            use_global_arguments=False,
            enable_rosout=False,
            start_parameter_services=False,
            parameter_overrides=[Parameter('start_type_description_service', value=False)],
        )
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(self._aux)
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
                self._executor.spin_once(timeout_sec=_SPIN_TIMEOUT)
            except ExternalShutdownException:
                return
            except Exception:
                if context.ok() and not self._closing:
                    raise
                return

    def subscription(self, msg_type, topic: str, callback, qos):
        """Subscribe ``topic`` as the node would name it (namespace, ``~``, remappings)."""
        name = self.node.resolve_topic_name(topic)
        return self._aux.create_subscription(msg_type, name, callback, qos)

    def timer(self, period: float, callback):
        return self._aux.create_timer(period, callback)

    def destroy_subscription(self, sub) -> None:
        self._aux.destroy_subscription(sub)

    def destroy_timer(self, timer) -> None:
        self._aux.destroy_timer(timer)

    def close(self) -> None:
        """Stop the thread (within about 0.1 s) and destroy the auxiliary node."""
        self._closing = True
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=5 * _SPIN_TIMEOUT)
        self._executor.shutdown(timeout_sec=_SPIN_TIMEOUT)
        self._aux.destroy_node()


class SameNode:
    """The same interface on the node itself (a stand-in node, e.g. in tests without DDS)."""

    def __init__(self, node):
        self.node = node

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
