"""`ersfd-rig bridge` against a plain WebSocket client speaking Foxglove's WebSocket protocol (not
the SDK; foxglove-sdk 0.30 names it ``foxglove.sdk.v1``, the successor of
``foxglove.websocket.v1`` with the same serverInfo / advertise / subscribe / binary message-data
operations, and refuses the old name, so the client offers both): the server advertises the rig's topic with its ros2msg schema, accepts a subscription and
sends the CDR bytes, which the advertised schema alone (mcap_ros2's dynamic decoder, no
ersfd_msgs) decodes to the ProbeBlock that was published."""
import asyncio
import json
import os
import socket
import struct
import subprocess
import sys
import time

import numpy as np
import pytest
import websockets
from mcap_ros2._dynamic import generate_dynamic

from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.ros.message_fields import float_array
from ersfd_rig.ros.qos_profiles import PROBE_QOS

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01   # binary opcode of a server message: uint32 subscription id, uint64 log time, payload


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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


async def _receive_probe_block(url: str, deadline: float):
    async with websockets.connect(url, subprotocols=SUBPROTOCOLS) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        channel = None
        while channel is None:
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, str):
                op = json.loads(frame)
                if op["op"] == "advertise":
                    channel = next((c for c in op["channels"] if c["topic"] == "/probes"), None)
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}))
        while True:
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                assert subscription == 7 and log_time > 0
                return channel, frame[13:]


def test_bridge_serves_a_probe_block_that_its_advertised_schema_decodes(ros, tmp_path):
    port = _free_port()
    log = open(tmp_path / "bridge.log", "wb")
    bridge = subprocess.Popen([sys.executable, "-m", "ersfd_rig.cli", "bridge", "--port", str(port)],
                              stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True)
    try:
        node = ros.node("probe_talker")
        pub = node.create_publisher(ProbeBlock, "probes", PROBE_QOS)
        sent = _probe_block(41)

        async def publish_until_received():
            deadline = time.monotonic() + 60.0
            task = asyncio.ensure_future(_connect_and_receive(deadline))
            while not task.done():
                pub.publish(sent)
                await asyncio.sleep(0.1)
            return task.result()

        async def _connect_and_receive(deadline):
            while True:   # the server may still be starting
                try:
                    return await _receive_probe_block(f"ws://127.0.0.1:{port}", deadline)
                except OSError:
                    if time.monotonic() > deadline:
                        raise
                    await asyncio.sleep(0.2)

        channel, payload = asyncio.run(publish_until_received())
        assert bridge.poll() is None, (tmp_path / "bridge.log").read_text()
    finally:
        bridge.send_signal(2)
        try:
            bridge.wait(10.0)
        finally:
            if bridge.poll() is None:
                bridge.kill()
            log.close()
    assert bridge.returncode == 0, (tmp_path / "bridge.log").read_text()
    assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == \
        ("cdr", "ros2msg", "ersfd_msgs/msg/ProbeBlock")
    assert "MSG: std_msgs/Header" in channel["schema"]   # dependencies flattened as in MCAP
    decode = generate_dynamic(channel["schemaName"], channel["schema"])[channel["schemaName"]]
    got = decode(payload)
    assert got.sequence == 41 and got.channel_names == ["disk_x", "disk_y"] and got.header.stamp.sec == 3
    np.testing.assert_array_equal(np.asarray(got.displacements), np.asarray(sent.displacements))
    np.testing.assert_array_equal(np.asarray(got.shaft_angles), np.asarray(sent.shaft_angles))
    assert got.gap_voltages == [-10.0, -10.0] and got.sample_rate == 10_000.0
