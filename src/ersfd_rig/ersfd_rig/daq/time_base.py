"""The import's time base: the time column's checks and the one sample rate of the file.

A DAQ file may state its rate per channel, in a time column, or not at all (then the map must);
these must agree within :data:`RATE_TOLERANCE` or the import is refused, because a second rate
would silently stretch every speed and frequency of the recording. The time column is checked
chunk by chunk (strictly increasing, no gaps longer than :data:`GAP_FACTOR` nominal steps) so a
file of any size is checked in bounded memory. Units: s, Hz.
"""
from __future__ import annotations

import numpy as np

from .source import DaqError, DaqSource

GAP_FACTOR = 1.5            # a time step this many nominal steps long is a gap
RATE_TOLERANCE = 1e-3       # relative: rates that differ by more are different rates


class TimeCheck:
    """The time column, chunk by chunk: strictly increasing, no gaps, at the nominal rate."""

    def __init__(self, name: str):
        self.name = name
        self.first: float | None = None
        self.last: float | None = None
        self.n = 0
        self.problems: list[str] = []
        self._diffs: list[float] = []

    def feed(self, t: np.ndarray) -> None:
        joined = t if self.last is None else np.concatenate(([self.last], t))
        d = np.diff(joined)
        if self.first is None:
            self.first = float(t[0])
        back = np.flatnonzero(~(d > 0))
        if back.size and not self.problems:
            i = back[0]
            row = self.n + i + (0 if self.last is None else -1) + 1
            self.problems.append(f"time channel {self.name!r} goes backwards (or repeats) at sample {row}: "
                                 f"{joined[i]:.9g} s -> {joined[i + 1]:.9g} s")
        if len(self._diffs) < 1000:
            self._diffs.extend(d[:1000].tolist())
        self._check_gaps(d, joined)
        self.last = float(t[-1])
        self.n += t.size

    def _check_gaps(self, d, joined) -> None:
        if len(self._diffs) < 3 or self.problems:
            return
        step = float(np.median(self._diffs))
        gap = np.flatnonzero(d > GAP_FACTOR * step)
        if gap.size:
            i = gap[0]
            self.problems.append(f"time channel {self.name!r} has a gap of {d[i]:.6g} s (nominal step {step:.6g} s) "
                                 f"after t = {joined[i]:.9g} s ({gap.size} gap(s) in that chunk)")

    def rate(self) -> float:
        return (self.n - 1) / (self.last - self.first)


def file_rate(source: DaqSource, names: list[str]) -> tuple[float | None, float | None, int | None]:
    """(sample rate the file gives, start time, length): all channels must agree (names both)."""
    infos = [source.info(n) for n in names]
    rated = [i for i in infos if i.sample_rate]
    for a in rated[1:]:
        if abs(a.sample_rate - rated[0].sample_rate) > RATE_TOLERANCE * rated[0].sample_rate:
            raise DaqError(f"channels at different rates: {rated[0].name!r} at {rated[0].sample_rate:g} Hz, "
                           f"{a.name!r} at {a.sample_rate:g} Hz; resample them to one rate before importing")
    sized = [i for i in infos if i.length is not None]
    for a in sized[1:]:
        if a.length != sized[0].length:
            raise DaqError(f"channels of different lengths: {sized[0].name!r} has {sized[0].length} samples, "
                           f"{a.name!r} {a.length}; a different rate or a cut recording")
    starts = [i.start_time for i in infos if i.start_time is not None]
    return (rated[0].sample_rate if rated else None, starts[0] if starts else None,
            sized[0].length if sized else None)


def sample_rate(channel_map, file_rate, timing, source) -> float:
    rate = channel_map.sample_rate or file_rate
    time_rate = timing.rate() if timing is not None and timing.n > 1 else None
    if rate is None and time_rate is None:
        raise DaqError(f"{source.path.name}: no sample rate: the file gives none; set sample_rate [Hz] or time "
                       f"(a time channel) in the map")
    if channel_map.sample_rate and file_rate and abs(file_rate - channel_map.sample_rate) > RATE_TOLERANCE * file_rate:
        raise DaqError(f"sample rates differ: the map's sample_rate {channel_map.sample_rate:g} Hz, "
                       f"the file's {file_rate:g} Hz")
    if rate and time_rate and abs(time_rate - rate) > RATE_TOLERANCE * rate:
        raise DaqError(f"sample rates differ: time channel {channel_map.time!r} at {time_rate:g} Hz, "
                       f"{'the map' if channel_map.sample_rate else 'the file'} says {rate:g} Hz")
    return float(rate or time_rate)
