"""SIGINT and SIGTERM as a request to stop that a node's main thread carries out (docs/design.md, Faults)."""
from __future__ import annotations

import os
import signal
import threading


class ShutdownSignals:
    """SIGINT and SIGTERM as a request to stop, which the main thread carries out itself.

    rclpy's own handlers shut the context down from a thread of their own (its deferred
    signal handler) while the executor may be waiting on, or taking from, the node's entities
    in the main thread. That race can fail a ``take_message`` ("Unable to convert call
    argument") and crash a node stopped by SIGINT (SIGSEGV).
    Here rclpy installs none (``SignalHandlerOptions.NO``): Python's handler writes the signal
    to a pipe (``signal.set_wakeup_fd``) from whichever thread the kernel chose, a watcher
    thread reads it, sets :attr:`requested` and triggers a guard condition of the node, which
    ends the executor's wait; :meth:`spin` then returns, and the caller destroys the node and
    shuts the context down in order. No KeyboardInterrupt is raised anywhere (inside a numba
    kernel one surfaced as a SystemError). Create it in the main thread, before rclpy.init.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = threading.Event()
        self._guard = None
        read_end, write_end = os.pipe()
        os.set_blocking(write_end, False)   # required by set_wakeup_fd
        for signum in self.SIGNALS:
            signal.signal(signum, lambda *_: None)
        signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, args=(read_end,), name="shutdown-signals", daemon=True).start()

    def attach(self, node) -> None:
        """Wake the executor that spins ``node`` when a signal comes (also one already come)."""
        self._guard = node.create_guard_condition(lambda: None)
        if self.requested.is_set():
            self._guard.trigger()

    def spin(self, executor, poll: float | None = None) -> None:
        """Spin ``executor`` until a signal was requested; with ``poll`` [s], look every ``poll``
        seconds instead of being woken (an executor without guard conditions: rclpy's EventsExecutor)."""
        while not self.requested.is_set():
            if poll is None:
                executor.spin_once()
            else:
                executor.spin_once(timeout_sec=poll)

    def _watch(self, read_end: int) -> None:
        os.read(read_end, 1)
        self.requested.set()
        guard = self._guard   # read after the flag: attach() sees the flag or this sees the guard
        if guard is not None:
            guard.trigger()
