"""The model's steady-state 1X response seen by each probe: the theory curve of the Bode plots.

From the harmonic-balance amplitude-frequency curve (:func:`ersfd_rig.physics.steady_state.
harmonic_balance_curve`, paper eq. 29-40 as model.md settles them): at each speed the circular
synchronous orbit has complex amplitudes q = [q1, q2] (eq. 18); a station at axial position z
whirls as ``s(z) e^{i phi}`` with ``s = station_vector(z) . q``, and a probe whose measuring axis is
at angle theta reads ``Re(s e^{i phi} e^{-i theta})``. Its 1X vector is therefore
``C = s e^{-i theta}``: 0-peak amplitude ``|s|`` and Bently phase lag ``theta - arg(s)`` (mod 2 pi),
the conventions of :mod:`ersfd_rig.analysis.order_tracking`, so theory and measurement compare
point for point.

A slow run-up follows ``run_up`` (the tracked stable branch), a run-down ``run_down``; in a
jump region they differ. Units: speeds rad/s, amplitudes m (0-peak), phases rad in [0, 2 pi).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

DIRECTIONS = ("run_up", "run_down")
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class ChannelTheory:
    """Theory 1X response of one probe channel along both tracked branches."""

    name: str
    amplitude: dict   # direction -> (n,) m, 0-peak
    phase: dict       # direction -> (n,) rad, Bently lag in [0, 2 pi)

    def peak(self, speeds: np.ndarray, direction: str = "run_up") -> tuple[float, float]:
        """(speed rad/s, amplitude m 0-peak) of the largest theory response along ``direction``.

        Found as on the measured curve (``find_critical_speeds``: the refined top of the highest
        peak), so theory and measurement are compared by one rule; the largest grid point if
        the theory curve has no interior peak.
        """
        from ersfd_rig.analysis.curve_features import BodeCurve, find_critical_speeds

        amp = self.amplitude[direction]
        found = find_critical_speeds(BodeCurve(speeds, amp, np.degrees(self.phase[direction]), self.name))
        if found:
            top = max(found, key=lambda c: c.peak_amplitude)
            return float(top.speed), float(top.peak_amplitude)
        i = int(np.argmax(amp))
        return float(speeds[i]), float(amp[i])


@dataclass(frozen=True)
class TheoryCurves:
    """Theory curves of every channel on one speed grid (``method``: how the curve was solved)."""

    method: str
    speeds: np.ndarray          # (n,) rad/s ascending
    w1: float                   # rad/s, first forward synchronous critical without film (eq. 24)
    clearance: float            # m, damper clearance c
    channels: tuple[ChannelTheory, ...]
    jumps: tuple                # steady_state.Jump records of both branches

    def channel(self, name: str) -> ChannelTheory | None:
        return next((c for c in self.channels if c.name == name), None)

    def to_dict(self) -> dict:
        return {"method": self.method, "w1_rad_s": self.w1, "clearance_m": self.clearance,
                "jumps": [j.to_dict() for j in self.jumps],
                "peaks": [{"name": c.name, "speed_rad_s": c.peak(self.speeds)[0],
                           "amplitude_pp_m": 2.0 * c.peak(self.speeds)[1]} for c in self.channels]}


def station_orbit_amplitudes(rotor, curve, z: float) -> dict:
    """direction -> (n,) complex whirl amplitude s(z), m, of the tracked orbit at each speed of ``curve``."""
    from ersfd_rig.physics import linear

    b = linear.station_vector(rotor, z)
    out = {}
    for direction in DIRECTIONS:
        branch = getattr(curve, direction)
        values = np.zeros(len(curve.solutions), dtype=complex)
        for i, (solution, e) in enumerate(zip(curve.solutions, branch.e)):
            if solution.orbits:
                orbit = min(solution.orbits, key=lambda o: abs(o.e - e))
                values[i] = b @ orbit.q
        out[direction] = values
    return out


def theory_curves(params, speeds: Sequence[float], channel_names: Sequence[str],
                  axial_positions: Sequence[float], orientations: Sequence[float],
                  stability: bool = True, curve=None) -> TheoryCurves:
    """Harmonic-balance theory curves for probes at ``axial_positions`` (m) along ``orientations`` (rad).

    ``params``: a :class:`~ersfd_rig.physics.parameters.RigParameters`; ``speeds`` (rad/s, > 0).
    ``curve``: an already solved ``harmonic_balance_curve`` of this rig on ``speeds`` (else solved here).
    """
    from ersfd_rig.physics import linear, steady_state
    from ersfd_rig.physics.rotor import RotorModel

    speeds = np.sort(np.asarray(speeds, dtype=float))
    if speeds.size < 2 or not np.all(np.isfinite(speeds)) or speeds[0] <= 0:
        raise ValueError(f"speeds: need >= 2 finite speeds > 0 rad/s, got {speeds.size} "
                         f"(min {speeds.min() if speeds.size else None!r})")
    if not len(channel_names) == len(axial_positions) == len(orientations):
        raise ValueError(f"channel_names/axial_positions/orientations: lengths differ "
                         f"({len(channel_names)}, {len(axial_positions)}, {len(orientations)})")
    rotor = RotorModel.from_parameters(params)
    if curve is None:
        curve = steady_state.harmonic_balance_curve(rotor, speeds, stability=stability)
    by_z: dict[float, dict] = {}
    channels = []
    for name, z, theta in zip(channel_names, axial_positions, orientations):
        s = by_z.setdefault(float(z), station_orbit_amplitudes(rotor, curve, float(z)))
        channels.append(ChannelTheory(
            name=str(name),
            amplitude={d: np.abs(s[d]) for d in DIRECTIONS},
            phase={d: np.mod(float(theta) - np.angle(s[d]), TWO_PI) for d in DIRECTIONS}))
    return TheoryCurves(method=curve.method, speeds=curve.speeds, w1=float(linear.first_critical_speed(rotor)),
                        clearance=float(params.damper.clearance), channels=tuple(channels), jumps=curve.jumps)
