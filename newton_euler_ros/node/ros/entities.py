"""
Publishers and subscriptions without QoS-event waitables.

By default rclpy gives every publisher and subscription a QoS-event handler (it logs
incompatible QoS), and the SingleThreadedExecutor walks every waitable on each wake-up: with
the node's ~15 entities that is about a third of its CPU per message (``make bench``, echo
variants: 686 us per message with 10 default entities, 460 us without their event
waitables). The node keeps the handler on ``joint_states``, its one input where a QoS
mismatch is likely and must be reported, and creates every other entity without it.
"""
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.event_handler import SubscriptionEventCallbacks


def publisher(node, msg_type, topic: str, qos):
    """Create a publisher without a QoS-event waitable."""
    events = PublisherEventCallbacks(use_default_callbacks=False)
    return node.create_publisher(msg_type, topic, qos, event_callbacks=events)


def subscription(node, msg_type, topic: str, callback, qos, *, raw: bool = False):
    """Create a subscription without a QoS-event waitable (``raw``: the callback gets bytes)."""
    events = SubscriptionEventCallbacks(use_default_callbacks=False)
    return node.create_subscription(
        msg_type, topic, callback, qos, event_callbacks=events, raw=raw
    )
