"""`ersfd-rig bridge` against a plain client of Foxglove's WebSocket protocol (_foxglove_client):
the server advertises the rig's topic with its ros2msg schema, accepts a subscription and sends
the CDR bytes, which the advertised schema alone (mcap_ros2's dynamic decoder, no ersfd_msgs)
decodes to the ProbeBlock that was published; and every topic that appears while a client is
connected reaches it."""
import asyncio
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest
import websockets
from mcap_ros2._dynamic import generate_dynamic
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String

from _foxglove_client import Client, connect
from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.ros.message_fields import float_array
from ersfd_rig.ros.qos_profiles import PROBE_QOS


def _probe_block(sequence: int) -> ProbeBlock:
    n = 8
    msg = ProbeBlock(sequence=sequence, sample_rate=10_000.0, samples_per_channel=n, station_names=["disk", "disk"],
                     channel_names=["disk_x", "disk_y"], axial_positions=float_array([0.0, 0.0]),
                     orientations=float_array([0.785, 2.356]), sensitivities=float_array([7874.0, 7874.0]),
                     gap_voltages=float_array([-10.0, -10.0]), keyphasor_angle=0.0)
    msg.header.frame_id = "rig"
    msg.header.stamp.sec = 3
    msg.displacements = float_array(1e-5 * np.sin(np.arange(2 * n)))
    msg.shaft_angles = float_array(0.01 * np.arange(n))
    msg.shaft_speeds = float_array(np.full(n, 100.0))
    return msg


_LISTENING = re.compile(rb"foxglove server at ws://127\.0\.0\.1:(\d+)")


def _start_bridge(tmp_path, timeout: float = 60.0):
    """Start ``ersfd-rig bridge --port 0`` and return (process, log, the port it bound).

    The kernel picks the port as the bridge binds it: a port found free beforehand by the test
    can be taken by any other socket of the machine before the bridge's bind, which then fails."""
    path = tmp_path / "bridge.log"
    log = open(path, "wb")
    bridge = subprocess.Popen([sys.executable, "-m", "ersfd_rig.cli", "bridge", "--port", "0"],
                              stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True)
    deadline = time.monotonic() + timeout
    while (found := _LISTENING.search(path.read_bytes())) is None:
        if bridge.poll() is not None or time.monotonic() > deadline:
            _stop_bridge(bridge, log, tmp_path)
            raise AssertionError(f"the bridge did not listen (exit {bridge.returncode}):\n{path.read_text()}")
        time.sleep(0.1)
    return bridge, log, int(found.group(1))


def _stop_bridge(bridge, log, tmp_path) -> str:
    """SIGINT the bridge and wait for it; returns its log."""
    bridge.send_signal(2)
    try:
        bridge.wait(10.0)
    finally:
        if bridge.poll() is None:
            bridge.kill()
        log.close()
    return (tmp_path / "bridge.log").read_text()


def test_bridge_serves_a_probe_block_that_its_advertised_schema_decodes(ros, tmp_path):
    bridge, log, port = _start_bridge(tmp_path)
    try:
        node = ros.node("probe_talker")
        pub = node.create_publisher(ProbeBlock, "probes", PROBE_QOS)
        sent = _probe_block(41)

        async def publish_until_received():
            deadline = time.monotonic() + 60.0
            client = Client(await connect(f"ws://127.0.0.1:{port}", deadline), wanted={"/probes"})
            task = asyncio.ensure_future(client.run_until(lambda c: "/probes" in c.received, deadline))
            while not task.done():
                pub.publish(sent)
                await asyncio.sleep(0.1)
            await client.ws.close()
            task.result()
            return client.received["/probes"]

        channel, payload = asyncio.run(publish_until_received())
        assert bridge.poll() is None, (tmp_path / "bridge.log").read_text()
    finally:
        text = _stop_bridge(bridge, log, tmp_path)
    assert bridge.returncode == 0, text
    assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == \
        ("cdr", "ros2msg", "ersfd_msgs/msg/ProbeBlock")
    assert "MSG: std_msgs/Header" in channel["schema"]   # dependencies flattened as in MCAP
    decode = generate_dynamic(channel["schemaName"], channel["schema"])[channel["schemaName"]]
    got = decode(payload)
    assert got.sequence == 41 and got.channel_names == ["disk_x", "disk_y"] and got.header.stamp.sec == 3
    np.testing.assert_array_equal(np.asarray(got.displacements), np.asarray(sent.displacements))
    np.testing.assert_array_equal(np.asarray(got.shaft_angles), np.asarray(sent.shaft_angles))
    assert got.gap_voltages == [-10.0, -10.0] and got.sample_rate == 10_000.0


FANOUT_TOPICS = 60
"""Topics that appear while the client is connected. foxglove-sdk rejects a subscription that
races its channel's advertisement for a few percent of the channels it advertises to a
connected client: with 60 of them, code that does not repair a rejection fails this test in
far more runs than it passes."""


def test_every_topic_that_appears_while_a_client_is_subscribed_reaches_it(ros, tmp_path):
    bridge, log, port = _start_bridge(tmp_path)
    topics = {f"/fanout_{i}" for i in range(FANOUT_TOPICS)}
    try:
        node = ros.node("fanout_talker")

        async def publish_until_all_received():
            deadline = time.monotonic() + 30.0
            client = Client(await connect(f"ws://127.0.0.1:{port}", deadline), wanted=topics)
            await client.run_until(lambda c: c.server_info is not None, deadline)
            publishers = [node.create_publisher(String, name, 10) for name in sorted(topics)]
            task = asyncio.ensure_future(client.run_until(lambda c: topics <= set(c.received), deadline))
            try:
                while not task.done():
                    for publisher in publishers:
                        publisher.publish(String(data=publisher.topic_name))
                    await asyncio.sleep(0.1)
                task.result()
            except asyncio.TimeoutError:
                raise AssertionError(f"never delivered: {sorted(topics - set(client.received))}; "
                                     f"rejected subscriptions: {client.rejections}") from None
            finally:
                await client.ws.close()
            return client

        client = asyncio.run(publish_until_all_received())
        assert bridge.poll() is None, (tmp_path / "bridge.log").read_text()
    finally:
        text = _stop_bridge(bridge, log, tmp_path)
    assert bridge.returncode == 0, text
    assert {topic: channel["schemaName"] for topic, (channel, _) in client.received.items()} == \
        {topic: "std_msgs/msg/String" for topic in topics}


def test_a_topic_seen_first_from_its_subscribers_reaches_a_client_from_a_best_effort_publisher(ros, tmp_path):
    """A monitoring tool subscribed before the publisher started: the bridge must take the QoS
    from the publisher (best effort, as sensor drivers publish), not guess it from the topic's
    subscribers (a reliable subscription never matches a best-effort publisher)."""
    bridge, log, port = _start_bridge(tmp_path)
    try:
        node = ros.node("sensor_node")
        node.create_subscription(String, "sensor", lambda _: None, qos_profile_sensor_data)
        marker = node.create_publisher(String, "marker", 10)   # discovered with the subscription

        async def publish_until_received():
            deadline = time.monotonic() + 30.0
            client = Client(await connect(f"ws://127.0.0.1:{port}", deadline), wanted={"/marker", "/sensor"})
            task = asyncio.ensure_future(client.run_until(lambda c: "/marker" in c.received, deadline))
            while not task.done():
                marker.publish(String(data="m"))
                await asyncio.sleep(0.1)
            task.result()   # the bridge has polled the graph since it could see /sensor's subscriber
            sensor = node.create_publisher(String, "sensor", qos_profile_sensor_data)
            task = asyncio.ensure_future(client.run_until(lambda c: "/sensor" in c.received, deadline))
            while not task.done():
                sensor.publish(String(data="s"))
                await asyncio.sleep(0.1)
            await client.ws.close()
            task.result()
            return client

        client = asyncio.run(publish_until_received())
    finally:
        text = _stop_bridge(bridge, log, tmp_path)
    assert bridge.returncode == 0, text
    assert client.received["/sensor"][1][4:10] == b"\x02\x00\x00\x00s\x00"   # CDR string "s" (+ padding)


LEGACY = "foxglove.websocket.v1"   # the protocol's older name, all @foxglove/ws-protocol clients send


def test_the_sdk_alone_refuses_the_older_subprotocol_name():
    """Why the bridge has a front: foxglove-sdk's own server answers HTTP 400 to a client that
    offers only foxglove.websocket.v1."""
    import foxglove
    from websockets.exceptions import InvalidStatus

    server = foxglove.start_server(name="sdk-alone", host="127.0.0.1", port=0)
    try:
        async def offer_legacy():
            async with websockets.connect(f"ws://127.0.0.1:{server.port}", subprotocols=[LEGACY]):
                pass

        with pytest.raises(InvalidStatus) as refused:
            asyncio.run(offer_legacy())
        assert refused.value.response.status_code == 400
    finally:
        server.stop()


def test_a_ws_protocol_client_offering_only_the_older_name_gets_every_rig_of_a_fleet(ros, tmp_path):
    """A client as @foxglove/ws-protocol's (subprotocol foxglove.websocket.v1 only) connects, is
    told serverInfo, sees the advertisements of two rigs' namespaced probe topics and receives
    each rig's own blocks (the sequence tells them apart)."""
    bridge, log, port = _start_bridge(tmp_path)
    rigs = {"/rig_a/probes": 7, "/rig_b/probes": 8}
    try:
        publishers = {f"/{ns}/probes": ros.node(f"probe_talker_{ns}", namespace=f"/{ns}").create_publisher(
            ProbeBlock, "probes", PROBE_QOS) for ns in ("rig_a", "rig_b")}

        async def publish_until_received():
            deadline = time.monotonic() + 60.0
            ws = await connect(f"ws://127.0.0.1:{port}", deadline, subprotocols=[LEGACY])
            client = Client(ws, wanted=set(rigs))
            task = asyncio.ensure_future(client.run_until(lambda c: set(rigs) <= set(c.received), deadline))
            while not task.done():
                for topic, pub in publishers.items():
                    pub.publish(_probe_block(rigs[topic]))
                await asyncio.sleep(0.1)
            await client.ws.close()
            task.result()
            return ws.subprotocol, client

        subprotocol, client = asyncio.run(publish_until_received())
        assert bridge.poll() is None, (tmp_path / "bridge.log").read_text()
    finally:
        text = _stop_bridge(bridge, log, tmp_path)
    assert bridge.returncode == 0, text
    assert subprotocol == LEGACY and client.server_info is not None
    for topic, sequence in rigs.items():
        channel, payload = client.received[topic]
        decode = generate_dynamic(channel["schemaName"], channel["schema"])[channel["schemaName"]]
        assert decode(payload).sequence == sequence, topic
