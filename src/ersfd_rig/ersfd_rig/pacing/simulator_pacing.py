"""The simulator's pacing without ROS: block lengths, message cadences, the real-time pace.

The simulator integrates the rig block by block; these decide, with the wall clock passed in
(``clock``: seconds, monotonic), how long the next block is, which blocks carry the low-rate
messages, how long to wait before the next one and what factor was achieved:

- :func:`samples_per_block`: samples per channel of one ``block_duration`` (a whole number >= 2);
- :class:`BlockSizer`: with ``wall_period`` > 0 a block spans about that wall time at the pace the
  rig runs (an average of its last turns, at most the factor asked), in whole block_durations,
  1..``max_factor`` of them, and ends where the next fault changes the rig; so a fast run sends
  fewer, longer blocks (each message costs every subscriber a wake-up);
- :class:`Cadence`: /clock, RigState and BearingForces go out after the block ending at or after
  each period of simulated time (and, for RigState, at least every ``max_wall`` wall seconds, so a
  slow run still reports);
- :class:`RealTimePace`: simulated time runs at most ``factor`` times the wall clock; a simulator
  starved of CPU for more than ``max_lag`` runs on from where it is instead of bursting to catch
  up (which would flood the subscribers);
- :class:`AchievedRate`: simulated seconds per wall second over the last ``window``.
"""
from __future__ import annotations

import math
import time
from typing import Callable

MAX_LAG = 0.1
"""s (wall): further behind the pace than this, the pace restarts (no catch-up burst)."""
RATE_WINDOW = 1.0
"""s (wall): window of the achieved real-time factor."""
PACE_SMOOTHING = 0.2
"""weight of the latest turn in the pace estimate that sizes the blocks (exponential average)."""


def samples_per_block(sample_rate: float, block_duration: float) -> int:
    """Samples per channel in ``block_duration`` [s] at ``sample_rate`` [Hz]: a whole number >= 2,
    else ValueError naming both parameters."""
    n = sample_rate * block_duration
    if abs(n - round(n)) > 1e-6 * n or round(n) < 2:
        raise ValueError(f"parameters sample_rate = {sample_rate:g} Hz and block_duration = "
                         f"{block_duration:g} s must give a whole number (>= 2) of samples per block, got {n:g}")
    return int(round(n))


class Cadence:
    """Which blocks carry a low-rate message: the first block ending at or after ``period``
    [s, simulated] since the last one that did (every block when ``period`` <= one block), and
    any block ending ``max_wall`` [s, wall] or more after it (so a slow run still reports)."""

    def __init__(self, period: float, tolerance: float, max_wall: float = math.inf,
                 clock: Callable[[], float] = time.monotonic):
        self.period = period
        self._tolerance = tolerance   # s: half a sample, so float rounding of block end times never skips
        self._max_wall = max_wall
        self._clock = clock
        self._due = -math.inf
        self._last_wall = -math.inf

    def due(self, t: float) -> bool:
        """True if the block ending at simulated time ``t`` [s] (now) carries the message."""
        now = self._clock()
        if t < self._due - self._tolerance and now - self._last_wall < self._max_wall:
            return False
        self._due, self._last_wall = t + self.period, now
        return True


def block_factor(pace: float, wall_period: float, block_duration: float, max_factor: int) -> int:
    """Block_durations in a block that spans ``wall_period`` [s, wall] at ``pace`` simulated s per
    wall s (``math.inf``: the longest), whole and within 1..``max_factor``."""
    if math.isinf(pace):
        return max_factor
    return min(max(int(pace * wall_period / block_duration), 1), max_factor)


class BlockSizer:
    """Samples per channel of the next probe block (module docstring).

    :param block_samples: samples per channel of one block_duration (:func:`samples_per_block`).
    :param block_duration: s, simulated.
    :param max_factor: longest block, in block_durations (>= 1).
    :param wall_period: s (wall) one block should span; 0: always one block_duration.
    """

    def __init__(self, block_samples: int, block_duration: float, max_factor: int, wall_period: float = 0.0,
                 clock: Callable[[], float] = time.monotonic):
        self.block_samples = block_samples
        self.block_duration = block_duration
        self.max_factor = max_factor
        self.wall_period = wall_period
        self.pace = 0.0   # simulated s per wall s over the last turns (0: no turn yet)
        self._clock = clock
        self._last_turn: float | None = None

    def samples(self, factor: float, sim_time: float, next_change: Callable[[], float | None]) -> int:
        """The next block's samples per channel, at real-time factor ``factor`` (0: no bound) from
        ``sim_time`` [s]; ``next_change()`` is the simulated time [s] of the next fault change, or
        None (asked only when the block may be longer than one block_duration)."""
        if self.wall_period <= 0 or not self.pace:
            return self.block_samples
        pace = self.pace if factor <= 0 else min(self.pace, factor)
        k = block_factor(pace, self.wall_period, self.block_duration, self.max_factor)
        # a fault due inside the block ends it: it fires where it would with block_duration blocks
        due = next_change()
        if due is not None:
            k = min(k, max(1, math.ceil((due - sim_time) / self.block_duration - 1e-9)))
        return self.block_samples * k

    def longest(self, factor: float) -> int:
        """Samples per channel of the longest block :meth:`samples` makes at real-time factor
        ``factor`` (0: no bound), whatever pace the loop reaches."""
        if self.wall_period <= 0:
            return self.block_samples
        pace = factor if factor > 0 else math.inf
        return self.block_samples * block_factor(pace, self.wall_period, self.block_duration, self.max_factor)

    def turn_ended(self, simulated: float) -> None:
        """One turn of the loop (a block integrated, published, waited for) covered ``simulated``
        seconds: update the pace estimate from the wall time since the last turn ended."""
        now = self._clock()
        if self._last_turn is not None and now > self._last_turn:
            rate = simulated / (now - self._last_turn)
            self.pace = rate if not self.pace else (1 - PACE_SMOOTHING) * self.pace + PACE_SMOOTHING * rate
        self._last_turn = now


class RealTimePace:
    """Simulated time at most ``factor`` times the wall clock, from the last :meth:`restart`."""

    def __init__(self, sim_time: float = 0.0, max_lag: float = MAX_LAG, clock: Callable[[], float] = time.monotonic):
        self.max_lag = max_lag
        self.lag = 0.0   # s (wall) behind the pace after the last block (0 when ahead)
        self._clock = clock
        self.restart(sim_time)

    def restart(self, sim_time: float) -> None:
        """Pace from here: ``sim_time`` [s] now (after a change of factor, a wait for consumers)."""
        self._wall0, self._sim0 = self._clock(), sim_time

    def delay(self, sim_time: float, factor: float) -> float:
        """Wall seconds to wait before the block after ``sim_time`` [s] at ``factor`` (> 0; 0 or
        less: no bound, no wait). Further behind than ``max_lag``, the pace restarts here."""
        if factor <= 0:
            return 0.0
        delay = self._wall0 + (sim_time - self._sim0) / factor - self._clock()
        self.lag = max(0.0, -delay)
        if delay < -self.max_lag:   # starved: run on from here instead of flooding to catch up
            self.restart(sim_time)
        return max(delay, 0.0)


class AchievedRate:
    """Simulated seconds per wall second over the last ``window`` [s, wall]."""

    def __init__(self, window: float = RATE_WINDOW, clock: Callable[[], float] = time.monotonic):
        self.window = window
        self._clock = clock
        self._marks: list[tuple[float, float]] = []

    def update(self, sim_time: float) -> float:
        """Note ``sim_time`` [s] now; the factor achieved since the oldest mark within the window."""
        now = self._clock()
        marks = self._marks
        marks.append((now, sim_time))
        while len(marks) > 2 and now - marks[0][0] > self.window:
            marks.pop(0)
        (w0, s0), (w1, s1) = marks[0], marks[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0
