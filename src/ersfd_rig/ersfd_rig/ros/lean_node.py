"""An rclpy node whose publishers and subscriptions carry no default QoS event handlers.

rclpy gives every publisher and subscription created without ``event_callbacks`` two event
handlers (incompatible QoS, incompatible type) whose only work is a warning in the log. Each is
a ``Waitable`` that rclpy's executors visit in Python on every wait-set rebuild, that is on
every message a node takes: the simulator, with a dozen publishers, visited 28 of them per
message, a fixed cost on every wake-up of every node (docs/design.md, Message rates).
:class:`LeanNode` creates its entities without them; ``Node.__init__``'s /parameter_events
publisher and the /clock subscription of ``use_sim_time`` go through the same methods, so they
have none either.

What is given up is the warning *on this side* of a QoS or type mismatch. The other side still
reports it: a subscriber that asks more than a rig's publisher offers is told so by its own
library's default handler (rclpy's and rclcpp's log it), and ``ros2 topic info --verbose`` shows
both profiles. The rig's own subscribers either match the rig's publishers by construction
(``qos_profiles``) or adapt to what a publisher offers (the recorder). A caller that passes
``event_callbacks`` gets what rclpy makes of them (with ``use_default_callbacks``, the defaults
for the events it leaves out).
"""
from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node


class LeanNode(Node):
    """``rclpy.node.Node`` whose ``create_publisher`` and ``create_subscription`` default to no
    event handlers (module docstring); everything else as ``Node``."""

    def create_publisher(self, *args, event_callbacks: PublisherEventCallbacks | None = None, **kwargs):
        if event_callbacks is None:
            event_callbacks = PublisherEventCallbacks(use_default_callbacks=False)
        return super().create_publisher(*args, event_callbacks=event_callbacks, **kwargs)

    def create_subscription(self, *args, event_callbacks: SubscriptionEventCallbacks | None = None, **kwargs):
        if event_callbacks is None:
            event_callbacks = SubscriptionEventCallbacks(use_default_callbacks=False)
        return super().create_subscription(*args, event_callbacks=event_callbacks, **kwargs)
