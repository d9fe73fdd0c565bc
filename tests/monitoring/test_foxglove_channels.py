"""The bridge's Foxglove channels (nodes.foxglove_bridge.FoxgloveChannels) on foxglove-sdk's own
server, without ROS: a client that subscribes to each channel the moment it is advertised gets
every topic, although the SDK rejects some of those subscriptions (the channel's advertisement
races its entry in the client's table); each rejection the client was told of is repaired by
advertising that topic anew, and only those topics are."""
import asyncio
import re
import threading
import time

import foxglove

from _foxglove_client import Client, connect
from ersfd_rig.nodes.foxglove_bridge import FoxgloveChannels

TOPICS = 100
"""Channels opened while the client is connected: foxglove-sdk rejects a few percent of the
subscriptions to such channels, so plain channels lose a topic in nearly every run."""
CDR_INT32 = b"\x00\x01\x00\x00" + (7).to_bytes(4, "little")   # CDR header (little endian) + int32 7


def _client_thread(port: int, topics: set, deadline: float, connected: threading.Event, out: dict):
    async def run():
        client = Client(await connect(f"ws://127.0.0.1:{port}", deadline), wanted=topics)
        try:
            await client.run_until(lambda c: c.server_info is not None, deadline)
            connected.set()
            await client.run_until(lambda c: topics <= set(c.received), deadline)
        finally:
            out["client"] = client
            await client.ws.close()

    try:
        asyncio.run(run())
    except Exception as exc:   # reported by the test's assertion, with what was received
        out["error"] = exc


def test_every_channel_opened_while_a_client_subscribes_reaches_it():
    context = foxglove.Context()
    server = foxglove.start_server(name="channels-test", host="127.0.0.1", port=0, context=context)
    woken = threading.Event()
    channels = FoxgloveChannels(foxglove, wake=woken.set, context=context)
    topics = {f"/t{i}" for i in range(TOPICS)}
    deadline = time.monotonic() + 20.0
    connected, out = threading.Event(), {}
    thread = threading.Thread(target=_client_thread, args=(server.port, topics, deadline, connected, out))
    thread.start()
    try:
        assert connected.wait(10.0), "client never connected"
        for topic in sorted(topics):
            channels.open(topic, "test_msgs/msg/Int", "int32 a")
            time.sleep(0.003)
        while thread.is_alive() and time.monotonic() < deadline:
            if woken.is_set():
                woken.clear()
                channels.repair()
            for topic in channels.topics:
                channels.log(topic, CDR_INT32, time.time_ns())
            time.sleep(0.02)
        thread.join(5.0)
    finally:
        channels.close()
        server.stop()
    client = out["client"]
    assert "error" not in out, f"{out.get('error')!r}; never delivered: {sorted(topics - set(client.received))}"
    assert set(client.received) == topics
    assert all(payload == CDR_INT32 for _, payload in client.received.values())
    rejected_ids = [int(re.search(r"(\d+)\s*$", m).group(1)) for m in client.rejections]
    assert sorted(channels.readvertised) == sorted(client.advertised[i]["topic"] for i in rejected_ids)
