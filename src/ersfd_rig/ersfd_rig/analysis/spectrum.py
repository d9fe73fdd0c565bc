"""Full spectrum of a probe pair and cascade (waterfall) of full spectra over a run.

The full spectrum is the FFT of the complex orbit z = x + i y (machine x/y, m; see orbit.py
for probe rotation). Positive frequencies are forward whirl (rotation sense, x towards y),
negative frequencies backward whirl. Scaling is amplitude-correct: a component
r exp(i 2 pi f t) lying on a bin gives |Z| = r at +f, i.e. Z = sum(w z e^{-i..}) / sum(w).
A circular forward orbit of radius r shows r at +f and ~0 at -f; a straight-line
oscillation of 0-peak amplitude A shows A/2 on each side. Off-bin tones lose amplitude to
scalloping unless a flat-top window is used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ._validate import finite_array, positive, same_length

UNIFORM_SAMPLING_RTOL = 1e-6  # allowed relative spread of the sample interval


@dataclass(frozen=True)
class FullSpectrum:
    """Full spectrum: ``coefficients[..., j]`` is the complex amplitude (m) at frequency_hz[j]."""

    frequency_hz: np.ndarray  # (n,) ascending; < 0 backward, > 0 forward, Hz
    coefficients: np.ndarray  # (..., n) complex, m

    @property
    def amplitude(self) -> np.ndarray:
        """|coefficients|, m."""
        return np.abs(self.coefficients)

    @property
    def angular_frequency(self) -> np.ndarray:
        """Frequencies in rad/s."""
        return 2.0 * np.pi * self.frequency_hz

    def amplitude_at(self, frequency_hz: float) -> np.ndarray:
        """Amplitude (m) of the bin nearest ``frequency_hz`` (signed: < 0 is backward)."""
        return self.amplitude[..., int(np.argmin(np.abs(self.frequency_hz - frequency_hz)))]


@dataclass(frozen=True)
class Cascade:
    """Full spectra at successive speeds of a run-up or coast-down.

    Attributes:
        speeds: (n_spectra,) mean shaft speed over each spectrum's segment, rad/s.
        t_mid: (n_spectra,) time at the middle of each segment, s.
        frequency_hz: (n_fft,) ascending signed frequencies, Hz.
        amplitude: (n_spectra, n_fft) amplitude-correct full-spectrum amplitude, m.
    """

    speeds: np.ndarray
    t_mid: np.ndarray
    frequency_hz: np.ndarray
    amplitude: np.ndarray

    @property
    def orders(self) -> np.ndarray:
        """(n_spectra, n_fft) each bin's frequency as a multiple of the shaft speed (signed)."""
        if np.any(self.speeds <= 0):
            raise ValueError(f"speeds: orders need shaft speeds > 0 rad/s, min is {self.speeds.min()!r}")
        return 2.0 * np.pi * self.frequency_hz[None, :] / self.speeds[:, None]


def periodic_hann(n: int) -> np.ndarray:
    """The periodic (DFT-even) Hann window of ``n`` samples, w[k] = 0.5 - 0.5 cos(2 pi k / n),
    k = 0..n-1: ``scipy.signal.get_window("hann", n)``, in closed form."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)


def _window(window: str, n: int) -> np.ndarray:
    """The ``window`` of ``n`` samples, DFT-even (``fftbins=True``). The default Hann is computed
    here: a live analysis node's first cascade spectrum comes during the ramp, and importing
    scipy.signal there would stall the probe stream the simulator waits for."""
    if window == "hann":
        return periodic_hann(n)
    from scipy.signal import get_window   # lazy: scipy.signal is most of an analysis node's start, a cascade is not

    try:
        return get_window(window, n, fftbins=True)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"window: {window!r} is not a scipy.signal window name ({exc})") from None


def _spectra(z: np.ndarray, sample_rate: float, window: str) -> FullSpectrum:
    n = z.shape[-1]
    w = _window(window, n)
    coeff = np.fft.fftshift(np.fft.fft(z * w, axis=-1), axes=-1) / w.sum()
    freq = np.fft.fftshift(np.fft.fftfreq(n, d=1.0 / sample_rate))
    return FullSpectrum(frequency_hz=freq, coefficients=coeff)


def _orbit(x, y) -> np.ndarray:
    x = finite_array("x", x, ndim=1)
    y = finite_array("y", y, ndim=1)
    same_length("x", x.size, y=y)
    return x + 1j * y


def full_spectrum(x, y, sample_rate: float, window: str = "hann") -> FullSpectrum:
    """Full spectrum of machine-x and -y displacement (m) sampled at ``sample_rate`` (Hz)."""
    z = _orbit(x, y)
    if z.size < 2:
        raise ValueError(f"x: need at least 2 samples, got {z.size}")
    return _spectra(z, positive("sample_rate", sample_rate, "Hz"), window)


def cascade(t, omega, x, y, n_fft: int, hop: int | None = None, window: str = "hann",
            speed_step: float = 0.0) -> Cascade:
    """Cascade of full spectra over a run.

    Args:
        t: (n,) uniformly spaced sample times, s.
        omega: (n,) shaft speed, rad/s.
        x, y: (n,) machine-x and -y displacement, m.
        n_fft: samples per spectrum.
        hop: samples between segment starts (default n_fft: no overlap).
        window: scipy.signal window name.
        speed_step: keep a spectrum only when its speed differs by at least this (rad/s)
            from the last kept one, as analysers sample a run every delta-rpm (0: keep all).
    """
    t = finite_array("t", t, ndim=1)
    omega = finite_array("omega", omega, ndim=1)
    z = _orbit(x, y)
    same_length("t", t.size, omega=omega, x=z)
    if int(n_fft) != n_fft or not 2 <= n_fft <= t.size:
        raise ValueError(f"n_fft: must be an integer in 2..{t.size} (record length), got {n_fft!r}")
    n_fft = int(n_fft)
    hop = n_fft if hop is None else hop
    if int(hop) != hop or hop < 1:
        raise ValueError(f"hop: must be an integer >= 1, got {hop!r}")
    if speed_step < 0 or not np.isfinite(speed_step):
        raise ValueError(f"speed_step: must be finite and >= 0 rad/s, got {speed_step!r}")
    dt = np.diff(t)
    mean_dt = dt.mean()
    if mean_dt <= 0 or np.max(np.abs(dt - mean_dt)) > UNIFORM_SAMPLING_RTOL * mean_dt:
        raise ValueError(
            f"t: must be uniformly spaced (relative spread <= {UNIFORM_SAMPLING_RTOL:g}); "
            f"intervals range {dt.min()!r}..{dt.max()!r} s"
        )
    segments = sliding_window_view(z, n_fft)[::int(hop)]
    speeds = sliding_window_view(omega, n_fft)[::int(hop)].mean(axis=1)
    t_mid = sliding_window_view(t, n_fft)[::int(hop)][:, [0, -1]].mean(axis=1)
    keep = [0]
    for i in range(1, speeds.size):
        if abs(speeds[i] - speeds[keep[-1]]) >= speed_step:
            keep.append(i)
    spectra = _spectra(segments[keep], 1.0 / mean_dt, window)
    return Cascade(speeds=speeds[keep], t_mid=t_mid[keep], frequency_hz=spectra.frequency_hz,
                   amplitude=spectra.amplitude)
