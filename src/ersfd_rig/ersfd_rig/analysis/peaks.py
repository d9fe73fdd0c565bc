"""Prominent peaks of a sampled curve: ``scipy.signal.find_peaks(x, prominence=p)[0]``, exactly.

The critical-speed search needs only this one call of scipy.signal, whose import (with the
scipy.stats it pulls in) is most of an analysis node's start; here it is in a few numpy lines
and scipy's prominence walk compiled with numba (the analysis already loads numba).

Definitions (those of scipy.signal, Wikipedia "Topographic prominence"):

- a **peak** is a sample above its left neighbour and above the next sample that differs from
  it; a flat top (plateau) counts once, at its middle sample ``(first + last) // 2``; the first
  and last samples are never peaks;
- its **prominence** is ``x[peak] - max(left_min, right_min)``, where ``left_min`` is the lowest
  sample between the peak and the nearest sample to its left that is higher than the peak (or
  the curve's start), ``right_min`` likewise to the right.
"""
from __future__ import annotations

import numpy as np

from ersfd_rig.physics.kernel_cache import kernel


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the peaks of ``x`` (1-D), ascending, plateaus at their middle sample."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return np.zeros(0, dtype=np.intp)
    starts = np.flatnonzero(np.r_[True, x[1:] != x[:-1]])   # first sample of each run of equal values
    ends = np.r_[starts[1:] - 1, x.size - 1]
    v = x[starts]
    inner = np.arange(1, v.size - 1)   # a run holding the first or last sample is never a peak
    top = inner[(v[inner - 1] < v[inner]) & (v[inner + 1] < v[inner])]
    return (starts[top] + ends[top]) // 2


def prominences(x: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """The prominence of each of ``peaks`` (indices into ``x``), in the unit of ``x``."""
    return _prominences(np.ascontiguousarray(x, dtype=np.float64), np.asarray(peaks, dtype=np.int64))


@kernel
def _prominences(x, peaks):
    """scipy's walk: from each peak outward, sample by sample, until a higher sample or the end;
    compiled, as a noisy curve has hundreds of peaks and a Python step per sample is slow."""
    out = np.empty(peaks.size)
    for k in range(peaks.size):
        p = peaks[k]
        top = x[p]
        left_min = top
        i = p
        while i >= 0 and x[i] <= top:
            left_min = min(left_min, x[i])
            i -= 1
        right_min = top
        i = p
        while i < x.size and x[i] <= top:
            right_min = min(right_min, x[i])
            i += 1
        out[k] = top - max(left_min, right_min)
    return out


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the prominence kernel now, so that the first curve
    with a peak does not wait for the compiler (the analysis node calls this before it subscribes)."""
    find_peaks(np.array([0.0, 1.0, 0.0]), 0.0)


def find_peaks(x: np.ndarray, prominence: float) -> np.ndarray:
    """Indices of the peaks of ``x`` whose prominence is at least ``prominence`` (unit of ``x``)."""
    peaks = local_maxima(x)
    return peaks[prominences(x, peaks) >= prominence]
