"""A subscription that takes its whole queue per wake-up (docs/design.md, Message rates)."""
from __future__ import annotations

import time

COALESCE = 0.004
"""s (wall): how long a draining subscription that found its queue empty waits once for more."""
DRAIN_MAX_MESSAGES = 64
"""messages: the most one wake-up of a draining subscription takes (so timers and other topics still run)."""
DRAIN_MAX_WALL = 0.1
"""s (wall): a draining subscription takes no more messages once a wake-up has lasted this long.
A long probe block takes the analysis node long enough that a wake-up bounded by count alone
would keep a RAMP set-point waiting behind a backlog, and the curves published meanwhile would
hold blocks from before the ramp."""


def create_draining_subscription(node, msg_type, topic: str, callback, qos, *, raw: bool = False,
                                 with_info: bool = False, on_batch=None, coalesce: float = COALESCE,
                                 limit: int = DRAIN_MAX_MESSAGES, max_wall: float = DRAIN_MAX_WALL):
    """A subscription that, once woken, takes every message already queued (up to ``limit``).

    rclpy's executors rebuild the whole wait set in Python for every message they take, one
    message per subscription per wait: at the rig's message rates that rebuild, not the callback,
    becomes most of a node's CPU. This takes the queue the way ``rclpy.wait_for_message`` takes a message, so one
    rebuild serves a burst; and a wake-up that finds nothing behind its first message waits
    ``coalesce`` s once (sleeping, no CPU) to let a burst build up: latency up to ``coalesce``
    for one rebuild per ~``coalesce`` x rate messages instead of one per message.

    ``callback(msg)`` (``callback(msg, info)`` with ``with_info``) runs once per message, in
    order; ``on_batch()``, if given, after the messages of one wake-up. A wake-up ends after
    ``limit`` messages or ``max_wall`` s, whichever first, so the node's other subscriptions
    and timers are served between long messages.
    """
    holder = []

    def take(left: int, deadline: float) -> int:
        sub = holder[0]
        while left > 0 and time.monotonic() < deadline:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            callback(*taken) if with_info else callback(taken[0])
            left -= 1
        return left

    def take_queued(started: float) -> None:
        deadline = started + max_wall
        left = take(limit - 1, deadline)
        if left == limit - 1 and coalesce > 0 and time.monotonic() + coalesce < deadline:
            time.sleep(coalesce)
            take(left, deadline)
        if on_batch is not None:
            on_batch()

    # rclpy picks message-only or message-and-info delivery from the callback's signature
    if with_info:
        def on_message(msg, info):
            started = time.monotonic()
            callback(msg, info)
            take_queued(started)
    else:
        def on_message(msg):
            started = time.monotonic()
            callback(msg)
            take_queued(started)

    holder.append(node.create_subscription(msg_type, topic, on_message, qos, raw=raw))
    return holder[0]
