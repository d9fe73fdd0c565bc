"""A Foxglove WebSocket client for tests, written from the protocol (not the SDK): foxglove-sdk
0.30 names the protocol ``foxglove.sdk.v1``, the successor of ``foxglove.websocket.v1`` with the
same serverInfo / advertise / subscribe / binary message-data operations, and refuses the old
name, so the client offers both."""
import asyncio
import json
import struct
import time

import websockets

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01   # binary opcode of a server message: uint32 subscription id, uint64 log time, payload


class Client:
    """A client as Foxglove's own: it subscribes to each channel the moment it is advertised
    (again when a topic is advertised anew under another id) and records which topics sent data."""

    def __init__(self, ws, wanted=None):
        self.ws, self.wanted = ws, wanted
        self.channels = {}          # channel id -> advertised channel, while advertised
        self.advertised = {}        # channel id -> channel, every one ever advertised
        self.received = {}          # topic -> (channel, payload) of its first message
        self.rejections = []        # the server's status messages naming an unknown channel
        self.server_info = None

    async def run_until(self, done, deadline: float):
        while not done(self):
            frame = await asyncio.wait_for(self.ws.recv(), deadline - time.monotonic())
            if isinstance(frame, str):
                await self._on_operation(json.loads(frame))
            elif frame[0] == MESSAGE_DATA:
                subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                assert log_time > 0
                channel = self.channels.get(subscription)   # subscription id == channel id
                if channel is not None:
                    self.received.setdefault(channel["topic"], (channel, frame[13:]))

    async def _on_operation(self, op: dict):
        if op["op"] == "serverInfo":
            self.server_info = op
        elif op["op"] == "advertise":
            new = [c for c in op["channels"] if self.wanted is None or c["topic"] in self.wanted]
            self.channels.update((c["id"], c) for c in new)
            self.advertised.update((c["id"], c) for c in new)
            if new:
                await self.ws.send(json.dumps({"op": "subscribe",
                                               "subscriptions": [{"id": c["id"], "channelId": c["id"]} for c in new]}))
        elif op["op"] == "unadvertise":
            for channel_id in op["channelIds"]:
                self.channels.pop(channel_id, None)
        elif op["op"] == "status" and "unknown channel" in op.get("message", "").lower():
            self.rejections.append(op["message"])


async def connect(url: str, deadline: float, subprotocols=SUBPROTOCOLS):
    while True:   # the server may still be starting
        try:
            ws = await websockets.connect(url, subprotocols=list(subprotocols), close_timeout=1.0)
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)
            continue
        assert ws.subprotocol in subprotocols
        return ws
