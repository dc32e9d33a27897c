"""LeanEvents: this graph's publishers and subscriptions add no default QoS-event handlers
to the executor's wait set; a call that passes its own handlers keeps them."""
from __future__ import annotations


def _waitables(context, lean: bool, **kwargs) -> int:
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from jumper_description.ros.events import LeanEvents

    cls = type('LeanNode', (LeanEvents, Node), {}) if lean else Node
    node = cls(f'lean_events_{int(lean)}_{len(kwargs)}', context=context,
               start_parameter_services=False, enable_rosout=False)
    try:
        for i in range(3):
            node.create_publisher(Float64, f'/lean_t{i}', 10, **kwargs)
            node.create_subscription(Float64, f'/lean_t{i}', lambda m: None, 10)
        return len(list(node.waitables))
    finally:
        node.destroy_node()


def test_no_default_event_handlers_and_explicit_ones_kept(rclpy_context):
    context = rclpy_context
    from rclpy.event_handler import PublisherEventCallbacks
    plain, lean = _waitables(context, False), _waitables(context, True)
    assert plain >= lean + 6, (plain, lean)       # at least one handler per entity dropped
    assert lean == 0
    own = PublisherEventCallbacks(deadline=lambda e: None, use_default_callbacks=False)
    assert _waitables(context, True, event_callbacks=own) == 3
