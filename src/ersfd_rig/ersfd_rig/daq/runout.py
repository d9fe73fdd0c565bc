"""Slow-roll compensation: the 1X vector measured in a low speed band, subtracted from every sample.

At slow roll the rotor's dynamic response is negligible, so what the probes read at 1X there is
runout (electrical and mechanical, fixed to the shaft's angle). With the order tracker's
convention x_1(phi) = Re(C e^{i phi}) (analysis/order_tracking.py), the band's vector is the
phi-weighted mean of the demodulated signal,

    C = 2 sum_k x_k e^{-i phi_k} dphi_k / sum_k dphi_k       [m],

over the whole revolutions whose keyphasor pulses lie in the band (phi from the first such
pulse's to the last's: whole turns, so neither the DC nor a part turn leaks into C),

and the compensated signal is x - Re(C e^{i phi}), as a monitoring system's slow-roll
compensation does for the 1X vector at every speed. The DC of each channel is removed first
(probe_conversion), so the mean does not leak into C.
"""
from __future__ import annotations

import numpy as np


class RunoutEstimator:
    """Accumulates C per channel over the samples with phi in [phi_from, phi_to) [rad]."""

    def __init__(self, channels: int, phi_from: float, phi_to: float):
        self.phi_from, self.phi_to = phi_from, phi_to
        self._sum = np.zeros(channels, dtype=complex)
        self._weight = 0.0
        self._last_phi: float | None = None

    def feed(self, d: np.ndarray, phi: np.ndarray, omega: np.ndarray) -> None:
        prev = phi[0] if self._last_phi is None else self._last_phi
        dphi = np.diff(phi, prepend=prev)
        self._last_phi = float(phi[-1])
        inside = (phi >= self.phi_from) & (phi < self.phi_to)
        if not inside.any():
            return
        w = dphi[inside]
        self._sum += (d[:, inside] * np.exp(-1j * phi[inside])) @ w
        self._weight += float(w.sum())

    @property
    def revolutions(self) -> float:
        return self._weight / (2.0 * np.pi)

    @property
    def vectors(self) -> np.ndarray:
        """(channels,) complex C [m]; zeros when the band held no samples."""
        return 2.0 * self._sum / self._weight if self._weight > 0 else np.zeros_like(self._sum)


def subtract(d: np.ndarray, phi: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """d - Re(C e^{i phi}) per channel (d: (channels, n) m)."""
    return d - np.real(vectors[:, None] * np.exp(1j * phi)[None, :])
