#!/usr/bin/env python3
"""
A bare rclpy echo node, the baseline of the node-latency benchmark.

Subscribes ``joint_states`` with the same QoS as the inverse-dynamics node (``sensor_data``)
and publishes ``~/feedforward`` (sensor_msgs/JointState, header stamp copied, ``effort`` =
the positions) from the callback, spun by the same ``SingleThreadedExecutor``. No dynamics:
whatever the inverse-dynamics node adds on top of this is its own cost.

Variants for the "what costs CPU in rclpy" table (not the baseline): ``--extra N`` adds N idle
publishers, N idle subscriptions and a 1 Hz timer (the inverse-dynamics node has about 5 of
each); ``--no-event-handlers`` creates every publisher/subscription with
``use_default_callbacks=False`` (no QoS-event waitable per entity); ``--events`` spins rclpy's
EventsExecutor (``spin_once`` with a timeout, in a loop).
"""

import argparse

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


class Echo(Node):

    def __init__(self, extra: int = 0, event_handlers: bool = True):
        super().__init__('echo')
        pkw, skw = {}, {}
        if not event_handlers:
            from rclpy.event_handler import PublisherEventCallbacks
            from rclpy.event_handler import SubscriptionEventCallbacks

            pkw = {'event_callbacks': PublisherEventCallbacks(use_default_callbacks=False)}
            skw = {'event_callbacks': SubscriptionEventCallbacks(use_default_callbacks=False)}
        self.pub = self.create_publisher(JointState, '~/feedforward', 10, **pkw)
        self.create_subscription(
            JointState, 'joint_states', self.on_msg, qos_profile_sensor_data, **skw
        )
        for i in range(extra):
            self.create_publisher(Float64MultiArray, f'~/idle_out{i}', 10, **pkw)
            self.create_subscription(Float64MultiArray, f'~/idle_in{i}', lambda m: None, 10, **skw)
        if extra:
            self.create_timer(1.0, lambda: None)
        self.get_logger().info('ready')

    def on_msg(self, msg):
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = list(msg.name)
        out.effort = list(msg.position)
        self.pub.publish(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--extra', type=int, default=0)
    ap.add_argument('--no-event-handlers', action='store_true')
    ap.add_argument('--events', action='store_true')
    args, ros_args = ap.parse_known_args()
    rclpy.init(args=ros_args)
    node = Echo(args.extra, not args.no_event_handlers)
    if args.events:
        from rclpy.experimental.events_executor import EventsExecutor

        ex = EventsExecutor()
    else:
        ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        if args.events:
            while rclpy.ok():  # EventsExecutor.spin() without a timeout hangs in these wheels
                ex.spin_once(timeout_sec=0.1)
        else:
            ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
