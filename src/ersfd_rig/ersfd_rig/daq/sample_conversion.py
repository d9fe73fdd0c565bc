"""A chunk of file channels -> the recording's samples: displacements (m), shaft angle phi (rad)
and speed omega (rad/s).

One converter serves the slow-roll pass and the writing pass, so the runout is estimated from
exactly the samples it is later subtracted from. The shaft angle comes from the keyphasor pulses
(:class:`~ersfd_rig.daq.keyphasor.ShaftAngle`), else a speed channel is integrated: sample by
sample, or, at its own rate, read whole (:class:`SpeedTrace`) and interpolated to the probes'.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .keyphasor import SpeedIntegrator
from .runout import subtract
from .signal_checks import HoldRepair
from .source import DaqError


class Converter:
    """A chunk of file channels -> (d (channels, n) m, phi, omega) of the recording."""

    def __init__(self, channel_map, names, stats, scales, rate, shaft, runout, slow_speed=None):
        self.names = list(names)
        self.slow_speed = slow_speed
        self.probe_idx = [self.names.index(s.channel) for s in scales]
        self.scales, self.rate, self.shaft, self.runout = scales, rate, shaft, runout
        self.repairs = {n: HoldRepair(stats[n].low) for n in self.names}
        kp = channel_map.keyphasor
        self.speed_idx = None if kp.speed_channel not in self.names else self.names.index(kp.speed_channel)
        self.speed_scale = kp.speed_scale
        self.integrator = None if kp.speed_channel is None else SpeedIntegrator(rate, kp.angle)
        self.index = 0

    def convert(self, arrays):
        n = arrays[0].size
        d = np.empty((len(self.scales), n))
        for row, (i, scale) in enumerate(zip(self.probe_idx, self.scales)):
            d[row] = scale.to_metres(self.repairs[self.names[i]].feed(arrays[i]))
        if self.slow_speed is not None:
            omega = self.slow_speed.at(np.arange(self.index, self.index + n) / self.rate)
            phi = self.integrator.feed(omega)
        elif self.integrator is not None:
            omega = self.repairs[self.names[self.speed_idx]].feed(arrays[self.speed_idx]) * self.speed_scale
            phi = self.integrator.feed(omega)
        else:
            phi, omega = self.shaft.at(np.arange(self.index, self.index + n, dtype=float))
        self.index += n
        if self.runout is not None:
            d = subtract(d, phi, self.runout)
        return d, phi, omega


@dataclass
class SpeedTrace:
    """A speed channel at its own rate: omega [rad/s] at times t [s] from the file's first sample."""

    t: np.ndarray
    omega: np.ndarray

    @classmethod
    def read(cls, source, kp, rate: float) -> "SpeedTrace":
        values = np.concatenate([a[0] for a in source.read([kp.speed_channel])])
        if not np.isfinite(values).any():
            raise DaqError(f"speed channel {kp.speed_channel!r}: every one of its {values.size} samples is NaN or Inf")
        values = HoldRepair(float(values[np.isfinite(values)][0])).feed(values)
        return cls(np.arange(values.size) / rate, values * kp.speed_scale)

    def at(self, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.t, self.omega)
