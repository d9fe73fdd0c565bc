"""The Foxglove bridge node: the rig's ROS topics served live over Foxglove's WebSocket protocol.

A Foxglove, Lichtblick or ``@foxglove/ws-protocol`` client (subprotocol ``foxglove.sdk.v1`` or
its older name ``foxglove.websocket.v1``: :mod:`~ersfd_rig.nodes.websocket_front` takes both
and relays to the SDK's server on a loopback port) connected to ``ws://host:port`` sees one
channel per ROS topic, each with the topic's full ``ros2msg`` schema (the .msg text with its
dependencies flattened, exactly as rosbag2 and the recorder store it in MCAP:
:mod:`ersfd_rig.recording.definitions`) and message encoding ``cdr``; the messages are the CDR
bytes as the middleware delivered them, so Foxglove decodes the rig's own ersfd_msgs types
without the package being installed on the viewer's side. The server is the ``foxglove-sdk``'s.

Parameters
    ``host`` (str, default 127.0.0.1): address to listen on; loopback unless set otherwise.
    ``port`` (int, 0..65535, default 8765; 0 = any free port, the one bound is logged).
    ``topics`` (str[]): topics to serve; empty (default) = every topic discovered (hidden
        ``/_...`` topics excluded), as the recorder: every rig's of a fleet. In a namespace
        (``-r __ns:=/NAME``), that rig's topics under ``/NAME/`` and the shared ``/diagnostics``.
    ``discovery_period`` (float, s, default 0.5): how often new topics are looked for.

Subscriptions take serialized messages (``raw=True``) with the QoS the publishers offer
(:func:`~ersfd_rig.recording.qos.subscription_profile`, as the recorder), drained in bursts
(``create_draining_subscription``) with keep_last ``QUEUE_DEPTH``; each is logged with its receive time (ns, wall).
A topic is served once it has a publisher (as ``ros2 bag record`` records by default): the QoS
is then chosen from real offers, where a guess made from subscribers alone (reliable) would
never match a best-effort publisher that appears later.

A channel created while a client is connected can lose that client: foxglove-sdk sends the
channel's advertisement before it enters the channel in the client's table, so a client that
subscribes the moment the advertisement arrives (as Foxglove does) may find its subscription
rejected as "unknown channel", and no client subscribes twice to one advertisement. The SDK
logs each rejection (logger ``foxglove.websocket.connected_client``); :class:`FoxgloveChannels`
hears it and advertises that topic anew under a new channel id, to which the client subscribes
again, so every topic reaches every client that asks for it.
"""
from __future__ import annotations

import logging
import queue
import re
from functools import partial

from ersfd_rig.ros.draining_subscription import create_draining_subscription
from ersfd_rig.ros.lean_node import LeanNode
from ersfd_rig.ros.node_process import run
from ersfd_rig.ros.parameters import declare
from ersfd_rig.nodes.bridge_address import DEFAULT_HOST, DEFAULT_PORT
from ersfd_rig.nodes.websocket_front import WebSocketFront
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.definitions import DefinitionSource
from ersfd_rig.recording.installed_types import message_class
from ersfd_rig.recording.qos import subscription_profile
from ersfd_rig.ros.recorded_qos import from_rclpy, to_rclpy

SERVER_NAME = "ersfd-rig"
QUEUE_DEPTH = 100
"""keep_last depth of each subscription: a viewer falling behind loses old messages rather than
making a reliable publisher (the simulator) wait, as keep_all would."""

SDK_CLIENT_LOGGER = "foxglove.websocket.connected_client"
"""foxglove-sdk's logger of per-client events, where it reports a rejected subscription."""
_REJECTED = re.compile(r"subscribe to unknown channel:?\s*(\d+)", re.IGNORECASE)


class _RejectedSubscriptions(logging.Handler):
    """Collects the channel ids whose subscription foxglove-sdk rejected as unknown.

    ``emit`` runs in the SDK's connection thread, inside its lock on the client's channel
    table: it only queues the id and calls ``wake``; the channels are replaced elsewhere."""

    def __init__(self, wake):
        super().__init__(level=logging.ERROR)
        self._ids = queue.SimpleQueue()
        self._wake = wake

    def emit(self, record: logging.LogRecord) -> None:
        match = _REJECTED.search(record.getMessage())
        if match:
            self._ids.put(int(match.group(1)))
            self._wake()

    def take(self) -> set[int]:
        ids = set()
        while not self._ids.empty():
            ids.add(self._ids.get_nowait())
        return ids


class FoxgloveChannels:
    """The bridge's Foxglove channels, one per topic, re-advertised when a subscription to one was
    rejected (see the module docstring). ROS-free: ``wake()`` is called from the SDK's thread
    when :meth:`repair` has work; call :meth:`repair` from the thread that opens channels."""

    def __init__(self, foxglove, wake=lambda: None, context=None):
        self._fg = foxglove
        self._context = context
        self._channels: dict[str, object] = {}
        self.readvertised: list[str] = []
        self._rejected = _RejectedSubscriptions(wake)
        logging.getLogger(SDK_CLIENT_LOGGER).addHandler(self._rejected)

    @property
    def topics(self) -> list[str]:
        return sorted(self._channels)

    def __contains__(self, topic: str) -> bool:
        return topic in self._channels

    def open(self, topic: str, schema_name: str, schema_text: str) -> None:
        """Advertise ``topic`` with a ros2msg schema and CDR messages."""
        schema = self._fg.Schema(name=schema_name, encoding="ros2msg", data=schema_text.encode())
        kwargs = {} if self._context is None else {"context": self._context}
        self._channels[topic] = self._fg.Channel(topic, message_encoding="cdr", schema=schema, **kwargs)

    def log(self, topic: str, data: bytes, log_time: int | None = None) -> None:
        """Send one message (CDR bytes) to the clients subscribed to ``topic``; log_time in ns."""
        channel = self._channels[topic]
        channel.log(data, log_time=log_time) if log_time else channel.log(data)

    def repair(self) -> list[str]:
        """Advertise anew (new channel id, same schema) each topic whose subscription was
        rejected since the last call; returns those topics."""
        ids = self._rejected.take()
        topics = [t for t, c in self._channels.items() if c.id() in ids]
        for topic in topics:
            schema = self._channels[topic].schema()
            self._channels.pop(topic).close()   # unadvertised first: a client then sees the new id only
            self.open(topic, schema.name, bytes(schema.data).decode())
        self.readvertised.extend(topics)
        return topics

    def close(self) -> None:
        logging.getLogger(SDK_CLIENT_LOGGER).removeHandler(self._rejected)
        for channel in self._channels.values():
            channel.close()


class FoxgloveBridge(LeanNode):
    """Serves every (wanted) ROS topic as a Foxglove channel of CDR messages with a ros2msg schema."""

    def __init__(self, **node_kwargs):
        super().__init__("foxglove_bridge", **node_kwargs)
        import foxglove

        host = declare(self, "host", DEFAULT_HOST, "address the WebSocket server listens on", read_only=True)
        port = declare(self, "port", DEFAULT_PORT, "WebSocket port; 0 = any free port", 0, 65535, read_only=True)
        self._wanted = set(declare(self, "topics", [""], "topics to serve; empty = all", read_only=True)) - {""}
        period = declare(self, "discovery_period", 0.5, "topic discovery period, s", 0.01, 10.0, read_only=True)
        self._definitions = DefinitionSource()
        repair = self.create_guard_condition(self._repair)
        self._channels = FoxgloveChannels(foxglove, wake=repair.trigger)
        self._subscriptions_by_topic = {}
        self._warned: set[str] = set()
        # the SDK's server on a loopback port of its own, behind the front that takes every client
        self.server = foxglove.start_server(name=SERVER_NAME, host="127.0.0.1", port=0)
        try:
            self.front = WebSocketFront(host, port, self.server.port)
        except OSError as exc:
            self.server.stop()
            raise ValueError(f"foxglove_bridge parameter host:port = {host}:{port}: cannot listen there ({exc})") from exc
        self.port = self.front.port
        self.get_logger().info(f"foxglove server at ws://{host}:{self.port} "
                               f"({'topics ' + ', '.join(sorted(self._wanted)) if self._wanted else 'all topics'})")
        self._discovery = self.create_timer(period, self.discover)
        self.discover()

    @property
    def served_topics(self) -> list[str]:
        return self._channels.topics

    def discover(self) -> None:
        """Open a channel and a subscription for every wanted topic that appeared since the last poll."""
        for name, types in self.get_topic_names_and_types():
            if name in self._channels or (self._wanted and name not in self._wanted):
                continue
            if not self._wanted and (name.split("/")[-1].startswith("_") or not self._in_scope(name)):
                continue
            self._serve(name, types[0])

    def _in_scope(self, name: str) -> bool:
        """A topic of this bridge's rig (every topic without a namespace), or /diagnostics."""
        rig = rig_namespace.from_node_namespace(self.get_namespace())
        return name == rig_namespace.DIAGNOSTICS_TOPIC or rig_namespace.in_namespace(rig, name)

    def _serve(self, name: str, type_name: str) -> None:
        cls = message_class(type_name)
        definition = self._definitions.definition(type_name)
        if cls is None or definition.encoding != "ros2msg":
            if name not in self._warned:
                self._warned.add(name)
                self.get_logger().warning(f"not serving {name}: no installed ros2msg definition of {type_name}")
            return
        offers = tuple(from_rclpy(e.qos_profile) for e in self.get_publishers_info_by_topic(name))
        if not offers:   # only subscribers so far: wait for a publisher to say its QoS
            return
        self._channels.open(name, type_name, definition.text)
        self._subscriptions_by_topic[name] = create_draining_subscription(
            self, cls, name, partial(self._on_message, name), to_rclpy(subscription_profile(offers, QUEUE_DEPTH)),
            raw=True, with_info=True)
        self.get_logger().info(f"serving {name} ({type_name})")

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        self._channels.log(topic, data, info.get("received_timestamp"))

    def _repair(self) -> None:
        for topic in self._channels.repair():
            self.get_logger().info(f"advertised {topic} anew: a client's subscription raced its advertisement")

    def close(self) -> None:
        """Stop the server (clients are disconnected); called once at shutdown."""
        self._discovery.cancel()
        self._channels.close()
        self.front.stop()
        self.server.stop()


def main(args=None) -> int:
    return run(FoxgloveBridge, args)


if __name__ == "__main__":
    raise SystemExit(main())
