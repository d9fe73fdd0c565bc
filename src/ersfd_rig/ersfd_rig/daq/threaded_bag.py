"""A BagWriter driven from its own thread through a bounded queue, so an import uses both cores.

The importer's main thread reads, converts and serializes; this thread adds the messages to the
MCAP chunks, compresses them (zstd releases the GIL), checksums and writes them. The queue is
bounded (``depth`` messages), so a slow disk slows the reader instead of filling memory. An
error in the writer thread is raised in the caller at its next ``write`` or at ``close``.
"""
from __future__ import annotations

import queue
import threading
import time

DEFAULT_DEPTH = 256   # messages (a 20 ms block of 8 channels at 50 kHz is about 64 KB)
_STOP = object()


class ThreadedBag:
    """``write`` / ``close`` of a :class:`~ersfd_rig.recording.writer.BagWriter`, done by a worker thread."""

    def __init__(self, bag, depth: int = DEFAULT_DEPTH):
        self.bag = bag
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self.cpu_seconds = 0.0   # the writer thread's own CPU time, s
        self._thread = threading.Thread(target=self._run, name="import-bag-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        start = time.thread_time()
        while True:
            item = self._queue.get()
            if item is _STOP:
                self.cpu_seconds = time.thread_time() - start
                return
            if self._error is None:
                try:
                    self.bag.write(*item)
                except BaseException as exc:   # handed to the caller; keep draining so it never blocks
                    self._error = exc

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        self._raise()
        self._queue.put((topic, data, log_time, publish_time))

    def close(self):
        """Write what is queued, then finalize the bag (its metadata)."""
        self._queue.put(_STOP)
        self._thread.join()
        metadata = self.bag.close()
        self._raise()
        return metadata
