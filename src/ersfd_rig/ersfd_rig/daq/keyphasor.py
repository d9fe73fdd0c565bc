"""Once-per-revolution pulses -> the shaft angle phi [rad] and speed omega [rad/s] of every sample.

Detection: an edge is where the signal crosses ``threshold`` in the mapped direction (rising or
falling), with hysteresis: after an edge the signal must go back beyond ``threshold -/+
hysteresis`` before the next edge counts, so noise on a slow edge gives one pulse, not several.
The edge's time is sub-sample: linear interpolation between the two samples that straddle the
threshold. Times are kept in sample-index units (a float index k; t = t0 + k / f_s), which is
exact for the uniform sampling every reader delivers.

Angle: pulse j sits at phi_j = angle + 2 pi j / pulses_per_rev (``angle``: where the mark is in
the probes' frame, so the 1X phase lag is measured from the mark as on a Bently Nevada or ADRE
system). Between pulses phi(k) is a cubic spline through (k_j, phi_j) (not-a-knot; C2, so the
speed omega = f_s dphi/dk is smooth through a ramp, where a linear interpolation would make it a
staircase); before the first and after the last pulse phi continues at the end speed.

Checks, each naming where: no pulses (or fewer than 3) in the channel; a period that changes by
more than ``max_period_change`` (fraction) from one pulse to the next (a missed or an extra
pulse, a broken mark: not one pulse per revolution).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ersfd_rig.physics.units import TWO_PI

from .source import DaqError

MIN_PULSES = 3
DEFAULT_HYSTERESIS_FRACTION = 0.1   # of the pulse height, when the map gives none


class PulseDetector:
    """Streaming edge detector; :meth:`feed` chunks in order, :attr:`pulses` the edge indices."""

    def __init__(self, threshold: float, hysteresis: float, edge: str = "rising"):
        self.sign = 1.0 if edge == "rising" else -1.0
        self.threshold = threshold
        self.hysteresis = hysteresis
        self._armed = False
        self._previous: float | None = None   # last sample of the previous chunk
        self._offset = 0                       # index of the chunk's first sample
        self._found: list[np.ndarray] = []

    def feed(self, values: np.ndarray) -> None:
        s = self.sign
        v = s * np.asarray(values, dtype=float)
        thr, arm_level = s * self.threshold, s * self.threshold - self.hysteresis
        start = self._offset
        if self._previous is not None:
            v = np.concatenate(([s * self._previous], v))
            start -= 1
        # candidate edges: sample i-1 below thr, sample i at or above it
        below = v < thr
        cand = np.flatnonzero(below[:-1] & ~below[1:]) + 1
        arms = np.flatnonzero(v < arm_level)
        accepted, armed, last = [], self._armed, -1
        for c in cand:
            if not armed:   # re-armed by a sample beyond the arming level since the last edge
                j = np.searchsorted(arms, last + 1)
                armed = bool(j < arms.size and arms[j] < c)
            if armed:
                frac = (thr - v[c - 1]) / (v[c] - v[c - 1])
                accepted.append(start + c - 1 + frac)
                last, armed = c, False
        if not armed:
            j = np.searchsorted(arms, last + 1)
            armed = bool(j < arms.size)
        self._armed = armed
        if accepted:
            self._found.append(np.asarray(accepted))
        if len(values):
            self._previous = float(values[-1])
        self._offset += len(values)

    @property
    def pulses(self) -> np.ndarray:
        """(n_pulses,) sub-sample indices of the edges found so far."""
        return np.concatenate(self._found) if self._found else np.zeros(0)


def default_threshold(low: float, high: float) -> tuple[float, float]:
    """(threshold, hysteresis) midway between the pulse levels, 10 % of the pulse height."""
    return 0.5 * (low + high), DEFAULT_HYSTERESIS_FRACTION * (high - low)


def check_pulses(pulses: np.ndarray, sample_rate: float, t0: float, channel: str, max_change: float) -> None:
    """DaqError if there are fewer than MIN_PULSES pulses, or a period jumps by more than
    ``max_change`` from one pulse to the next (the message names the times)."""
    if pulses.size < MIN_PULSES:
        raise DaqError(f"keyphasor channel {channel!r}: {pulses.size} pulse(s) found, at least {MIN_PULSES} "
                       f"needed (check keyphasor.threshold, edge, or the channel)")
    periods = np.diff(pulses)
    ratio = periods[1:] / periods[:-1]
    bad = np.flatnonzero(np.abs(ratio - 1.0) > max_change)
    if bad.size:
        # named at the pulse that ends the changed period, where a monitor would see it
        where = ", ".join(f"t = {t0 + pulses[i + 2] / sample_rate:.4f} s "
                          f"({1e3 * periods[i] / sample_rate:.2f} -> {1e3 * periods[i + 1] / sample_rate:.2f} ms)"
                          for i in bad[:3])
        raise DaqError(f"keyphasor channel {channel!r}: pulses too irregular for one per revolution at "
                       f"{bad.size} pulse(s), first at {where}; allowed period change "
                       f"{100 * max_change:.0f} % (keyphasor.max_period_change)")


class ShaftAngle:
    """phi(k) [rad] and omega(k) [rad/s] at sample indices k, from the pulse indices (module docstring)."""

    def __init__(self, pulses: np.ndarray, sample_rate: float, angle: float = 0.0, pulses_per_rev: int = 1):
        self.sample_rate = float(sample_rate)
        phi = angle + TWO_PI * np.arange(pulses.size) / pulses_per_rev
        self._k0, self._k1 = float(pulses[0]), float(pulses[-1])
        self._spline = CubicSpline(pulses, phi, bc_type="not-a-knot", extrapolate=False)
        self._derivative = self._spline.derivative()
        self._ends = ((self._k0, float(phi[0]), float(self._derivative(self._k0))),
                      (self._k1, float(phi[-1]), float(self._derivative(self._k1))))

    def at(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(phi [rad], omega [rad/s]) at the float sample indices ``k``."""
        k = np.asarray(k, dtype=float)
        phi = self._spline(k)
        rate = self._derivative(k)
        for (kk, pk, dk), outside in zip(self._ends, (k < self._k0, k > self._k1)):
            if outside.any():
                phi[outside] = pk + dk * (k[outside] - kk)
                rate[outside] = dk
        return phi, rate * self.sample_rate


class SpeedIntegrator:
    """phi [rad] by the trapezoid rule from a speed channel [rad/s], streamed chunk by chunk."""

    def __init__(self, sample_rate: float, angle: float = 0.0):
        self.dt = 1.0 / sample_rate
        self._phi = angle
        self._last: float | None = None

    def feed(self, omega: np.ndarray) -> np.ndarray:
        w = np.asarray(omega, dtype=float)
        prev = w[0] if self._last is None else self._last
        steps = 0.5 * (np.concatenate(([prev], w[:-1])) + w) * self.dt
        if self._last is None:
            steps[0] = 0.0
        phi = self._phi + np.cumsum(steps)
        self._phi, self._last = float(phi[-1]), float(w[-1])
        return phi
