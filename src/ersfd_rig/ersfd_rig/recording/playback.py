"""Replay timing, without ROS: when each recorded message goes out, and the bag clock.

Messages are released at ``wall_start + (log_time - bag_start) / rate`` (``ros2 bag play``
schedules on the receive time, ``log_time``). ``bag_start`` is the first message's log time
plus ``start_offset``. Between messages, if a clock sink is given, the current bag time
``bag_start + (now - wall_start) * rate`` is emitted every ``clock_period`` (wall s), as
``ros2 bag play --clock`` publishes ``/clock``. With ``loop`` the messages restart from the
beginning when they run out and the clock jumps back, as ``ros2 bag play --loop`` does.

Deadlines are absolute, so a late wake-up delays that one message and never the ones after it;
how late the worst one went out is kept (``max_lateness``), as the replay's own timing record.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Iterable

from .errors import RecordingError
from .reader import RawMessage

DEFAULT_CLOCK_HZ = 40.0
"""Hz: ``ros2 bag play --clock``'s default rate of the bag clock."""


class PlaybackOptionError(RecordingError):
    """A replay option out of range: ``option`` (as :func:`check_options` names it), ``value``
    and ``allowed`` (the range with its unit), so a caller can name it as its own option."""

    def __init__(self, option: str, value, allowed: str):
        self.option, self.value, self.allowed = option, value, allowed
        super().__init__(f"{option} = {value}; must be {allowed}")


def check_options(rate: float = 1.0, start_offset: float = 0.0, clock_hz: float | None = None) -> None:
    """Raise :class:`PlaybackOptionError` for the first option out of range: ``rate`` (speed
    factor, > 0), ``start_offset`` (s, >= 0), ``clock_hz`` (Hz, > 0, or None: no clock)."""
    if not rate > 0:
        raise PlaybackOptionError("rate", rate, "> 0")
    if not start_offset >= 0:
        raise PlaybackOptionError("start_offset", start_offset, ">= 0 s")
    if clock_hz is not None and not clock_hz > 0:
        raise PlaybackOptionError("clock_hz", clock_hz, "> 0 Hz")


@dataclass
class PlaybackStats:
    """Messages published, loops completed, the wall time taken (s) and the most any message was
    released after its deadline (s, wall; 0 when every one went out on time)."""

    published: int = 0
    loops: int = 0
    wall_time: float = 0.0
    max_lateness: float = 0.0


def play_messages(messages: Callable[[], Iterable[RawMessage]], publish: Callable[[RawMessage], None], *,
                  rate: float = 1.0, start_offset: float = 0.0, loop: bool = False,
                  clock: Callable[[int], None] | None = None, clock_period: float = 0.025,
                  should_stop: Callable[[], bool] = lambda: False,
                  now: Callable[[], int] = time.monotonic_ns,
                  sleep: Callable[[float], None] = time.sleep) -> PlaybackStats:
    """Publish ``messages()`` (log-time ordered; called again for each loop) on schedule.

    :param rate: playback speed factor (> 0); 2 plays twice as fast.
    :param start_offset: skip the first ``start_offset`` s of the recording (>= 0).
    :param clock: receives the bag time (ns since the epoch) every ``clock_period`` s (> 0).
    """
    check_options(rate=rate, start_offset=start_offset)
    if clock is not None and not clock_period > 0:
        raise PlaybackOptionError("clock_period", clock_period, "> 0 s")
    stats = PlaybackStats()
    offset_ns = int(round(start_offset * 1e9))
    wall_begin = now()
    next_clock = wall_begin
    bag_start = wall_start = 0

    def wait_until(target: int) -> bool:
        nonlocal next_clock
        while True:
            if should_stop():
                return False
            current = now()
            if clock is not None and current >= next_clock:
                clock(bag_start + int((current - wall_start) * rate))
                next_clock = current + int(clock_period * 1e9)
            if current >= target:
                stats.max_lateness = max(stats.max_lateness, (current - target) / 1e9)
                return True
            wake = target if clock is None else min(target, next_clock)
            sleep(max(0.0, (wake - current) / 1e9))

    while True:
        started = False
        published_before = stats.published
        for message in messages():
            if not started:
                started = True
                bag_start, wall_start = message.log_time + offset_ns, now()
            if message.log_time < bag_start:
                continue
            if not wait_until(wall_start + int((message.log_time - bag_start) / rate)):
                stats.wall_time = (now() - wall_begin) / 1e9
                return stats
            publish(message)
            stats.published += 1
        if stats.published == published_before:
            if started and offset_ns:
                raise RecordingError(f"start offset {start_offset} s skips every message")
            break
        if not loop:
            break
        stats.loops += 1
    stats.wall_time = (now() - wall_begin) / 1e9
    return stats
