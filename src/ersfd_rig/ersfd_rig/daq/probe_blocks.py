"""Converted samples cut into the rig's ProbeBlocks of :data:`BLOCK_DURATION` and written with
their probe-voltage mirror.

The chunks the file is read in have any length; the blocks have the rig's length at real time,
so an imported run is analysed exactly like a recorded one, whatever the reader's chunking.
Stamps are the file's time base: the first sample's time plus index / rate (s).
"""
from __future__ import annotations

import math

import numpy as np

from . import cdr_messages
from .bag_layout import RigTopics

BLOCK_DURATION = 0.02       # s of samples per ProbeBlock, as the rig's at real time
FRAME_ID = "rig"


class BlockWriter:
    """Cuts converted chunks into blocks of ``block`` samples and writes them to the bag."""

    def __init__(self, bag, rate, t0, block, probe_fields, scales, topics: RigTopics = RigTopics()):
        self.bag, self.rate, self.t0, self.block, self.topics = bag, rate, t0, block, topics
        self.fields, self.scales = probe_fields, scales
        self.encoder = cdr_messages.ProbeBlockEncoder(frame_id=FRAME_ID, sample_rate=rate, **probe_fields)
        self.voltages = cdr_messages.JointStateEncoder(FRAME_ID, probe_fields["channel_names"])
        self._gaps = np.array([s.gap_voltage for s in scales])
        self._sens = np.array([s.sensitivity for s in scales])
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._pending_n = 0
        self.start = 0        # global index of the first pending sample
        self.blocks = 0

    def add(self, d, phi, omega) -> None:
        self._pending.append((d, phi, omega))
        self._pending_n += d.shape[1]
        if self._pending_n >= self.block:
            self._emit(final=False)

    def _emit(self, final: bool) -> None:
        if not self._pending:
            return
        d = np.concatenate([p[0] for p in self._pending], axis=1)
        phi = np.concatenate([p[1] for p in self._pending])
        omega = np.concatenate([p[2] for p in self._pending])
        full = d.shape[1] if final else (d.shape[1] // self.block) * self.block
        for a in range(0, full, self.block):
            b = min(a + self.block, full)
            self._write(d[:, a:b], phi[a:b], omega[a:b], self.start + a)
        self.start += full
        rest = d.shape[1] - full
        self._pending = [(d[:, full:], phi[full:], omega[full:])] if rest else []
        self._pending_n = rest

    def _write(self, d, phi, omega, index) -> None:
        ns = int(round((self.t0 + index / self.rate) * 1e9))
        data = self.encoder.encode(ns, self.blocks, d, phi, omega)
        self.bag.write(self.topics.probes, data, ns, ns)
        volts = self._gaps - self._sens * d.mean(axis=1)   # the mean probe voltage (0 V: a displacement channel)
        self.bag.write(self.topics.voltages, self.voltages.encode(ns, volts), ns, ns)
        self.blocks += 1

    def finish(self) -> None:
        self._emit(final=True)


def probe_fields(channel_map, scales, geometry) -> dict:
    names, stations, z, theta = [], [], [], []
    for pair in channel_map.probes:
        for probe, name in zip(pair.channels, pair.channel_names):
            names.append(name)
            stations.append(pair.name)
            z.append(geometry.station_z(pair.station))
            theta.append(probe.angle)
    return dict(station_names=stations, channel_names=names, axial_positions=z, orientations=theta,
                sensitivities=[s.sensitivity for s in scales], gap_voltages=[s.gap_voltage for s in scales],
                keyphasor_angle=channel_map.keyphasor.angle % (2 * math.pi))
