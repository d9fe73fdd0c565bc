"""Back-pressure between the producer of probe blocks and the consumers a run depends on (no ROS).

A virtual rig owns its clock, so it never has a reason to lose a sample: when a consumer falls
behind, the producer waits. Each required consumer reports the sequence after the last probe
block it has taken (``ersfd_msgs/ConsumerProgress`` on ``probe_progress``); the producer publishes
block ``s`` only when every required consumer has taken every block before ``s - window``. So at
most ``window`` blocks are in flight to each of them, fewer than any queue on the way holds (the
probes' reliable keep_last depth), and none can be overwritten: loss-free by construction, at
whatever real-time factor the slowest required consumer allows. Other subscribers are not
waited for (best effort).

:class:`ConsumerWindow` is the producer's side (thread-safe: the progress arrives in the
executor's thread, the producer waits in its own; the simulator node and the player use it); the
consumer's side is :class:`ersfd_rig.ros.progress_reporter.ProgressReporter`. :func:`probe_sequence`
reads a serialized ProbeBlock's ``sequence`` without deserializing it (the recorder and the player
hold CDR bytes).
"""
from __future__ import annotations

import struct
import threading
import time
from dataclasses import dataclass, field

DEFAULT_WINDOW_BLOCKS = 50
"""blocks: how far a producer may run ahead of the slowest required consumer, whatever their
length. Counted in blocks, not simulated seconds, so that with the simulator's blocks of about
20 ms wall it is about 1 s of wall time at any pace (a window of fixed simulated span would leave
only a couple of long blocks in flight at high pace and hold the rig back). Far below the probes'
queue depth (:data:`ersfd_rig.ros.qos_profiles.PROBE_QUEUE_DEPTH`). It also bounds the latency a
consumer that falls behind sees: about 1 s."""


def window_bytes(window: int, samples_per_channel: int, channels: int) -> int:
    """Bytes [B] of ``window`` ProbeBlocks of ``samples_per_channel`` samples on each of
    ``channels`` probes: their float64 arrays (displacements, and the shaft angle and speed per
    sample), which are all but a few hundred bytes of each message."""
    return int(window) * int(samples_per_channel) * (int(channels) + 2) * 8


def check_window(window) -> None:
    """ValueError unless ``window`` (blocks) is an integer >= 1."""
    if int(window) != window or window < 1:
        raise ValueError(f"window = {window!r} blocks; must be an integer >= 1")


@dataclass
class ConsumerState:
    """What the producer knows of one required consumer."""

    name: str
    next_sequence: int | None = None   # None: not heard from yet
    blocks_taken: int = 0
    waited: float = 0.0                # s (wall) the producer waited for this consumer


@dataclass
class ConsumerWindow:
    """The producer's gate: :meth:`wait_for` blocks until a block may go out.

    :param required: names of the consumers to wait for (empty: never wait).
    :param window: blocks, >= 1.
    """

    required: tuple[str, ...]
    window: int = DEFAULT_WINDOW_BLOCKS
    consumers: dict[str, ConsumerState] = field(init=False)

    def __post_init__(self):
        check_window(self.window)
        self.required = tuple(dict.fromkeys(r for r in self.required if r))
        self.consumers = {name: ConsumerState(name) for name in self.required}
        self._changed = threading.Condition()
        self._first: int | None = None   # the first sequence this producer sent

    def update(self, consumer: str, next_sequence: int, blocks_taken: int = 0) -> None:
        """A progress report: ``consumer`` has taken every block before ``next_sequence``."""
        state = self.consumers.get(consumer)
        if state is None:
            return
        with self._changed:
            if state.next_sequence is None or next_sequence > state.next_sequence:
                state.next_sequence = int(next_sequence)
            state.blocks_taken = max(state.blocks_taken, int(blocks_taken))
            self._changed.notify_all()

    def all_heard(self) -> bool:
        """Every required consumer has reported at least once."""
        return all(s.next_sequence is not None for s in self.consumers.values())

    def holding(self, sequence: int) -> str | None:
        """The required consumer that block ``sequence`` must wait for (the furthest behind), else None."""
        first = sequence if self._first is None else self._first
        behind = None
        for state in self.consumers.values():
            if state.next_sequence is None:
                return state.name
            if sequence - first >= self.window and state.next_sequence <= sequence - self.window:
                if behind is None or state.next_sequence < behind.next_sequence:
                    behind = state
        return None if behind is None else behind.name

    def wait_for(self, sequence: int, stop: threading.Event | None = None, poll: float = 0.1) -> str | None:
        """Block until ``sequence`` may be published (or ``stop`` is set); the consumer that held
        it back, or None if it did not wait. The waiting time is charged to that consumer."""
        held_by = None
        with self._changed:
            while True:
                name = self.holding(sequence)
                if name is None:
                    break
                held_by = name
                if stop is not None and stop.is_set():
                    break
                started = time.monotonic()
                self._changed.wait(poll)
                self.consumers[name].waited += time.monotonic() - started
            if self._first is None:
                self._first = sequence
        return held_by

    def most_waited_for(self) -> str:
        """The consumer the producer waited for longest ('' if it never waited)."""
        waits = [s for s in self.consumers.values() if s.waited > 0]
        return max(waits, key=lambda s: s.waited).name if waits else ""


_HEADER_FIXED = struct.Struct("<iII")   # stamp.sec, stamp.nanosec, frame_id length (with its NUL)


def probe_sequence(cdr: bytes) -> int:
    """``sequence`` of a serialized ersfd_msgs/ProbeBlock (CDR, little or big endian).

    Layout after the 4-byte encapsulation: Header (stamp sec int32, nanosec uint32, frame_id
    string = uint32 length + bytes), then ``uint64 sequence`` aligned to 8 bytes from the end of
    the encapsulation.
    """
    if len(cdr) < 4 + _HEADER_FIXED.size:
        raise ValueError(f"serialized ProbeBlock of {len(cdr)} B is too short")
    endian = "<" if cdr[1] & 1 else ">"
    (length,) = struct.unpack_from(endian + "I", cdr, 4 + 8)
    offset = 8 + 4 + length
    offset += -offset % 8
    if 4 + offset + 8 > len(cdr):
        raise ValueError(f"serialized ProbeBlock of {len(cdr)} B ends before its sequence")
    return struct.unpack_from(endian + "Q", cdr, 4 + offset)[0]
