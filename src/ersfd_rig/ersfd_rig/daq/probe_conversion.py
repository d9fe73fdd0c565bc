"""Probe channels -> shaft displacement d [m] along each probe's axis (the ProbeBlock convention).

A proximity probe's driver outputs V = V_gap - S d (V, S > 0 in V/m: the voltage gets more
negative as the gap grows, API 670), so d = (V_gap - V) / S. V_gap is the map's ``gap_voltage``
when given, else the channel's mean over the whole run (its DC is then removed, which is what a
monitoring system shows as the dynamic signal). A channel mapped in a displacement unit (m, mm,
um, mil) is taken as d itself, scaled to m, DC kept; its ProbeBlock sensitivity and gap voltage
are written 0 (no probe voltage known).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ChannelScale:
    """How one file channel becomes d [m]: ``sensitivity`` S [V/m] and ``gap_voltage`` [V], or a
    ``displacement_scale`` [m per channel unit] (then S = 0)."""

    channel: str
    sensitivity: float
    gap_voltage: float
    displacement_scale: float = 0.0
    gap_from_mean: bool = False

    def to_metres(self, values: np.ndarray) -> np.ndarray:
        if self.sensitivity > 0:
            return (self.gap_voltage - values) * (1.0 / self.sensitivity)
        return values * self.displacement_scale


def channel_scales(channel_map, means: dict[str, float]) -> list[ChannelScale]:
    """The scale of every probe channel, in the recording's channel order (x then y per pair)."""
    scales = []
    for pair in channel_map.probes:
        for probe in pair.channels:
            if pair.sensitivity > 0:
                gap = pair.gap_voltage if pair.gap_voltage is not None else means[probe.channel]
                scales.append(ChannelScale(probe.channel, pair.sensitivity, gap, 0.0, pair.gap_voltage is None))
            else:
                scales.append(ChannelScale(probe.channel, 0.0, 0.0, pair.displacement_scale))
    return scales
