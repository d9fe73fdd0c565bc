"""The settled 1X vector of each probe channel at a constant speed, and the dwell rule.

1X of a channel: with samples x_n at shaft angles phi_n (from the keyphasor mark, phi growing
with rotation), the X with x = Re(X e^{i phi}) + DC (:func:`one_x`). For a forward orbit
u = U e^{i phi} seen by a probe at angle theta, X = U e^{-i theta}: arg X is the rotor-fixed
angle of the high spot (from the keyphasor mark, with rotation) less the probe's angle, the
frame and sense of the plane masses' angle_deg, so a mass and the 1X it causes are in one
convention (and a trial's influence coefficient is the rig's transfer, not a sign flip of it).

Dwell rule (when is the response settled): at the balance speed, read the 1X over successive
windows of ``revolutions`` turns (default 10) after ``min_dwell`` (default 1 s, the transient of
the speed change); the response is settled when two successive windows differ by less than
``tolerance`` (default 0.5 %) of the largest 1X in the window, in every channel; at most
``max_dwell`` (default 30 s) of dwell, after which the last window is taken and marked
unsettled. The first mode of Table 1's rig decays with zeta1 = 0.02 at w1 = 123 rad/s
(time constant 0.4 s), so 0.5 % takes about 2 s; the squeeze film's damping shortens it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ersfd_rig.physics.units import TWO_PI


def one_x(x: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """(C,) complex 1X [m] of signals ``x`` (C, n) [m] at shaft angles ``phi`` (n,) [rad].

    Least squares of x = a cos(phi) + b sin(phi) + d per channel, X = a - i b (so that
    x = Re(X e^{i phi}) + d): exact for a 1X sinusoid over any span, blind to a DC gap, and,
    over whole revolutions of uniform samples, the DFT's 2 mean(x e^{-i phi}); it takes the
    samples of several blocks with gaps between them alike. The samples must span at least one
    revolution."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    phi = np.asarray(phi, dtype=float)
    span = (phi.max() - phi.min()) / TWO_PI if phi.size else 0.0
    if span < 1.0 - 1e-9:
        raise ValueError(f"1X needs samples over at least one revolution; they cover {span:.3g}")
    basis = np.stack([np.cos(phi), np.sin(phi), np.ones_like(phi)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, x.T, rcond=None)
    return coef[0] - 1j * coef[1]


@dataclass(frozen=True)
class DwellRule:
    """When the 1X at a balance speed counts as settled (module docstring)."""

    revolutions: int = 10
    min_dwell: float = 1.0        # s
    tolerance: float = 0.005      # fraction of the largest 1X
    max_dwell: float = 30.0       # s

    def window(self, omega: float) -> float:
        """Duration [s] of one reading window at ``omega`` [rad/s]."""
        return self.revolutions * TWO_PI / omega

    def settled(self, previous: np.ndarray | None, current: np.ndarray) -> bool:
        if previous is None:
            return False
        scale = max(float(np.max(np.abs(current))), 1e-300)
        return float(np.max(np.abs(current - previous))) <= self.tolerance * scale


@dataclass(frozen=True)
class SpeedReading:
    """The settled 1X (C,) [m] of every channel at ``omega`` [rad/s], after ``dwell`` [s]."""

    omega: float
    vectors: np.ndarray
    dwell: float
    settled: bool


def settle(read_window, omega: float, rule: DwellRule) -> SpeedReading:
    """Call ``read_window(duration)`` -> (x (C, n), phi (n,)) for successive windows at ``omega``
    until the 1X settles by ``rule``; the first ``min_dwell`` is read and discarded."""
    read_window(rule.min_dwell)
    dwell, previous = rule.min_dwell, None
    while True:
        x, phi = read_window(rule.window(omega))
        dwell += rule.window(omega)
        current = one_x(x, phi)
        if rule.settled(previous, current) or dwell >= rule.max_dwell:
            return SpeedReading(float(omega), current, dwell, rule.settled(previous, current))
        previous = current
