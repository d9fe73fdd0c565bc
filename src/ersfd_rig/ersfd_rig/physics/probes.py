"""The rig's virtual proximity probes: an X/Y pair at each ``probes:`` station of the rig file.

A probe reads the projection of its station's displacement (m) on its measuring axis (angle from
+x towards +y, rad), plus slow-roll runout ``runout cos(phi - angle)`` (m, a 1X pattern fixed to
the shaft, keyphasor at phi = 0 mod 2 pi), plus white noise of rms ``noise`` (m) from a seeded
generator, so a run is repeatable for one seed. ROS-free: the simulator node publishes what
:meth:`ProbeModel.readings` returns as ``ProbeBlock.displacements``.
"""
from __future__ import annotations

import numpy as np


class ProbeModel:
    """The probe channels of a rig: geometry, readings from station displacements, runout, noise."""

    def __init__(self, params, seed: int = 0):
        self.probes = params.probes
        self.stations = tuple(p.station for p in self.probes)
        self.station_names = [p.name for p in self.probes for _ in "xy"]
        self.channel_names, self.axial_positions, angles = params.probe_channels()
        self.orientations = np.array(angles)   # rad
        self.sensitivities = [p.sensitivity for p in self.probes for _ in "xy"]
        self.gap_voltages = [p.gap_voltage for p in self.probes for _ in "xy"]
        self.runout = np.array([p.runout for p in self.probes for _ in "xy"])
        self.noise = np.array([p.noise for p in self.probes for _ in "xy"])
        self._cos, self._sin = np.cos(self.orientations), np.sin(self.orientations)
        self._rng = np.random.default_rng(seed)

    def readings(self, stations: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """(n_channels, n) displacement along each probe axis [m] from stations (n, n_st, 2) [m]."""
        ux = np.repeat(stations[:, :, 0].T, 2, axis=0)
        uy = np.repeat(stations[:, :, 1].T, 2, axis=0)
        out = ux * self._cos[:, None] + uy * self._sin[:, None]
        if self.runout.any():
            out += self.runout[:, None] * np.cos(phi[None, :] - self.orientations[:, None])
        if self.noise.any():
            out += self.noise[:, None] * self._rng.standard_normal(out.shape)
        return out
