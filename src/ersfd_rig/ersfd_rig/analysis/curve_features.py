"""Features of a Bode curve: critical speeds, amplification factor, separation margin (API 684).

Definitions implemented (API RP 684, "Rotordynamic Tutorial", sections on the amplification
factor and separation margin; the same rule is in API 617):
- Critical speed Nc: speed of a peak of the 1X amplitude (rad/s).
- Half-power points N1 < Nc < N2: speeds where the amplitude falls to 0.707 (1/sqrt 2) of the
  peak, found by linear interpolation between samples. AF = Nc / (N2 - N1).
  If N1 or N2 lies outside the measured range (or merges into a neighbouring peak) the AF is
  estimated from the one side that exists, assuming a symmetric peak, AF = Nc / (2 |Nc - N|),
  and ``af_basis`` says so; with neither side, AF is None.
- Separation margin to the operating range [N_min, N_max]:
      below the range: SM = 100 (N_min - Nc) / N_min;  above: SM = 100 (Nc - N_max) / N_max  [%]
  A critical inside the range gets the negative margin to the nearer edge.
- Required margin: none if AF < 2.5; otherwise
      below: SM_req = min(16, 17 (1 - 1/(AF - 1.5)))
      above: SM_req = min(26, 10 + 17 (1 - 1/(AF - 1.5)))                               [%]
  (the "above" rule carries the +10 of API 684 / API 617; without it the 26 % cap could never
  bind). A critical inside the range with AF >= 2.5 always fails (its required margin is
  reported by the rule of the nearer edge); with AF < 2.5 any position passes.
- Phase change across the peak: change of the phase lag between N1 and N2 (deg); a lightly
  damped resonance shows roughly +90 deg there (about 180 deg through the whole resonance).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ersfd_rig.physics.units import RAD_S_PER_RPM

from ._validate import finite_array, positive
from .peaks import find_peaks

HALF_POWER_RATIO = 1.0 / np.sqrt(2.0)  # API 684's "0.707 of the peak"
AF_MARGIN_THRESHOLD = 2.5  # below this AF, API 684 requires no separation margin


def rpm_to_rad_s(rpm):
    """Shaft speed rev/min -> rad/s."""
    return np.asarray(rpm, dtype=float) * RAD_S_PER_RPM


def rad_s_to_rpm(omega):
    """Shaft speed rad/s -> rev/min."""
    return np.asarray(omega, dtype=float) / RAD_S_PER_RPM


@dataclass(frozen=True)
class BodeCurve:
    """1X (or nX) response of one channel versus speed.

    Attributes:
        speeds: (n,) shaft speed omega, rad/s, strictly monotonic (stored ascending).
        amplitude: (n,) vibration amplitude, m (0-peak, as ``OrderTrackResult.amplitude_0pk``).
        phase_deg: (n,) Bently phase lag, deg (any branch; unwrapped where differences count).
        channel: name of the channel (and order).
    """

    speeds: np.ndarray
    amplitude: np.ndarray
    phase_deg: np.ndarray
    channel: str = ""

    def __post_init__(self):
        s = finite_array("speeds", self.speeds, ndim=1)
        a = finite_array("amplitude", self.amplitude, ndim=1)
        p = finite_array("phase_deg", self.phase_deg, ndim=1)
        for name, arr in (("amplitude", a), ("phase_deg", p)):
            if arr.size != s.size:
                raise ValueError(f"{name}: has {arr.size} points, speeds has {s.size}")
        if s.size < 3:
            raise ValueError(f"speeds: a Bode curve needs at least 3 points, got {s.size}")
        if np.any(a < 0):
            raise ValueError(f"amplitude: must be >= 0 m, got min {a.min()!r}")
        step = np.diff(s)
        if np.all(step < 0):
            s, a, p = s[::-1], a[::-1], p[::-1]
        elif not np.all(step > 0):
            i = int(np.argmax(step <= 0 if step[0] > 0 else step >= 0))
            raise ValueError(
                f"speeds: must be strictly monotonic, but speeds[{i + 1}] = {s[i + 1]!r} "
                f"follows speeds[{i}] = {s[i]!r}"
            )
        object.__setattr__(self, "speeds", s)
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "phase_deg", p)

    @property
    def speeds_rpm(self) -> np.ndarray:
        """Speeds in rev/min."""
        return rad_s_to_rpm(self.speeds)

    @classmethod
    def from_rpm(cls, speeds_rpm, amplitude, phase_deg, channel: str = "") -> "BodeCurve":
        """Build from speeds in rev/min."""
        return cls(rpm_to_rad_s(finite_array("speeds_rpm", speeds_rpm, ndim=1)), amplitude, phase_deg, channel)


@dataclass(frozen=True)
class SeparationMargin:
    """Separation of a critical speed from the operating range (API 684), percent."""

    position: str  # "below", "above" or "within" the operating range
    margin_percent: float
    required_percent: float | None  # None when the AF is unknown
    passes: bool | None  # None when the AF is unknown

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class CriticalSpeed:
    """One resonance peak of a Bode curve. Speeds in rad/s, amplitude in the curve's unit (m)."""

    channel: str
    speed: float  # Nc, rad/s
    peak_amplitude: float
    n1: float | None  # lower half-power speed, rad/s; None if not in the measured range
    n2: float | None  # upper half-power speed, rad/s
    amplification_factor: float | None
    af_basis: str  # "two-sided", "one-sided: ..." or "unresolved: ..."
    phase_change_deg: float  # phase-lag change from N1 to N2 (band clipped to the data)
    separation: SeparationMargin | None = None
    speed_rpm: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "speed_rpm", float(rad_s_to_rpm(self.speed)))

    @property
    def af_two_sided(self) -> bool:
        return self.af_basis == "two-sided"

    def to_dict(self) -> dict:
        return asdict(self)


def separation_margin(critical_speed: float, n_min: float, n_max: float) -> tuple[str, float]:
    """(position, SM %) of a critical speed Nc relative to the operating range [N_min, N_max]."""
    nc = positive("critical_speed", critical_speed, "rad/s")
    n_min, n_max = _operating_range((n_min, n_max))
    if nc < n_min:
        return "below", 100.0 * (n_min - nc) / n_min
    if nc > n_max:
        return "above", 100.0 * (nc - n_max) / n_max
    below, above = 100.0 * (n_min - nc) / n_min, 100.0 * (nc - n_max) / n_max
    return "within", max(below, above)  # both <= 0: the (negative) margin to the nearer edge


def required_separation_margin(amplification_factor: float, position: str) -> float:
    """API 684 required separation margin, %, for a critical ``position`` the operating range."""
    af = positive("amplification_factor", amplification_factor)
    if position not in ("below", "above"):
        raise ValueError(f"position: must be 'below' or 'above', got {position!r}")
    if af < AF_MARGIN_THRESHOLD:
        return 0.0
    base = 17.0 * (1.0 - 1.0 / (af - 1.5))
    return min(16.0, base) if position == "below" else min(26.0, 10.0 + base)


def assess_margin(critical_speed: float, af: float | None, n_min: float, n_max: float) -> SeparationMargin:
    """Separation margin, the API 684 requirement and pass/fail for one critical speed."""
    position, sm = separation_margin(critical_speed, n_min, n_max)
    if af is None:
        return SeparationMargin(position, sm, None, None)
    rule = position
    if position == "within":
        rule = "below" if (n_min - critical_speed) / n_min >= (critical_speed - n_max) / n_max else "above"
    required = required_separation_margin(af, rule)
    if af < AF_MARGIN_THRESHOLD:  # critically damped: acceptable anywhere, even in range
        return SeparationMargin(position, sm, required, True)
    return SeparationMargin(position, sm, required, bool(position != "within" and sm >= required))


def find_critical_speeds(
    curve: BodeCurve,
    operating_range: tuple[float, float] | None = None,
    min_prominence: float = 0.1,
    smoothing_points: int = 0,
) -> list[CriticalSpeed]:
    """Critical speeds of a Bode curve, lowest first; empty if the curve has no peak.

    Args:
        curve: the Bode curve.
        operating_range: (N_min, N_max), rad/s, for the separation margin (optional).
        min_prominence: a peak must stand out by this fraction of the curve's largest
            amplitude above the higher of its two flanking minima (rejects noise bumps). A
            peak at the end of a run whose amplitude falls by less than that before the data
            ends is therefore not reported: the data cannot tell it from a rising flank.
        smoothing_points: if > 2, a Savitzky-Golay filter (quadratic, this many points, odd)
            smooths amplitude and phase before detection; use it on noisy measured curves.
    """
    if not 0.0 < min_prominence < 1.0:
        raise ValueError(f"min_prominence: must be in (0, 1), got {min_prominence!r}")
    if operating_range is not None:
        operating_range = _operating_range(operating_range)
    s = curve.speeds
    amp = _smooth("smoothing_points", curve.amplitude, smoothing_points)
    phase = _smooth("smoothing_points", np.unwrap(curve.phase_deg, period=360.0), smoothing_points)
    top = float(amp.max())
    if top <= 0.0:
        return []
    peaks = find_peaks(amp, prominence=min_prominence * top)
    valleys = [p + int(np.argmin(amp[p:q + 1])) for p, q in zip(peaks[:-1], peaks[1:])]
    lows = [0] + valleys
    highs = valleys + [s.size - 1]
    found = []
    for ip, lo, hi in zip(peaks, lows, highs):
        nc, peak = _refine_peak(s, amp, int(ip))
        threshold = HALF_POWER_RATIO * peak
        n1 = _crossing(s, amp, threshold, int(ip), lo)
        n2 = _crossing(s, amp, threshold, int(ip), hi)
        af, basis = _amplification_factor(nc, n1, n2, lo == 0, hi == s.size - 1)
        band = (s[lo] if n1 is None else n1, s[hi] if n2 is None else n2)
        dphase = float(np.interp(band[1], s, phase) - np.interp(band[0], s, phase))
        margin = None if operating_range is None else assess_margin(nc, af, *operating_range)
        found.append(CriticalSpeed(curve.channel, nc, peak, n1, n2, af, basis, dphase, margin))
    return found


def _operating_range(operating_range) -> tuple[float, float]:
    try:
        n_min, n_max = (float(v) for v in operating_range)
    except (TypeError, ValueError):
        raise ValueError(f"operating_range: must be (N_min, N_max) in rad/s, got {operating_range!r}") from None
    if not (np.isfinite(n_min) and np.isfinite(n_max) and 0.0 < n_min <= n_max):
        raise ValueError(
            f"operating_range: need 0 < N_min <= N_max (rad/s, finite), got ({n_min!r}, {n_max!r})"
        )
    return n_min, n_max


def _smooth(name: str, y: np.ndarray, points: int) -> np.ndarray:
    if int(points) != points or points < 0:
        raise ValueError(f"{name}: must be an integer >= 0, got {points!r}")
    if points <= 2:
        return y
    if points % 2 == 0 or points > y.size:
        raise ValueError(f"{name}: must be odd and <= the number of points ({y.size}), got {points}")
    from scipy.signal import savgol_filter   # lazy: scipy.signal, only for a smoothed curve, is most of a node's start

    return savgol_filter(y, int(points), 2, mode="interp")


def _refine_peak(s: np.ndarray, a: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex of the parabola through the peak sample and its neighbours (speed, amplitude)."""
    if i == 0 or i == s.size - 1:
        return float(s[i]), float(a[i])
    c2, c1, c0 = np.polyfit(s[i - 1:i + 2] - s[i], a[i - 1:i + 2], 2)
    if c2 >= 0.0:
        return float(s[i]), float(a[i])
    ds = -c1 / (2.0 * c2)
    if not s[i - 1] - s[i] <= ds <= s[i + 1] - s[i]:
        return float(s[i]), float(a[i])
    return float(s[i] + ds), float(c0 + c1 * ds + c2 * ds * ds)


def _crossing(s: np.ndarray, a: np.ndarray, threshold: float, peak: int, stop: int) -> float | None:
    """Speed where ``a`` first drops below ``threshold`` walking from ``peak`` to ``stop``
    (inclusive), linearly interpolated; None if it does not within the walk."""
    step = 1 if stop >= peak else -1
    walk = np.arange(peak, stop + step, step)
    below = np.flatnonzero(a[walk] < threshold)
    if below.size == 0 or below[0] == 0:
        return None
    j, prev = walk[below[0]], walk[below[0] - 1]
    frac = (a[prev] - threshold) / (a[prev] - a[j])
    return float(s[prev] + frac * (s[j] - s[prev]))


def _amplification_factor(nc, n1, n2, left_is_edge, right_is_edge) -> tuple[float | None, str]:
    missing_n1 = "N1 " + ("below the measured range" if left_is_edge else "merged with the lower peak")
    missing_n2 = "N2 " + ("above the measured range" if right_is_edge else "merged with the upper peak")
    if n1 is not None and n2 is not None:
        return nc / (n2 - n1), "two-sided"
    if n1 is not None:
        return nc / (2.0 * (nc - n1)), f"one-sided: {missing_n2}"
    if n2 is not None:
        return nc / (2.0 * (n2 - nc)), f"one-sided: {missing_n1}"
    return None, f"unresolved: {missing_n1}, {missing_n2}"
