"""
Publishers and subscriptions without QoS-event waitables; lazy publishing (:class:`Audience`).

By default rclpy gives every publisher and subscription a QoS-event handler (it logs
incompatible QoS), and the SingleThreadedExecutor walks every waitable on each wake-up: with
the node's ~15 entities that is about a third of its CPU per message (``make bench``, echo
variants: 686 us per message with 10 default entities, 460 us without their event
waitables). The node keeps the handler on ``joint_states``, its one input where a QoS
mismatch is likely and must be reported, and creates every other entity without it.
"""
import math

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import qos_profile_services_default
from rclpy.qos import QoSProfile

#: the node's own services (``~/estimate_payload``, ``~/reset_external_torque``): requests
#: queued while one is answered. rclpy's default (depth 10) answered 11-22 of a burst of 100
#: concurrent calls; 100 answers such a burst whole (reliable, volatile as the default)
SERVICE_QUEUE_DEPTH = 100
SERVICE_QOS = QoSProfile(
    depth=SERVICE_QUEUE_DEPTH,
    history=qos_profile_services_default.history,
    reliability=qos_profile_services_default.reliability,
    durability=qos_profile_services_default.durability,
)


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


#: how long a publisher's subscriber count is trusted [s]: a subscriber that matched is served
#: from its match plus at most this (DDS discovery itself takes tens of ms); at 1 kHz the
#: refresh costs about 1 us a message (0.8 us per ``get_subscription_count``, measured)
AUDIENCE_REFRESH = 0.005


class Audience:
    """
    Which of a node's output publishers have subscribers (lazy publishing).

    An output nobody subscribes to is not serialized or written: with volatile QoS (every
    output of the node) a message written before a subscriber matched never reaches it, so
    skipping it changes nothing a subscriber can see. A publish costs 5-10 us in the calling
    thread (measured) and the node has up to seven per JointState. A publisher without
    ``get_subscription_count`` (a stand-in node in tests) always counts as subscribed.
    """

    def __init__(self, publishers: dict):
        self._publishers = publishers
        self._listened = dict.fromkeys(publishers, True)
        self._due = -math.inf
        self.any = True  #: one of the outputs had a subscriber at the last refresh

    def refresh(self, now: float) -> None:
        """Re-read the subscriber counts if they are older than :data:`AUDIENCE_REFRESH`."""
        if now < self._due:
            return
        self._due = now + AUDIENCE_REFRESH
        for key, pub in self._publishers.items():
            count = getattr(pub, 'get_subscription_count', None)
            self._listened[key] = count is None or count() > 0
        self.any = any(self._listened.values())

    def __getitem__(self, key: str) -> bool:
        """Tell whether the output ``key`` had a subscriber at the last refresh."""
        return self._listened[key]
