"""``ersfd-rig bridge``: serve the rig's live ROS topics to Foxglove over its WebSocket protocol.

Runs the :mod:`~ersfd_rig.nodes.foxglove_bridge` node in this process on the environment's
ROS_DOMAIN_ID until Ctrl-C. Open Foxglove, "Open connection", Foxglove WebSocket,
``ws://127.0.0.1:8765``, and load ``docs/foxglove_layout.json`` for the rig's panels. Clients
offering either subprotocol name, ``foxglove.sdk.v1`` or the older ``foxglove.websocket.v1``
(Lichtblick, ``@foxglove/ws-protocol``), are served. Without ``--namespace`` every rig of the
graph (a fleet's ``/rig_a/...``, ``/rig_b/...``) is served; with it, that rig's topics and
``/diagnostics``. Loopback only unless ``--host`` says otherwise (e.g. ``--host 0.0.0.0``).
"""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_namespace_option
from ersfd_rig.nodes.bridge_address import DEFAULT_HOST, DEFAULT_PORT


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "bridge", help="serve the live ROS topics to Foxglove (foxglove.sdk.v1 or its older name "
                       "foxglove.websocket.v1, CDR + ros2msg schemas)",
        description="Serve every ROS topic of the rig (of every rig, for a fleet), with its ros2msg schema and "
                    "CDR messages, on a Foxglove WebSocket server until interrupted; clients offering the "
                    "subprotocol foxglove.sdk.v1 or foxglove.websocket.v1 (Lichtblick, @foxglove/ws-protocol) "
                    "connect. Start it beside a running rig (or use `ersfd-rig run-up --foxglove`).")
    parser.add_argument("--host", default=DEFAULT_HOST, help=f"address to listen on (default {DEFAULT_HOST}, loopback)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"TCP port, 0 = any free one (default {DEFAULT_PORT})")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", default=None, help="serve only these topics (default: all)")
    add_namespace_option(parser, "serve only the rig in this namespace (its topics under /NAME/) and /diagnostics "
                                 "(default: every rig of the graph)")
    parser.set_defaults(func=run)


def ros_arguments(host: str, port: int, topics: list[str] | None, namespace: str | None = None) -> list[str]:
    """The node's ``--ros-args`` for these options (also what run-up gives the bridge process)."""
    if not 0 <= port <= 65535:
        raise CommandError(f"--port = {port}; must be in [0, 65535]", exit_code=2)
    if not host:
        raise CommandError("--host is empty; give an address, e.g. 127.0.0.1", exit_code=2)
    args = ["--ros-args", "-p", f"host:={host}", "-p", f"port:={port}"]
    if topics:
        args += ["-p", "topics:=[" + ",".join(f"'{t}'" for t in topics) + "]"]
    if namespace:
        args += ["-r", f"__ns:=/{namespace}"]
    return args


def run(args) -> int:
    # lazy: the ROS side (rclpy, foxglove-sdk) only when the bridge runs
    from ersfd_rig.ros.node_process import run as run_node
    from ersfd_rig.nodes.foxglove_bridge import FoxgloveBridge

    return run_node(FoxgloveBridge, ["ersfd-rig-bridge", *ros_arguments(args.host, args.port, args.topics, args.namespace)])
