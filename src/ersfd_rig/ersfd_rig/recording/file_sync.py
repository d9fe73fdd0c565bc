"""fsync of a file being written, on a thread of its own, so a slow disk does not hold the writer.

The recorder counts a probe block as taken once its writer thread has written it, and the
simulator's back-pressure waits for that count. An ``fsync`` after every chunk on that thread
made every chunk wait for the disk, which at a fast run's data rate is also busy writing back
the chunks before it. :class:`BackgroundFsync` takes the ``fsync`` off the writer's path:
:meth:`request` (after a chunk is handed to the OS) returns at once, and the thread syncs the
file as soon as it can, once for all the chunks requested since its last sync. :meth:`close`
syncs once more on the caller's thread and stops the thread.

What it keeps: a chunk handed to the OS survives SIGKILL of the writer at once (the OS holds
it, as before); after a power loss the file holds every chunk up to the last one a finished
``fsync`` covered, so it may lack the chunks written while the last ``fsync`` ran. An
``fsync`` that fails is raised again from the next :meth:`request` or from :meth:`close`, as
:class:`~.errors.RecordingError` naming the file.
"""
from __future__ import annotations

import os
import threading

from .errors import RecordingError


class BackgroundFsync:
    """Syncs ``fd`` (of the file named ``name``) on a thread of its own when asked (module docstring).

    :param fsync: the sync function, ``os.fsync`` unless a test passes another.
    """

    def __init__(self, fd: int, name: str, fsync=None):
        self._fd, self._name, self._fsync = fd, str(name), fsync or os.fsync
        self._due = threading.Event()
        self._stopping = False
        self._failure: OSError | None = None
        self.syncs = 0   # fsyncs done by the thread
        self._thread = threading.Thread(target=self._run, name="bag-fsync", daemon=True)
        self._thread.start()

    def request(self) -> None:
        """Sync the file soon (everything handed to the OS so far); returns at once."""
        self._raise_failure()
        self._due.set()

    def close(self) -> None:
        """Stop the thread and sync once more on this thread; raise a failed sync."""
        if not self._stopping:
            self._stopping = True
            self._due.set()
            self._thread.join()
        self._raise_failure()
        try:
            self._fsync(self._fd)
        except OSError as exc:
            self._failure = exc
            self._raise_failure()

    def _run(self) -> None:
        while True:
            self._due.wait()
            self._due.clear()
            if self._stopping:
                return
            try:
                self._fsync(self._fd)
            except OSError as exc:   # kept for the writer, which decides
                self._failure = exc
                return
            self.syncs += 1

    def _raise_failure(self) -> None:
        if self._failure is not None:
            exc = self._failure
            raise RecordingError(f"{self._name}: fsync failed ({exc.strerror or exc})") from exc
