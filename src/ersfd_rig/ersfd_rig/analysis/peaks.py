"""Prominent peaks of a sampled curve: ``scipy.signal.find_peaks(x, prominence=p)[0]``, exactly.

The critical-speed search needs only this one call of scipy.signal, whose import (with the
scipy.stats it pulls in) is most of an analysis node's start; here it is in a few numpy lines.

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
    x = np.asarray(x, dtype=float)
    out = np.empty(len(peaks))
    for k, p in enumerate(peaks):
        higher_left = np.flatnonzero(x[:p] > x[p])
        higher_right = np.flatnonzero(x[p + 1:] > x[p])
        lo = higher_left[-1] + 1 if higher_left.size else 0
        hi = p + 1 + higher_right[0] if higher_right.size else x.size
        out[k] = x[p] - max(x[lo:p + 1].min(), x[p:hi].min())
    return out


def find_peaks(x: np.ndarray, prominence: float) -> np.ndarray:
    """Indices of the peaks of ``x`` whose prominence is at least ``prominence`` (unit of ``x``)."""
    peaks = local_maxima(x)
    return peaks[prominences(x, peaks) >= prominence]
