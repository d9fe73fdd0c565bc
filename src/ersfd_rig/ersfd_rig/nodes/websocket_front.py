"""A WebSocket front that lets every Foxglove client reach the foxglove-sdk server.

foxglove-sdk (0.30) accepts only the subprotocol ``foxglove.sdk.v1`` and answers HTTP 400 to a
client offering ``foxglove.websocket.v1``: the same protocol under its older name, which Lichtblick
releases before their sdk.v1 support and every client built on ``@foxglove/ws-protocol`` still
send. The SDK has no option for other names, so this front listens on the public address, accepts
either name (:data:`SUBPROTOCOLS`), and relays every frame, text
(JSON operations) or binary (message data, client publish), unchanged in both directions to the SDK
server on a loopback port of its own, connected as ``foxglove.sdk.v1``. One upstream connection
per client keeps the SDK's per-client state (subscriptions, channel table) as it would be.

ROS-free: it runs an asyncio loop in a thread of its own; :meth:`WebSocketFront.stop` ends it and
every relayed connection.
"""
from __future__ import annotations

import asyncio
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

SDK_SUBPROTOCOL = "foxglove.sdk.v1"
LEGACY_SUBPROTOCOL = "foxglove.websocket.v1"
SUBPROTOCOLS = (SDK_SUBPROTOCOL, LEGACY_SUBPROTOCOL)
"""Accepted from clients, in this order of preference."""
START_TIMEOUT = 10.0   # s (wall) for the front's socket to be bound


class WebSocketFront:
    """Listen on ``host:port`` (0: any free port; :attr:`port` is the bound one) and relay each
    client to the SDK server at ``ws://127.0.0.1:upstream_port``."""

    def __init__(self, host: str, port: int, upstream_port: int, upstream_host: str = "127.0.0.1"):
        self.upstream = f"ws://{upstream_host}:{upstream_port}"
        self.port: int | None = None
        self.connections = 0          # clients relayed so far
        self._loop = asyncio.new_event_loop()
        self._stopped: asyncio.Future | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(host, port), name="websocket-front", daemon=True)
        self._thread.start()
        if not self._ready.wait(START_TIMEOUT):
            raise RuntimeError(f"the WebSocket front on {host}:{port} did not start in {START_TIMEOUT:g} s")
        if self._error is not None:
            raise self._error

    def _run(self, host: str, port: int) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._serve(host, port))
        finally:
            self._loop.close()

    async def _serve(self, host: str, port: int) -> None:
        self._stopped = self._loop.create_future()
        try:
            server = await serve(self._relay, host, port, subprotocols=list(SUBPROTOCOLS),
                                 compression=None, max_size=None, ping_interval=None)
        except OSError as exc:
            self._error = exc
            self._ready.set()
            return
        self.port = server.sockets[0].getsockname()[1]
        self._ready.set()
        await self._stopped
        server.close()   # and every connection it accepted
        await server.wait_closed()

    async def _relay(self, client) -> None:
        self.connections += 1
        try:
            async with connect(self.upstream, subprotocols=[SDK_SUBPROTOCOL], compression=None,
                               max_size=None, ping_interval=None) as sdk:
                await _pipe_both(client, sdk)
        except (OSError, ConnectionClosed):
            pass   # either side went away: the other is closed by the context managers

    def stop(self) -> None:
        """Close the listening socket and every relayed connection; wait for the thread."""
        if self._thread.is_alive() and self._stopped is not None:
            self._loop.call_soon_threadsafe(lambda: self._stopped.done() or self._stopped.set_result(None))
            self._thread.join(timeout=5.0)


async def _pipe(source, sink) -> None:
    async for frame in source:   # str (text) or bytes (binary): sent as the same kind
        await sink.send(frame)


async def _pipe_both(client, sdk) -> None:
    """Relay until either side closes; then close the other."""
    tasks = [asyncio.ensure_future(_pipe(client, sdk)), asyncio.ensure_future(_pipe(sdk, client))]
    done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    for task in pending:
        task.cancel()
    await asyncio.gather(*pending, return_exceptions=True)
    for task in done:
        if task.exception() is not None and not isinstance(task.exception(), ConnectionClosed):
            raise task.exception()
    await client.close()
    await sdk.close()
