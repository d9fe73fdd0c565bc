"""Streaming statistics of a channel that find its bad samples: NaN/Inf and saturation at a rail.

:class:`ChannelStats` takes a channel chunk by chunk (the importer's first pass) and keeps, in
O(1) memory: the number of samples, the finite ones' sum (for the mean), min and max, the
non-finite samples (count, first index), and the samples stuck at a rail. A rail is found two
ways: samples outside the map's ``saturation`` range [V], or, without one, runs of at least
``RAIL_RUN`` identical consecutive samples at the channel's extreme value (a clipped amplifier or
ADC sits exactly at its limit, while a sampled sine touches its peak for a sample or two).
:class:`HoldRepair` replaces non-finite samples by the last finite one before them (the first
finite one for a leading run), so no sample is dropped and the analysis gets finite numbers;
each repaired sample is counted as a defect.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RAIL_RUN = 8   # identical consecutive samples at the extreme that count as clipped


@dataclass
class Defect:
    """A counted defect of one channel: ``kind`` (non_finite, saturated), samples, first time [s]."""

    channel: str
    kind: str
    samples: int
    first_time: float
    detail: str = ""

    def to_dict(self) -> dict:
        return {"channel": self.channel, "kind": self.kind, "samples": self.samples,
                "first_time_s": self.first_time, "detail": self.detail}

    def text(self) -> str:
        return (f"{self.channel}: {self.samples} {self.kind.replace('_', '-')} sample(s), first at "
                f"t = {self.first_time:.4f} s{'; ' + self.detail if self.detail else ''}")


class _ExtremeRuns:
    """Samples in runs of >= RAIL_RUN equal values at the running extreme (the max of sign * v)."""

    def __init__(self, sign: float):
        self.sign = sign
        self.value = -np.inf
        self.count = 0
        self.first = -1
        self._open = 0   # length of the run at the extreme that ended the previous chunk

    def feed(self, v: np.ndarray, offset: int) -> None:
        x = self.sign * v
        top = float(np.max(x))
        if top > self.value:
            self.value, self.count, self.first, self._open = top, 0, -1, 0
        at = np.flatnonzero(x == self.value)
        if at.size == 0:
            self._open = 0
            return
        breaks = np.flatnonzero(np.diff(at) != 1) + 1
        for s, e in zip(np.concatenate(([0], breaks)), np.concatenate((breaks, [at.size]))):
            begin, length, carried = int(at[s]), int(e - s), 0
            if begin == 0 and self._open:
                carried = self._open
            total = length + carried
            if total >= RAIL_RUN:
                self.count += length if carried >= RAIL_RUN else total
                if self.first < 0:
                    self.first = offset + begin - carried
        last_run = int(at.size - (breaks[-1] if breaks.size else 0))
        ends_open = at[-1] == x.size - 1
        continued = ends_open and last_run == x.size and self._open
        self._open = (last_run + (self._open if continued else 0)) if ends_open else 0


class ChannelStats:
    """Pass-one statistics of one channel (module docstring)."""

    def __init__(self, name: str, saturation: tuple[float, float] | None = None):
        self.name = name
        self.saturation = saturation
        self.n = 0
        self.finite = 0
        self.total = 0.0
        self.low, self.high = np.inf, -np.inf
        self.non_finite_first = -1
        self.outside = 0
        self.outside_first = -1
        self._runs = (_ExtremeRuns(1.0), _ExtremeRuns(-1.0))

    def feed(self, v: np.ndarray) -> None:
        ok = np.isfinite(v)
        good = v if ok.all() else v[ok]
        if good.size < v.size and self.non_finite_first < 0:
            self.non_finite_first = self.n + int(np.argmin(ok))
        if good.size:
            self.total += float(np.sum(good))
            self.low, self.high = min(self.low, float(good.min())), max(self.high, float(good.max()))
            if self.saturation is not None:
                out = (good <= self.saturation[0]) | (good >= self.saturation[1])
                if out.any():
                    if self.outside_first < 0:
                        self.outside_first = self.n + int(np.flatnonzero(ok)[np.argmax(out)])
                    self.outside += int(out.sum())
            elif ok.all():
                for runs in self._runs:
                    runs.feed(v, self.n)
        self.finite += good.size
        self.n += v.size

    @property
    def mean(self) -> float:
        return self.total / self.finite if self.finite else float("nan")

    def defects(self, t0: float, sample_rate: float) -> list[Defect]:
        """The counted defects (non-finite, saturated) with their first times."""
        out = []
        if self.finite < self.n:
            out.append(Defect(self.name, "non_finite", self.n - self.finite, t0 + self.non_finite_first / sample_rate,
                              "replaced by the last finite sample before each"))
        if self.outside:
            out.append(Defect(self.name, "saturated", self.outside, t0 + self.outside_first / sample_rate,
                              f"outside the linear range {list(self.saturation)} V"))
        for runs, label in zip(self._runs, ("high", "low")):
            if runs.count:
                out.append(Defect(self.name, "saturated", runs.count, t0 + runs.first / sample_rate,
                                  f"clipped at the {label} rail {runs.sign * runs.value:.6g}"))
        return out


class HoldRepair:
    """Non-finite samples -> the last finite sample before them (carried across chunks)."""

    def __init__(self, first_finite: float = 0.0):
        self._last = first_finite

    def feed(self, v: np.ndarray) -> np.ndarray:
        ok = np.isfinite(v)
        if ok.all():
            if v.size:
                self._last = float(v[-1])
            return v
        idx = np.where(ok, np.arange(v.size), -1)
        np.maximum.accumulate(idx, out=idx)
        out = np.where(idx >= 0, v[np.maximum(idx, 0)], self._last)
        self._last = float(out[-1])
        return out
