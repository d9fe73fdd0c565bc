"""PNG figures of a fit (matplotlib, Agg): measured against fitted 1X, Bode and polar.

Views import no physics: the caller passes finished arrays in the units drawn (speeds [rpm],
complex 1X vectors [um pk-pk] per channel, measured and fitted). Bode: amplitude [um pk-pk] and phase lag [deg]
against rpm, one column per channel; polar: the 1X vector's tip in the plane (x: real, y:
imaginary part, um pk-pk), the machinery convention of a lag measured against rotation.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


DPI = 110
MEASURED = dict(color="tab:blue", marker=".", ms=3, ls="none", label="measured")
FITTED = dict(color="black", lw=1.2, label="fitted model")


def _lag_deg(c: np.ndarray) -> np.ndarray:
    return np.degrees(np.mod(-np.angle(c), 2 * np.pi))


def bode_figure(rpm, channels, measured, fitted, path: Path, title: str = "") -> Path:
    """Amplitude and phase lag of every channel, measured dots and the fitted line."""
    n = len(channels)
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n + 1, 6), sharex=True, squeeze=False, constrained_layout=True)
    for j, name in enumerate(channels):
        amp, ph = axes[0, j], axes[1, j]
        amp.plot(rpm, np.abs(measured[j]), **MEASURED)
        amp.plot(rpm, np.abs(fitted[j]), **FITTED)
        ph.plot(rpm, _lag_deg(measured[j]), **MEASURED)
        ph.plot(rpm, _lag_deg(fitted[j]), **FITTED)
        amp.set_title(name)
        ph.set_xlabel("speed [rpm]")
        amp.grid(True, alpha=0.3)
        ph.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("1X [um pk-pk]")
    axes[1, 0].set_ylabel("phase lag [deg]")
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return Path(path)


def polar_figure(channels, measured, fitted, path: Path, title: str = "") -> Path:
    """The 1X vectors of every channel in the plane, measured dots and the fitted line."""
    n = len(channels)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 1, 3.8), squeeze=False, constrained_layout=True)
    for j, name in enumerate(channels):
        ax = axes[0, j]
        m, f = np.asarray(measured[j]), np.asarray(fitted[j])
        ax.plot(m.real, m.imag, **MEASURED)
        ax.plot(f.real, f.imag, **FITTED)
        ax.plot([0], [0], "k+")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(name)
        ax.set_xlabel("Re 1X [um pk-pk]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("Im 1X [um pk-pk]")
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return Path(path)
