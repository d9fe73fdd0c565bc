"""Per-probe condition monitoring: overall and 1X levels, vibration zone, staleness.

What a machinery protection monitor (API 670) shows per proximity-probe channel, computed from
the probe blocks and the order tracker's revolutions:

- overall level S_pp [m pk-pk]: max - min of the channel's displacement over the blocks of the
  last ``window`` seconds of signal (simulated time; by default 0.1 s, at least one revolution
  above 600 r/min), the quantity ISO 7919 / ISO 20816 judge for shaft relative vibration;
- 1X level [m pk-pk] = 2 |V_1| and phase lag [rad] of the last completed revolution, with that
  revolution's mean speed [rad/s];
- zone A..D, API 670 alarm and diagnostic level from :mod:`~ersfd_rig.analysis.vibration_zones`,
  judged on the overall level at the present speed;
- stale: no block for ``stale_after`` seconds of wall time (the caller's clock);
- probe not OK (an API 670 monitor's transducer check, ERROR whatever the zone): the output
  voltage gap_voltage - sensitivity x mean(x) of the newest block outside the OK band, or a flat
  signal (pk-pk exactly 0) while the shaft turns: a stuck or disconnected probe. A channel with
  sensitivity 0 has no probe voltage (a displacement channel of an imported DAQ file): no band;
- reference lost: blocks without shaft speeds (keyphasor lost); the speed is then the last known.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .vibration_zones import Severity, ZoneLimits, classify

DEFAULT_LEVEL_WINDOW = 0.1   # s of signal over which the overall pk-pk is taken


@dataclass(frozen=True)
class ChannelStatus:
    """One channel's monitoring figures (units in the names; None: not known yet)."""

    name: str
    overall_pp: float | None          # m pk-pk
    amplitude_1x_pp: float | None     # m pk-pk
    phase_1x: float | None            # rad, lag behind the keyphasor, [0, 2 pi)
    speed: float | None               # rad/s, of the newest block
    severity: Severity | None         # None until a block arrived
    age: float | None                 # s (wall) since the newest block; None: never
    stale: bool
    fault: str = ""                   # why the probe itself is not OK ("" = OK)
    voltage: float | None = None      # V, output of the newest block (mean)
    reference_lost: bool = False      # the newest block had no shaft speeds (keyphasor lost)


class ProbeMonitor:
    """Follows the probe channels block by block; :meth:`status` judges them."""

    def __init__(self, channel_names: Sequence[str], limits: ZoneLimits, window: float = DEFAULT_LEVEL_WINDOW,
                 gap_voltages=None, sensitivities=None, ok_band: tuple[float, float] | None = None):
        """``gap_voltages`` [V], ``sensitivities`` [V/m] per channel and the OK band (lo, hi) [V]
        of the probe output enable the out-of-range check."""
        self.channel_names = tuple(channel_names)
        self._volts = None if gap_voltages is None else (np.asarray(gap_voltages, float),
                                                         np.asarray(sensitivities, float))
        self.ok_band = ok_band
        self._mean = None
        self._reference_lost = False
        if not (math.isfinite(window) and window > 0):
            raise ValueError(f"window: must be finite and > 0 s, got {window!r}")
        self.limits = limits
        self.window = float(window)
        self._blocks: deque = deque()   # (t_end s, max (C,), min (C,))
        self._speed: float | None = None
        self._wall: float | None = None
        self._vectors: np.ndarray | None = None   # (C,) complex 1X of the last revolution

    def feed_block(self, t0: float, sample_rate: float, displacements: np.ndarray, shaft_speeds: np.ndarray,
                   wall_time: float) -> None:
        """A block: ``displacements`` (C, n) m from ``t0`` s at ``sample_rate`` Hz, ``shaft_speeds``
        (n,) rad/s, received at ``wall_time`` s (the caller's monotonic clock)."""
        x = np.asarray(displacements, dtype=float)
        if x.ndim != 2 or x.shape[0] != len(self.channel_names) or x.shape[1] == 0:
            raise ValueError(f"displacements: need shape ({len(self.channel_names)}, n > 0), got {x.shape}")
        t_end = float(t0) + (x.shape[1] - 1) / float(sample_rate)
        self._blocks.append((t_end, x.max(axis=1), x.min(axis=1)))
        while self._blocks and self._blocks[0][0] <= t_end - self.window:
            self._blocks.popleft()
        speeds = np.asarray(shaft_speeds)
        self._reference_lost = speeds.size == 0
        if speeds.size:
            self._speed = float(speeds[-1])
        self._mean = x.mean(axis=1)
        self._wall = float(wall_time)

    def feed_revolution(self, vectors_1x: np.ndarray) -> None:
        """The complex 1X vectors (C,) [m, 0-peak] of the last completed revolution."""
        self._vectors = np.asarray(vectors_1x, dtype=complex)

    def overall_pp(self) -> np.ndarray | None:
        """(C,) overall pk-pk [m] over the window, or None before the first block."""
        if not self._blocks:
            return None
        highs = np.max([b[1] for b in self._blocks], axis=0)
        lows = np.min([b[2] for b in self._blocks], axis=0)
        return highs - lows

    def status(self, wall_time: float, stale_after: float) -> list[ChannelStatus]:
        """Every channel's figures at ``wall_time`` s; stale after ``stale_after`` s without a block."""
        overall = self.overall_pp()
        age = None if self._wall is None else max(0.0, float(wall_time) - self._wall)
        stale = age is None or age > stale_after
        out = []
        for c, name in enumerate(self.channel_names):
            amp = phase = None
            if self._vectors is not None:
                v = self._vectors[c]
                amp, phase = 2.0 * abs(v), float(np.mod(-np.angle(v), 2 * np.pi))
            level = None if overall is None else float(overall[c])
            speed = 0.0 if self._speed is None else self._speed
            severity = None if level is None else classify(level, speed, self.limits)
            voltage, fault = None, ""
            if self._volts is not None and self._mean is not None and self._volts[1][c] > 0:
                voltage = float(self._volts[0][c] - self._volts[1][c] * self._mean[c])
                lo, hi = self.ok_band
                if not lo <= voltage <= hi:
                    fault = f"probe output {voltage:.2f} V outside its OK band [{lo:g}, {hi:g}] V"
            if not fault and level == 0.0 and abs(speed) > 0.0:
                fault = "flat signal while the shaft turns: probe stuck"
            out.append(ChannelStatus(name, level, amp, phase, self._speed, severity, age, stale, fault, voltage,
                                     self._reference_lost))
        return out
