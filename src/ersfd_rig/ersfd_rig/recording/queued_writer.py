"""A :class:`BagWriter` fed through a queue and drained by its own thread.

Subscription callbacks must return at once, or the middleware's history overflows and drops
messages. They only call :meth:`QueuedBagWriter.enqueue` (an unbounded, lock-free put); the
writer thread does the serializing, compression and disk I/O. Topic creation goes through
the same queue, so a topic is always created before its first message is written. Nothing is
ever dropped: the queue grows if the disk falls behind (``backlog`` and ``max_backlog`` show it).
"""
from __future__ import annotations

import queue
import threading
from dataclasses import dataclass

from .definitions import MessageDefinition
from .errors import RecordingError
from .metadata import BagMetadata, TopicMetadata
from .writer import DEFAULT_CHUNK_INTERVAL, BagWriter

_STOP = object()


@dataclass(frozen=True)
class _Message:
    topic: str
    data: bytes
    log_time: int
    publish_time: int


class QueuedBagWriter:
    """Thread-safe front of a :class:`BagWriter`; ``close()`` drains the queue and finalizes."""

    def __init__(self, bag: BagWriter, poll_interval: float = DEFAULT_CHUNK_INTERVAL / 4, on_written=None):
        """``on_written(written, idle)``, if given, runs in the writer thread after each message
        written: ``written`` messages so far, ``idle`` True when nothing more is queued."""
        self.bag = bag
        self._on_written = on_written
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._poll_interval = poll_interval
        self._error: BaseException | None = None
        self._count_lock = threading.Lock()
        self.enqueued = 0
        self.written = 0
        self.max_backlog = 0
        self._thread = threading.Thread(target=self._run, name="bag-writer", daemon=True)
        self._closed = False
        self._thread.start()

    @property
    def backlog(self) -> int:
        """Messages received but not yet written."""
        return self.enqueued - self.written

    def create_topic(self, topic: TopicMetadata, definition: MessageDefinition) -> None:
        self._queue.put((topic, definition))

    def enqueue(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Hand one message to the writer thread (called from subscription callbacks)."""
        with self._count_lock:
            self.enqueued += 1
        self._queue.put(_Message(topic, data, log_time, publish_time))

    def _run(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=self._poll_interval)
            except queue.Empty:
                self._guarded(self.bag.flush_if_stale)
                continue
            if item is _STOP:
                return
            if isinstance(item, _Message):
                self._guarded(self.bag.write, item.topic, item.data, item.log_time, item.publish_time)
                self.written += 1
                self.max_backlog = max(self.max_backlog, self.enqueued - self.written)
                if self._on_written is not None:
                    self._on_written(self.written, self._queue.empty())
            else:
                self._guarded(self.bag.create_topic, *item)

    def _guarded(self, func, *args) -> None:
        if self._error is not None:
            return
        try:
            func(*args)
        except BaseException as exc:  # keep draining so close() returns; close() re-raises
            self._error = exc

    def close(self) -> BagMetadata:
        """Write everything queued, finalize the bag and return its metadata."""
        if not self._closed:
            self._closed = True
            self._queue.put(_STOP)
            self._thread.join()
        metadata = self.bag.close()
        if self._error is not None:
            raise RecordingError(f"{self.bag.uri}: writing failed: {self._error}") from self._error
        return metadata
