"""A mixin for rclpy nodes: publishers and subscriptions without rclpy's default QoS-event
handlers.

rclpy gives every publisher and subscription created without ``event_callbacks`` its
default handlers (incompatible QoS, incompatible type): two more waitables each, which the
executor adds to its wait set, in Python, on every wakeup. A node with 33 subscriptions has
68 waitables; at 30 wakeups a second that alone cost 4.3 % of one core on the 2-core
machine (0.93 s against 0.47 s of CPU in 10 s, measured). The handlers only log a
warning, and an incompatible QoS pairing is reported by the other side's handlers too (a
user's tool that subscribes with an incompatible QoS warns in that tool); this graph's own
QoS pairs come from ``jumper_description.ros.params`` and are tested to match. A call that
passes its own ``event_callbacks`` keeps them.
"""
from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks


class LeanEvents:
    def create_publisher(self, msg_type, topic, qos_profile, *args, **kwargs):
        kwargs.setdefault('event_callbacks',
                          PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(msg_type, topic, qos_profile, *args, **kwargs)

    def create_subscription(self, msg_type, topic, callback, qos_profile, *args, **kwargs):
        kwargs.setdefault('event_callbacks',
                          SubscriptionEventCallbacks(use_default_callbacks=False))
        return super().create_subscription(msg_type, topic, callback, qos_profile, *args,
                                           **kwargs)
