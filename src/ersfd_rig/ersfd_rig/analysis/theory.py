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
``TheoryCurve`` message carries it (a client can draw the unstable middle branch of a jump),
each root with its damper radius e and whether a slow run-up / run-down follows it; both come
from one harmonic-balance solution, and :func:`theory_from_stations` rebuilds the per-channel
curves from those roots without solving again (``ersfd-rig run-up`` takes the node's theory
so). Units: speeds rad/s, amplitudes m (0-peak), phases rad in [0, 2 pi).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ersfd_rig.analysis.run_summary import DIRECTIONS, TheoryPeak
from ersfd_rig.analysis.run_up import channel_peak
from ersfd_rig.physics import linear, steady_state, unbalance
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.units import TWO_PI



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

    ``speeds`` (m,) rad/s ascending, repeated where the curve has several roots; ``amplitudes``
    (m,) m, the orbit radius (= the 0-peak 1X amplitude any probe sees on a circular orbit);
    ``phases`` (m,) rad, lag behind the unbalance in [0, 2 pi); ``stable`` (m,) False where the
    root is unstable; ``eccentricities`` (m,) m, the damper orbit radius e of the root (what a
    slow ramp tracks, :func:`~ersfd_rig.physics.steady_state.branch_jumps`); ``run_up`` /
    ``run_down`` (m,) True for the one root per speed that a slow run-up / run-down follows.
    """

    station: str
    method: str
    speeds: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    stable: tuple[bool, ...]
    eccentricities: np.ndarray
    run_up: tuple[bool, ...]
    run_down: tuple[bool, ...]

    @classmethod
    def from_message(cls, msg) -> "StationRoots":
        """From an ``ersfd_msgs/TheoryCurve`` (any object with its fields); ValueError naming the
        field whose length differs from ``speeds``."""
        speeds = np.asarray(msg.speeds, dtype=float)
        roots = cls(station=str(msg.station_name), method=str(msg.method), speeds=speeds,
                    amplitudes=np.asarray(msg.amplitudes, dtype=float), phases=np.asarray(msg.phases, dtype=float),
                    stable=tuple(bool(v) for v in msg.stable),
                    eccentricities=np.asarray(msg.eccentricities, dtype=float),
                    run_up=tuple(bool(v) for v in msg.run_up), run_down=tuple(bool(v) for v in msg.run_down))
        for name in ("amplitudes", "phases", "stable", "eccentricities", "run_up", "run_down"):
            if len(getattr(roots, name)) != speeds.size:
                raise ValueError(f"TheoryCurve {roots.station!r}: {name} has {len(getattr(roots, name))} "
                                 f"values, speeds {speeds.size}")
        return roots

    def tracked(self, direction: str) -> np.ndarray:
        """(n,) indices of the roots ``direction`` follows, one per speed, ascending in speed;
        ValueError unless every speed has exactly one."""
        index = np.flatnonzero(np.asarray(getattr(self, direction), dtype=bool))
        grid = np.unique(self.speeds)
        if not np.array_equal(self.speeds[index], grid):
            raise ValueError(f"TheoryCurve {self.station!r}: {direction} marks {index.size} roots at "
                             f"{np.unique(self.speeds[index]).size} speeds; need one at each of {grid.size} speeds")
        return index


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


def tracked_orbit(solution, e: float):
    """The orbit of ``solution`` (a SpeedSolution) that a tracked branch at damper radius ``e`` [m]
    is on (the nearest; None when the speed has no orbit)."""
    return min(solution.orbits, key=lambda o: abs(o.e - e)) if solution.orbits else None


def station_orbit_amplitudes(rotor, curve, z: float) -> dict:
    """direction -> (n,) complex whirl amplitude s(z), m, of the tracked orbit at each speed of ``curve``."""
    b = linear.station_vector(rotor, z)
    out = {}
    for direction in DIRECTIONS:
        branch = getattr(curve, direction)
        values = np.zeros(len(curve.solutions), dtype=complex)
        for i, (solution, e) in enumerate(zip(curve.solutions, branch.e)):
            orbit = tracked_orbit(solution, e)
            if orbit is not None:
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
    u_phase = np.exp(-1j * rotor.unbalance.reference_phase)
    tracked = {d: [tracked_orbit(s, e) for s, e in zip(curve.solutions, getattr(curve, d).e)] for d in DIRECTIONS}
    out = []
    for probe in params.probes:
        b = linear.station_vector(rotor, params.station_z(probe.station))
        speeds, amps, phases, stable, e = [], [], [], [], []
        on = {d: [] for d in DIRECTIONS}
        for i, solution in enumerate(curve.solutions):
            for orbit in solution.orbits:
                u = complex(b @ orbit.q)
                speeds.append(solution.omega)
                amps.append(abs(u))
                phases.append(float(np.mod(-np.angle(u * u_phase), 2 * np.pi)))
                stable.append(orbit.stable is not False)
                e.append(orbit.e)
                for d in DIRECTIONS:
                    on[d].append(orbit is tracked[d][i])
        out.append(StationRoots(station=probe.name, method=curve.method, speeds=np.array(speeds, dtype=float),
                                amplitudes=np.array(amps, dtype=float), phases=np.array(phases, dtype=float),
                                stable=tuple(stable), eccentricities=np.array(e, dtype=float),
                                run_up=tuple(on["run_up"]), run_down=tuple(on["run_down"])))
    return tuple(out)


def theory_from_stations(params, stations: Sequence[StationRoots]) -> TheoryCurves:
    """The run's :class:`TheoryCurves` rebuilt from its roots per probe station (the analysis node's
    ``TheoryCurve`` messages, :meth:`StationRoots.from_message`), without solving again.

    ``params``: the rig the roots were solved for (its probes name the channels ``<probe>_x``,
    ``<probe>_y`` with their measuring angles; w1 and c). A channel's tracked 1X vector is its
    station's tracked root turned to the probe's axis: amplitude the orbit radius, Bently lag
    ``theta - unbalance phase + phase behind the unbalance`` (mod 2 pi), as :func:`theory_curves`
    computes it. The speed grid is the roots' (a speed without any orbit is not in the messages).
    ValueError when a probe station has no roots or the stations disagree on the grid.
    """
    by_name = {s.station: s for s in stations}
    missing = [p.name for p in params.probes if p.name not in by_name]
    if missing:
        raise ValueError(f"TheoryCurve: no roots for probe stations {missing}; have {sorted(by_name)}")
    first = by_name[params.probes[0].name]
    speeds = np.unique(first.speeds)
    rotor = RotorModel.from_parameters(params)
    w1 = float(linear.first_critical_speed(rotor))
    names, _, angles = params.probe_channels()
    channels = []
    for i, probe in enumerate(params.probes):
        roots = by_name[probe.name]
        if not np.array_equal(roots.speeds, first.speeds):
            raise ValueError(f"TheoryCurve {probe.name!r}: its speeds differ from {first.station!r}'s")
        index = {d: roots.tracked(d) for d in DIRECTIONS}
        for name, theta in zip(names[2 * i:2 * i + 2], angles[2 * i:2 * i + 2]):
            channels.append(ChannelTheory(
                name=name, amplitude={d: roots.amplitudes[index[d]] for d in DIRECTIONS},
                phase={d: np.mod(theta - unbalance.UnbalanceForcing.from_parameters(params).reference_phase
                                 + roots.phases[index[d]], TWO_PI)
                       for d in DIRECTIONS}))
    return TheoryCurves(method=first.method, speeds=speeds, w1=w1, clearance=float(params.damper.clearance),
                        channels=tuple(channels), jumps=_jumps(first, speeds, w1), stations=tuple(stations))


def _jumps(roots: StationRoots, speeds: np.ndarray, w1: float) -> tuple:
    """The jumps of both tracked branches of ``roots`` (run-up first, as the solved curve lists them)."""
    at = [np.flatnonzero(roots.speeds == w) for w in speeds]
    candidates = [steady_state.tracked_candidates([_Root(float(roots.eccentricities[j]), roots.stable[j]) for j in idx])
                  for idx in at]
    out = ()
    for d in DIRECTIONS:
        tracked = [float(roots.eccentricities[j]) for j in roots.tracked(d)]
        out += steady_state.branch_jumps(d, [float(w) for w in speeds], candidates, tracked, w1)
    return out


@dataclass(frozen=True)
class _Root:
    """What the tracking rule reads of a root: its damper radius ``e`` [m] and stability."""

    e: float
    stable: bool
