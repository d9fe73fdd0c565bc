"""The elastic ring's state sequence of a run: the fraction of time in each contact state
(paper eq. 1-5: suspension, inner bosses, outer bosses, both) against the shaft speed, from the
BearingForces samples (their ``contact_state``), each sample placed at the speed the probe
blocks had at its time."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ersfd_rig.physics.ring_states import CONTACT_STATE_LABELS

DEFAULT_BINS = 40


@dataclass(frozen=True)
class StateSequence:
    """``edges`` (n + 1,) rad/s speed bins; ``fractions`` (4, n) [-] per contact-state code (columns
    sum to 1 where a bin has samples, else 0); ``counts`` (n,) samples per bin; ``labels`` the
    states' display names."""

    edges: np.ndarray
    fractions: np.ndarray
    counts: np.ndarray
    labels: tuple = CONTACT_STATE_LABELS

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])


def sample_speeds(sample_times: np.ndarray, times: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    """Shaft speed [rad/s] at ``sample_times`` [s], interpolated in the probe blocks' (times, speeds)."""
    order = np.argsort(times, kind="stable")
    return np.interp(sample_times, times[order], speeds[order])


def state_sequence(states: np.ndarray, speeds: np.ndarray, bins: int = DEFAULT_BINS) -> StateSequence:
    """Fraction of samples in each contact state per speed bin (``bins`` equal bins over the
    samples' speed range [rad/s])."""
    states = np.asarray(states, dtype=int)
    speeds = np.asarray(speeds, dtype=float)
    if states.shape != speeds.shape:
        raise ValueError(f"states {states.shape} and speeds {speeds.shape} must have the same shape")
    if bins < 1:
        raise ValueError(f"bins = {bins!r} must be >= 1")
    n_states = len(CONTACT_STATE_LABELS)
    if states.size == 0:
        return StateSequence(np.zeros(bins + 1), np.zeros((n_states, bins)), np.zeros(bins, dtype=int))
    lo, hi = float(speeds.min()), float(speeds.max())
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, bins + 1)
    index = np.clip(np.searchsorted(edges, speeds, side="right") - 1, 0, bins - 1)
    counts = np.bincount(index, minlength=bins)
    fractions = np.zeros((n_states, bins))
    for code in range(n_states):
        fractions[code] = np.bincount(index[states == code], minlength=bins)
    fractions = np.divide(fractions, counts, out=np.zeros_like(fractions), where=counts > 0)
    return StateSequence(edges, fractions, counts)


def history_state_sequence(history, bins: int = DEFAULT_BINS) -> StateSequence:
    """:func:`state_sequence` of a session's history (``forces``: ForceSample s; ``waveforms()``:
    the probe blocks' times and speeds, which place each sample at its speed)."""
    forces = history.forces
    states = np.array([f.contact_state for f in forces], dtype=int)
    times = np.array([f.t for f in forces], dtype=float)
    t, w, _ = history.waveforms()
    speeds = sample_speeds(times, t, w) if t.size else np.zeros(times.size)
    return state_sequence(states, speeds, bins)
