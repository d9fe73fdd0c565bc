"""The time-domain record of a run for figures and the report: decimated waveforms and bearing
forces (:class:`History`) and the rub/contact statistics (:class:`ContactTally`,
:class:`ContactSummary`).

They live apart from :class:`~ersfd_rig.analysis.session.RunUpSession` because they hold the
whole run, spin-up included, while the session's speed-domain state restarts with each curve.
The history is bounded for runs of hours: when it holds ``max_samples`` waveform samples (or
``max_forces`` force samples) every other one is dropped and from then on half as many are kept,
so it always spans the whole run, at a resolution that halves each time it fills (a trend
recorder's compaction). The contact statistics are counted as the samples come, over all of them,
so the history's decimation never loses a rub event. Units: s, m, rad/s, N.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .samples import CONTACT_STATE_LABELS

HISTORY_SAMPLES = 2 ** 17          # waveform samples kept at most (131 s at 1 kHz before the first halving)
FORCE_SAMPLES = 2 ** 13            # force samples kept at most (164 s at the simulator's 50 Hz: a run-up whole)
_COMPACTION_CHUNK = 4096           # samples moved per step of an in-place halving (its only temporary)


@dataclass
class History:
    """Decimated waveforms, speeds and force samples of the whole run (for figures), bounded: at
    most ``max_samples`` waveform samples and ``max_forces`` force samples, halved when full
    (module docstring). ``waveform_stride`` / ``force_stride``: the extra decimation so far.

    The waveforms live in arrays of ``max_samples``, taken and written through (so resident) with
    the first samples and halved in place: the history's memory is the same from its first block
    to the end of an hours-long run, and a halving copies nothing the size of the history, which
    would leave the heap a hole of that size each time."""

    forces: list = field(default_factory=list)   # ForceSample
    max_samples: int = HISTORY_SAMPLES
    max_forces: int = FORCE_SAMPLES
    waveform_stride: int = 1
    force_stride: int = 1
    samples: int = 0                   # waveform samples held: the first ``samples`` of the arrays below
    _t: np.ndarray | None = field(default=None, repr=False, compare=False)       # (max_samples,) times, s
    _speed: np.ndarray | None = field(default=None, repr=False, compare=False)   # (max_samples,) omega, rad/s
    _x: np.ndarray | None = field(default=None, repr=False, compare=False)       # (n_channels, max_samples), m
    _forces_seen: int = 0

    def waveforms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t (n,) s, omega (n,) rad/s, displacements (n_channels, n) m): copies, so the history
        may go on halving in place."""
        if self._t is None:
            return np.zeros(0), np.zeros(0), np.zeros((0, 0))
        n = self.samples
        return self._t[:n].copy(), self._speed[:n].copy(), self._x[:, :n].copy()

    def keep_waveforms(self, t: np.ndarray, speed: np.ndarray, x: np.ndarray) -> None:
        """Add kept samples (taken at the present stride); halve the history first while they do
        not fit, dropping every other sample of the held and the new ones alike (one grid)."""
        if self._t is None:
            self._t, self._speed = np.full(self.max_samples, np.nan), np.full(self.max_samples, np.nan)
            self._x = np.full((x.shape[0], self.max_samples), np.nan)
        elif x.shape[0] != self._x.shape[0]:
            raise ValueError(f"History.keep_waveforms: x has {x.shape[0]} channels, the history {self._x.shape[0]}")
        while self.samples + t.size > self.max_samples:
            first = self.samples % 2          # the new samples' place on the halved grid
            self._halve()
            t, speed, x = t[first::2], speed[first::2], x[:, first::2]
        n, k = self.samples, t.size
        self._t[n:n + k], self._speed[n:n + k], self._x[:, n:n + k] = t, speed, x
        self.samples = n + k

    def _halve(self) -> None:
        for row in (self._t, self._speed, *self._x):
            _keep_even_in_place(row, self.samples)
        self.samples = (self.samples + 1) // 2
        self.waveform_stride *= 2

    def keep_force(self, sample) -> None:
        """Add a force sample if it is one the present decimation keeps; halve the list if full."""
        seen, self._forces_seen = self._forces_seen, self._forces_seen + 1
        if seen % self.force_stride:
            return
        self.forces.append(sample)
        if len(self.forces) > self.max_forces:
            self.forces = self.forces[::2]
            self.force_stride *= 2


class ContactTally:
    """Rub and contact statistics counted sample by sample (the history may drop samples)."""

    def __init__(self):
        self.samples = self.events = self.rub_samples = 0
        self._last_count, self._last_rub = 0, False
        self.first_event_time: float | None = None
        self.max_eccentricity_ratio: float | None = None
        self.max_rub_force = 0.0
        self.state_counts = np.zeros(len(CONTACT_STATE_LABELS), dtype=np.int64)

    def add(self, f) -> bool:
        """Count one ForceSample; True if a rub event begins with it (a rising edge of
        contact_event_count or of rub)."""
        event = f.contact_event_count > self._last_count or (f.rub and not self._last_rub)
        if event:
            self.events += 1
            self.first_event_time = f.t if self.first_event_time is None else self.first_event_time
        self._last_count, self._last_rub = max(self._last_count, f.contact_event_count), f.rub
        self.samples += 1
        self.rub_samples += bool(f.rub)
        ratio = f.eccentricity_ratio
        self.max_eccentricity_ratio = ratio if self.max_eccentricity_ratio is None else max(self.max_eccentricity_ratio, ratio)
        self.max_rub_force = max(self.max_rub_force, f.rub_force)
        if 0 <= f.contact_state < self.state_counts.size:
            self.state_counts[f.contact_state] += 1
        return event

    def summary(self) -> "ContactSummary":
        fractions = {name: float(self.state_counts[code] / self.samples) if self.samples else 0.0
                     for code, name in enumerate(CONTACT_STATE_LABELS)}
        return ContactSummary(samples=self.samples, events=max(self.events, self._last_count),
                              rub_samples=self.rub_samples, first_event_time=self.first_event_time,
                              max_eccentricity_ratio=self.max_eccentricity_ratio,
                              max_rub_force=self.max_rub_force, state_fractions=fractions)


@dataclass(frozen=True)
class ContactSummary:
    """Rub and ring-contact statistics over the force samples."""

    samples: int
    events: int                    # rub events (rising edges of contact_event_count or of rub)
    rub_samples: int
    first_event_time: float | None  # s
    max_eccentricity_ratio: float | None
    max_rub_force: float           # N
    state_fractions: dict          # contact state name -> fraction of samples

    def to_dict(self) -> dict:
        return {"samples": self.samples, "events": self.events, "rub_samples": self.rub_samples,
                "first_event_time_s": self.first_event_time,
                "max_eccentricity_ratio": self.max_eccentricity_ratio, "max_rub_force_n": self.max_rub_force,
                "state_fractions": dict(self.state_fractions)}


def _keep_even_in_place(a: np.ndarray, n: int) -> None:
    """``a[:ceil(n / 2)] = a[:n:2]`` for a 1-D array, in place and without a copy of it: chunk k
    writes [kB, (k+1)B) from [2kB, 2(k+1)B), which for k >= 1 lies wholly beyond what it writes and
    what the chunks before it wrote; only the first chunk overlaps its source and is copied."""
    half, step = (n + 1) // 2, _COMPACTION_CHUNK
    a[:min(step, half)] = a[:min(2 * step, n):2].copy()
    for start in range(step, half, step):
        stop = min(start + step, half)
        a[start:stop] = a[2 * start:2 * stop:2]
