"""The model's steady-state 1X response at the probes: the one theory overlay of a run.

From the harmonic-balance amplitude-frequency curve (:func:`ersfd_rig.physics.steady_state.
harmonic_balance_curve`, paper eq. 29-40 as model.md settles them): at each speed the circular
synchronous orbit has complex amplitudes q = [q1, q2] (eq. 18); a station at axial position z
whirls as ``s(z) e^{i phi}`` with ``s = station_vector(z) . q``, and a probe whose measuring axis is
at angle theta reads ``Re(s e^{i phi} e^{-i theta})``. Its 1X vector is therefore
``C = s e^{-i theta}``: 0-peak amplitude ``|s|`` and Bently phase lag ``theta - arg(s)`` (mod 2 pi),
the conventions of :mod:`ersfd_rig.analysis.order_tracking`, so theory and measurement compare
point for point.

A slow run-up follows ``run_up`` (the tracked stable branch), a run-down ``run_down``; in a
jump region they differ. That tracked branch per probe channel is what a measured Bode curve is
compared with (:class:`ChannelTheory`: the Bode overlay, the peaks of the summary, found by the
measured curve's own rule, :func:`~ersfd_rig.analysis.run_up.channel_peak`). Every root with its
stability per station (:class:`StationRoots`) is kept beside it because the analysis node's
``TheoryCurve`` message carries it (a client can draw the unstable middle branch of a jump);
both come from one harmonic-balance solution. Units: speeds rad/s, amplitudes m (0-peak),
phases rad in [0, 2 pi).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ersfd_rig.analysis.run_summary import TheoryPeak
from ersfd_rig.analysis.run_up import channel_peak
from ersfd_rig.physics import linear, steady_state
from ersfd_rig.physics.rotor import RotorModel

DIRECTIONS = ("run_up", "run_down")
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class ChannelTheory:
    """Theory 1X response of one probe channel along both tracked branches."""

    name: str
    amplitude: dict   # direction -> (n,) m, 0-peak
    phase: dict       # direction -> (n,) rad, Bently lag in [0, 2 pi)

    def peak(self, speeds: np.ndarray, direction: str = "run_up") -> tuple[float, float]:
        """(speed rad/s, amplitude m 0-peak) of the largest theory response along ``direction``,
        by the measured curve's rule (:func:`~ersfd_rig.analysis.run_up.channel_peak`)."""
        peak, _ = channel_peak(speeds, self.amplitude[direction], self.phase[direction], self.name)
        return float(peak.speed), float(peak.amplitude)


@dataclass(frozen=True)
class StationRoots:
    """Every steady-state orbit at one probe station, root by root (what ``TheoryCurve`` carries).

    ``speeds`` (m,) rad/s repeat where the curve has several roots; ``amplitudes`` (m,) m, the
    orbit radius (= the 0-peak 1X amplitude any probe sees on a circular orbit); ``phases`` (m,)
    rad, lag behind the unbalance in [0, 2 pi); ``stable`` (m,) False where the root is unstable.
    """

    station: str
    method: str
    speeds: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    stable: tuple[bool, ...]


@dataclass(frozen=True)
class TheoryCurves:
    """Theory curves of every channel on one speed grid (``method``: how the curve was solved)."""

    method: str
    speeds: np.ndarray          # (n,) rad/s ascending
    w1: float                   # rad/s, first forward synchronous critical without film (eq. 24)
    clearance: float            # m, damper clearance c
    channels: tuple[ChannelTheory, ...]
    jumps: tuple                # steady_state.Jump records of both branches
    stations: tuple[StationRoots, ...] = ()   # every root per probe station

    def channel(self, name: str) -> ChannelTheory | None:
        return next((c for c in self.channels if c.name == name), None)

    @functools.cached_property
    def peaks(self) -> dict[str, TheoryPeak]:
        """channel -> the peak of its slow run-up (``run_up``) curve, found once."""
        return {c.name: TheoryPeak(*c.peak(self.speeds, "run_up")) for c in self.channels}

    def to_dict(self) -> dict:
        return {"method": self.method, "w1_rad_s": self.w1, "clearance_m": self.clearance,
                "jumps": [j.to_dict() for j in self.jumps],
                "peaks": [{"name": name, "speed_rad_s": p.speed, "amplitude_pp_m": 2.0 * p.amplitude}
                          for name, p in self.peaks.items()]}


def station_orbit_amplitudes(rotor, curve, z: float) -> dict:
    """direction -> (n,) complex whirl amplitude s(z), m, of the tracked orbit at each speed of ``curve``."""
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
    The result also holds every root at each of the rig's probe stations (``stations``).
    """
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
                        clearance=float(params.damper.clearance), channels=tuple(channels), jumps=curve.jumps,
                        stations=station_roots(rotor, curve))


def station_roots(rotor, curve) -> tuple[StationRoots, ...]:
    """Every root of the harmonic-balance ``curve`` at each probe station of ``rotor``'s rig."""
    params = rotor.params
    u_phase = np.exp(-1j * params.unbalance.phase)
    out = []
    for probe in params.probes:
        b = linear.station_vector(rotor, params.station_z(probe.station))
        speeds, amps, phases, stable = [], [], [], []
        for solution in curve.solutions:
            for orbit in solution.orbits:
                u = complex(b @ orbit.q)
                speeds.append(solution.omega)
                amps.append(abs(u))
                phases.append(float(np.mod(-np.angle(u * u_phase), 2 * np.pi)))
                stable.append(orbit.stable is not False)
        out.append(StationRoots(station=probe.name, method=curve.method, speeds=np.array(speeds, dtype=float),
                                amplitudes=np.array(amps, dtype=float), phases=np.array(phases, dtype=float),
                                stable=tuple(stable)))
    return tuple(out)
