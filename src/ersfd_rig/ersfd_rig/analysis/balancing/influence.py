"""Influence coefficients from a reference run and trial runs (the influence-coefficient method).

With A the reference 1X at M measurement points (probe x speed) and T_k the 1X of the run with
trial mass m_k (complex, mass@angle) in plane k, the influence coefficient of plane k is

    H[:, k] = (T_k - T_prev) / m_k,

T_prev = A when each trial was removed before the next run (the usual procedure), and
T_prev = T_{k-1} when each trial stayed on for the later runs (``keep_trial``). A slow-roll
vector S (the 1X of runout and bow at a speed too low for unbalance to act) is subtracted from
every measured vector first: it cancels in H but not in A, the vibration to remove.
"""
from __future__ import annotations

import numpy as np


def influence_from_trials(initial: np.ndarray, responses: np.ndarray, trial_masses: np.ndarray,
                          keep_trial: bool = False) -> np.ndarray:
    """H [response unit / mass unit], (M points x N planes), from ``initial`` (M,), ``responses``
    (N runs x M points, run k with trial k) and ``trial_masses`` (N,), all complex."""
    initial = np.asarray(initial, dtype=complex)
    responses = np.atleast_2d(np.asarray(responses, dtype=complex))
    masses = np.asarray(trial_masses, dtype=complex)
    if responses.shape != (masses.size, initial.size):
        raise ValueError(f"trial responses have shape {responses.shape}, expected {masses.size} runs x "
                         f"{initial.size} points (one run per trial mass, one 1X per point)")
    zero = np.flatnonzero(np.abs(masses) == 0)
    if zero.size:
        raise ValueError(f"trial mass of plane {zero[0] + 1} is 0; a trial mass must be > 0")
    before = np.vstack([initial, responses[:-1]]) if keep_trial else np.broadcast_to(initial, responses.shape)
    change = responses - before
    flat = np.flatnonzero(np.all(np.abs(change) == 0, axis=1))
    if flat.size:
        raise ValueError(f"trial run {flat[0] + 1} did not change the 1X at any point: its influence "
                         f"coefficients are 0 and the plane cannot be balanced; use a larger trial mass")
    return (change / masses[:, None]).T


def subtract_slow_roll(vectors: np.ndarray, slow_roll: np.ndarray | None) -> np.ndarray:
    """``vectors`` (..., M) minus the slow-roll vector per point (M,), or unchanged when None."""
    vectors = np.asarray(vectors, dtype=complex)
    return vectors if slow_roll is None else vectors - np.asarray(slow_roll, dtype=complex)
