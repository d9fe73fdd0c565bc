"""The Foxglove bridge node: the rig's ROS topics served live over Foxglove's WebSocket protocol.

A Foxglove (or any foxglove.websocket.v1) client connected to ``ws://host:port`` sees one
channel per ROS topic, each with the topic's full ``ros2msg`` schema (the .msg text with its
dependencies flattened, exactly as rosbag2 and the recorder store it in MCAP:
:mod:`ersfd_rig.recording.definitions`) and message encoding ``cdr``; the messages are the CDR
bytes as the middleware delivered them, so Foxglove decodes the rig's own ersfd_msgs types
without the package being installed on the viewer's side. The server is the ``foxglove-sdk``'s.

Parameters
    ``host`` (str, default 127.0.0.1): address to listen on; loopback unless set otherwise.
    ``port`` (int, 0..65535, default 8765; 0 = any free port, the one bound is logged).
    ``topics`` (str[]): topics to serve; empty (default) = every topic discovered (hidden
        ``/_...`` topics excluded), as the recorder.
    ``discovery_period`` (float, s, default 0.5): how often new topics are looked for.

Subscriptions take serialized messages (``raw=True``) with the QoS the publishers offer
(:func:`~ersfd_rig.recording.qos.subscription_profile`, as the recorder), drained in bursts
(``create_draining_subscription``) with keep_last ``QUEUE_DEPTH``; each is logged with its receive time (ns, wall).
"""
from __future__ import annotations

from functools import partial

from rclpy.node import Node

from ersfd_rig.ros.draining_subscription import create_draining_subscription
from ersfd_rig.ros.node_process import run
from ersfd_rig.ros.parameters import declare
from ersfd_rig.nodes.bridge_address import DEFAULT_HOST, DEFAULT_PORT
from ersfd_rig.recording.definitions import DefinitionSource
from ersfd_rig.recording.installed_types import message_class
from ersfd_rig.recording.qos import subscription_profile
from ersfd_rig.ros.recorded_qos import from_rclpy, to_rclpy

SERVER_NAME = "ersfd-rig"
QUEUE_DEPTH = 100
"""keep_last depth of each subscription: a viewer falling behind loses old messages rather than
making a reliable publisher (the simulator) wait, as keep_all would."""


class FoxgloveBridge(Node):
    """Serves every (wanted) ROS topic as a Foxglove channel of CDR messages with a ros2msg schema."""

    def __init__(self, **node_kwargs):
        super().__init__("foxglove_bridge", **node_kwargs)
        import foxglove

        host = declare(self, "host", DEFAULT_HOST, "address the WebSocket server listens on", read_only=True)
        port = declare(self, "port", DEFAULT_PORT, "WebSocket port; 0 = any free port", 0, 65535, read_only=True)
        self._wanted = set(declare(self, "topics", [""], "topics to serve; empty = all", read_only=True)) - {""}
        period = declare(self, "discovery_period", 0.5, "topic discovery period, s", 0.01, 10.0, read_only=True)
        self._foxglove = foxglove
        self._definitions = DefinitionSource()
        self._channels: dict[str, object] = {}
        self._subscriptions_by_topic = {}
        self._warned: set[str] = set()
        self.server = foxglove.start_server(name=SERVER_NAME, host=host, port=port)
        self.port = self.server.port
        self.get_logger().info(f"foxglove server at ws://{host}:{self.port} "
                               f"({'topics ' + ', '.join(sorted(self._wanted)) if self._wanted else 'all topics'})")
        self._discovery = self.create_timer(period, self.discover)
        self.discover()

    @property
    def served_topics(self) -> list[str]:
        return sorted(self._channels)

    def discover(self) -> None:
        """Open a channel and a subscription for every wanted topic that appeared since the last poll."""
        for name, types in self.get_topic_names_and_types():
            if name in self._channels or (self._wanted and name not in self._wanted):
                continue
            if not self._wanted and name.split("/")[-1].startswith("_"):
                continue
            self._serve(name, types[0])

    def _serve(self, name: str, type_name: str) -> None:
        cls = message_class(type_name)
        definition = self._definitions.definition(type_name)
        if cls is None or definition.encoding != "ros2msg":
            if name not in self._warned:
                self._warned.add(name)
                self.get_logger().warning(f"not serving {name}: no installed ros2msg definition of {type_name}")
            return
        fg = self._foxglove
        schema = fg.Schema(name=type_name, encoding="ros2msg", data=definition.text.encode())
        channel = fg.Channel(name, message_encoding="cdr", schema=schema)
        self._channels[name] = channel
        offers = tuple(from_rclpy(e.qos_profile) for e in self.get_publishers_info_by_topic(name))
        self._subscriptions_by_topic[name] = create_draining_subscription(
            self, cls, name, partial(self._on_message, channel), to_rclpy(subscription_profile(offers, QUEUE_DEPTH)),
            raw=True, with_info=True)
        self.get_logger().info(f"serving {name} ({type_name})")

    @staticmethod
    def _on_message(channel, data: bytes, info: dict) -> None:
        stamp = info.get("received_timestamp")
        channel.log(data, log_time=stamp) if stamp else channel.log(data)

    def close(self) -> None:
        """Stop the server (clients are disconnected); called once at shutdown."""
        self._discovery.cancel()
        for channel in self._channels.values():
            channel.close()
        self.server.stop()


def main(args=None) -> int:
    return run(FoxgloveBridge, args)


if __name__ == "__main__":
    raise SystemExit(main())
