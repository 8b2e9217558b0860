"""
Publishers and subscriptions without QoS-event waitables; lazy publishing (:class:`Audience`).

By default rclpy gives every publisher and subscription a QoS-event handler (it logs
incompatible QoS), and the SingleThreadedExecutor walks every waitable on each wake-up: with
the node's ~15 entities that is about a third of its CPU per message (``make bench``, echo
variants: 686 us per message with 10 default entities, 460 us without their event
waitables). The node keeps the handler on ``joint_states``, its one input where a QoS
mismatch is likely and must be reported, and creates every other entity without it.
"""
import ctypes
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


class _SerializedMessage(ctypes.Structure):
    """``rcl_serialized_message_t`` (``rcutils_uint8_array_t``): buffer, length, capacity."""

    _fields_ = [
        ('buffer', ctypes.c_void_p),
        ('buffer_length', ctypes.c_size_t),
        ('buffer_capacity', ctypes.c_size_t),
        ('allocator', ctypes.c_void_p * 5),  # rcutils_allocator_t: not used to publish
    ]


def _rcl_publish_serialized():
    """Return rcl's ``rcl_publish_serialized_message`` through ctypes, or None."""
    if not _RCL:
        try:
            fn = ctypes.CDLL('librcl.so').rcl_publish_serialized_message  # loaded by rclpy
        except (OSError, AttributeError):
            fn = None
        else:
            fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(_SerializedMessage), ctypes.c_void_p]
            fn.restype = ctypes.c_int
        _RCL.append(fn)
    return _RCL[0]


_RCL: list = []


def publish_large(pub, data: bytes) -> None:
    """
    Publish serialized ``data`` without holding the interpreter lock while rcl writes it.

    rclpy's ``publish`` keeps the lock for the whole write: 14-67 ms for 9.6 MB, hundreds of
    ms for a 10^5-point annotated trajectory on the loaded 2-core machine, and the joint-state
    thread waited that long. Through ctypes the call releases it (the bytes are read in place,
    and the publisher's handle is kept in use meanwhile). rclpy's own path where rcl's
    function cannot be found, or if it fails.
    """
    fn = _rcl_publish_serialized()
    if fn is not None:
        msg = _SerializedMessage(ctypes.cast(ctypes.c_char_p(data), ctypes.c_void_p), len(data),
                                 len(data))
        with pub.handle:
            if fn(pub.handle.pointer, ctypes.byref(msg), None) == 0:
                return
    pub.publish(data)
