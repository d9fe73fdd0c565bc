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
HISTORY_PIECES = 256               # arrays the waveform history holds before it joins them into one
FORCE_SAMPLES = 2 ** 13            # force samples kept at most (164 s at the simulator's 50 Hz: a run-up whole)


@dataclass
class History:
    """Decimated waveforms, speeds and force samples of the whole run (for figures), bounded: at
    most ``max_samples`` waveform samples and ``max_forces`` force samples, halved when full
    (module docstring). ``waveform_stride`` / ``force_stride``: the extra decimation so far."""

    t: list = field(default_factory=list)        # arrays of sample times, s
    speed: list = field(default_factory=list)    # arrays of omega, rad/s
    x: list = field(default_factory=list)        # arrays (n_channels, k), m
    forces: list = field(default_factory=list)   # ForceSample
    max_samples: int = HISTORY_SAMPLES
    max_forces: int = FORCE_SAMPLES
    waveform_stride: int = 1
    force_stride: int = 1
    _held: int = 0
    _forces_seen: int = 0

    def waveforms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t (n,) s, omega (n,) rad/s, displacements (n_channels, n) m)."""
        if not self.t:
            return np.zeros(0), np.zeros(0), np.zeros((0, 0))
        return np.concatenate(self.t), np.concatenate(self.speed), np.concatenate(self.x, axis=1)

    def keep_waveforms(self, t: np.ndarray, speed: np.ndarray, x: np.ndarray) -> None:
        """Add kept samples; halve the history if it is full."""
        self.t.append(t)
        self.speed.append(speed)
        self.x.append(x)
        self._held += t.size
        if self._held > self.max_samples:
            t, w, x = self.waveforms()
            self.t, self.speed, self.x = [t[::2].copy()], [w[::2].copy()], [x[:, ::2].copy()]
            self._held = self.t[0].size
            self.waveform_stride *= 2
        elif len(self.t) > HISTORY_PIECES:   # a few samples per block: the arrays' own overhead would outgrow the data
            t, w, x = self.waveforms()
            self.t, self.speed, self.x = [t], [w], [x]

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
