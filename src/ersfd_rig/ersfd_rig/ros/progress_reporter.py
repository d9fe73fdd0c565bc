"""A required consumer's side of the back-pressure (:mod:`ersfd_rig.pacing.back_pressure`): its
progress on ``probe_progress``."""
from __future__ import annotations

import threading
import time

from ersfd_msgs.msg import ConsumerProgress

from .message_fields import time_msg
from .qos_profiles import PROGRESS_QOS

PROGRESS_HEARTBEAT = 0.5
"""s (wall): a consumer repeats its latest report this often even without progress, so no report
lost on the way can leave a producer waiting."""

PROGRESS_PERIOD = 0.01
"""s (wall): a consumer reports its progress at most this often while it takes blocks; what a
burst leaves unreported goes out with :meth:`ProgressReporter.flush` at the burst's end."""

PROGRESS_TICK = 0.1
"""s (wall): period of the reporter's timer (announcement, heartbeat, a report left pending).
Its only timer, and a slow one: each wake-up costs a wait-set rebuild in Python, so timers at
100 Hz would be most of an idle node's CPU."""


class ProgressReporter:
    """A required consumer's side of the back-pressure: call :meth:`taken` with each probe
    block's sequence and :meth:`flush` when a burst of them ends; the progress goes out on
    ``probe_progress`` at most every PROGRESS_PERIOD during a burst and at once at its end.
    Before the first block it announces itself (next sequence 0) once the watched probes
    ``subscription`` has matched a publisher, so a producer waiting for it starts only when its
    blocks reach it. Thread-safe: the recorder reports from its writer thread."""

    def __init__(self, node, consumer: str, subscription=None):
        self._msg = ConsumerProgress(consumer=consumer)
        self._publisher = node.create_publisher(ConsumerProgress, "probe_progress", PROGRESS_QOS)
        self.subscription = subscription   # the probes subscription (set later by a recorder)
        self._lock = threading.Lock()
        self._announced = False
        self._dirty = False
        self._last = 0.0
        node.create_timer(PROGRESS_TICK, self._tick)

    def taken(self, sequence: int) -> None:
        with self._lock:
            msg = self._msg
            msg.next_sequence = max(msg.next_sequence, int(sequence) + 1)
            msg.blocks_taken += 1
            self._dirty = self._announced = True
            if time.monotonic() - self._last >= PROGRESS_PERIOD:
                self._publish()

    def flush(self) -> None:
        """Report what :meth:`taken` left unreported (call at the end of a burst of blocks)."""
        with self._lock:
            if self._dirty:
                self._publish()

    def _tick(self) -> None:
        with self._lock:
            if not self._announced and self.subscription is not None and self.subscription.get_publisher_count() > 0:
                self._announced = True
                self._dirty = True
            if self._announced and (self._dirty or time.monotonic() - self._last >= PROGRESS_HEARTBEAT):
                self._publish()

    def _publish(self) -> None:
        self._dirty = False
        self._last = time.monotonic()
        self._msg.stamp = time_msg(time.time_ns())
        self._publisher.publish(self._msg)
