"""Balancing from run-ups: every run is a run-up, the balance points are read off its measured
1X Bode curve.

A field engineer who cannot dwell (or does not trust the model) records a run-up for the
reference, each trial and each verification, all over the same speed span at the same ramp
rate, so the ramp's lag of the resonance is common to every run and cancels in the influence
coefficients. The balance speeds come from the MEASURED reference run-up
(:func:`balance_speeds`): its critical speeds (the run-up analysis's API 684 peaks,
:class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer`) and the top of the operating range. Each
run's complex 1X at those speeds is interpolated from its own measured curve
(:func:`vectors_at`): linear interpolation of the complex vector X = A e^{-i lag} between the
neighbouring grid points (A the 0-peak amplitude [m], lag the Bently phase lag [rad]), which
follows the phase through the resonance where interpolating amplitude and phase apart would not.

:class:`RunUpRig` turns any ``run_up(masses) -> RunUpResult`` (the batched integrator here, the
node set in :mod:`ersfd_rig.nodes.balancing_client`) into the rig of
:mod:`~ersfd_rig.analysis.balancing.procedure`: ``measure(label, masses, speeds)``. The
reference run-up is measured once, before the speeds are known; the slow-roll vector of a
run-up session is read off that same reference curve.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ersfd_rig.analysis.balancing.one_x import SpeedReading
from ersfd_rig.analysis.run_up import RunUpAnalyzer, RunUpResult
from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics.probes import ProbeModel

SAMPLE_RATE = 2000.0      # Hz: 100 samples per revolution at 126 rad/s
CHUNK = 1.0               # s of simulated run-up per integrator chunk
SAME_CRITICAL = 0.05      # relative: peaks of different channels this close are one critical speed


def vectors_at(result: RunUpResult, speeds: Sequence[float]) -> list[np.ndarray]:
    """(C,) complex 1X [m] per speed [rad/s], interpolated on ``result``'s measured curve."""
    w = np.asarray(result.speeds, dtype=float)
    curves = [c.amplitude_1x * np.exp(-1j * c.phase_1x) for c in result.channels]
    out = []
    for s in speeds:
        if w.size < 2 or not w[0] <= s <= w[-1]:
            span = f"[{w[0]:g}, {w[-1]:g}]" if w.size else "(empty)"
            raise ValueError(f"balance speed {s:g} rad/s is outside the measured run-up {span} rad/s")
        out.append(np.array([np.interp(s, w, x.real) + 1j * np.interp(s, w, x.imag) for x in curves]))
    return out


def balance_speeds(reference: RunUpResult, top: float) -> list[float]:
    """The balance speeds [rad/s] of a run-up session: the measured critical speeds of the
    reference run-up (peaks of different channels within ``SAME_CRITICAL`` of each other are one
    critical speed, placed at the largest peak's) and ``top``, the top of the operating range."""
    found = sorted(reference.critical_speeds, key=lambda c: -c.peak_amplitude)
    chosen: list[float] = []
    for c in found:
        if all(abs(c.speed - s) > SAME_CRITICAL * s for s in chosen):
            chosen.append(float(c.speed))
    if not chosen:
        w = reference.speeds
        raise ValueError(f"the reference run-up over [{w[0]:g}, {w[-1]:g}] rad/s shows no critical speed: "
                         "widen it (--from/--to) or give --speeds")
    chosen = [s for s in chosen if abs(s - top) > SAME_CRITICAL * top]
    return sorted(chosen + [float(top)])


class RunUpRig:
    """``measure(label, masses, speeds)`` from one run-up per run (module docstring).

    ``run_up``: callable (masses) -> (RunUpResult, recording path or ""), ``masses`` as the
    procedure gives them ((plane, complex m r [kg m]), ...); ``channel_names``: the probe channels.
    """

    def __init__(self, run_up: Callable, channel_names: Sequence[str]):
        self.run_up = run_up
        self.channel_names = list(channel_names)
        self.curves: list[tuple[str, RunUpResult]] = []
        self._reference: tuple[RunUpResult, str] | None = None

    def reference(self) -> RunUpResult:
        """The reference run-up (no plane masses), measured on the first call only."""
        if self._reference is None:
            self._reference = self.run_up(())
            self.curves.append(("reference", self._reference[0]))
        return self._reference[0]

    def measure(self, label, masses, speeds):
        if not masses and label in ("reference", "slow roll"):
            result, recording = self.reference(), self._reference[1]
        else:
            result, recording = self.run_up(tuple(masses))
            self.curves.append((label, result))
        vectors = vectors_at(result, speeds)
        return [SpeedReading(float(w), v, 0.0, True) for w, v in zip(speeds, vectors)], recording


def integrator_run_up(params, start: float, end: float, rate: float):
    """``run_up`` for :class:`RunUpRig` on the batched integrator: the rig (with the run's plane
    masses) started on its linearised orbit at ``start`` [rad/s], ramped at ``rate`` [rad/s^2]
    to ``end`` [rad/s], its probes analysed as the analysis node does."""
    from ersfd_rig.analysis.balancing.simulated_rig import with_plane_masses

    def run(masses):
        rig = with_plane_masses(params, masses)
        probes = ProbeModel(rig)
        analyzer = RunUpAnalyzer(probes.channel_names, operating_range=tuple(rig.operation.speed_range))
        sim = ig.BatchSimulation([rig], start="orbit", omega0=start)
        z = [rig.station_z(s) for s in probes.stations]
        t, duration = 0.0, (end - start) / rate
        while t < duration:
            c = sim.advance(min(CHUNK, duration - t), end, rate, SAMPLE_RATE, stations=z)
            analyzer.feed(c.t[0], SAMPLE_RATE, probes.readings(c.stations[0], c.phi[0]), c.phi[0], c.omega[0])
            t += CHUNK
        return analyzer.result(), ""
    return run
