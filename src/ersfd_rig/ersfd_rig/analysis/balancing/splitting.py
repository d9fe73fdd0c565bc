"""Splitting a correction onto fixed positions: N holes (or blades) at given angles, weights
from a set of available masses.

The ideal correction W (complex, mass@angle) is replaced by at most two weights, m_a at hole a
and m_b at hole b (m from the available weights, 0 allowed: one weight), with vector error
e = |m_a exp(j th_a) + m_b exp(j th_b) - W|. Of the splits with e within ``tolerance`` |W|
(default 2 %: the residual 1X a split adds, as a fraction of the original) the one with the
least total mass is taken, as a field engineer would (two large weights far apart that
nearly cancel add mass for nothing); when none is that close, the split of least e. The
search is exhaustive over hole pairs and weight pairs (N^2 K^2 candidates; a rig has tens of
holes and a weight box tens of sizes). With continuous weights the two holes bracketing W would take the classic vector split
m_a = |W| sin(th_b - th) / sin(th_b - th_a), m_b = |W| sin(th - th_a) / sin(th_b - th_a).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ersfd_rig.analysis.balancing.notation import angle_deg, format_vector


@dataclass(frozen=True)
class Placement:
    """One weight of a split: ``mass`` at hole ``hole`` (index into the hole angles), ``angle_deg``."""

    hole: int
    angle_deg: float
    mass: float

    def to_dict(self) -> dict:
        return dict(hole=self.hole + 1, angle_deg=self.angle_deg, mass=self.mass)


@dataclass(frozen=True)
class Split:
    """A correction split onto holes: the placements, the vector they add up to and its error."""

    target: complex
    placements: tuple
    installed: complex

    @property
    def error(self) -> float:
        """|installed - target| in the mass unit."""
        return abs(self.installed - self.target)

    def to_dict(self) -> dict:
        return dict(placements=[p.to_dict() for p in self.placements],
                    installed=dict(mass=abs(self.installed), angle_deg=angle_deg(self.installed)),
                    error=self.error, target=format_vector(self.target))


def _choose(err: np.ndarray, mass: np.ndarray, limit: float) -> tuple:
    close = err <= limit
    if not np.any(close):
        return np.unravel_index(int(np.argmin(err)), err.shape)
    cost = np.where(close, mass + 1e-9 * err, np.inf)
    return np.unravel_index(int(np.argmin(cost)), err.shape)


def split_correction(target: complex, hole_angles_deg, weights, tolerance: float = 0.02) -> Split:
    """The one- or two-weight split of ``target`` onto holes at ``hole_angles_deg`` [deg] with
    weights from ``weights`` (available masses, same unit as target, > 0): the least total mass
    within ``tolerance`` |target| of it, else the least error."""
    holes = np.asarray(hole_angles_deg, dtype=float).ravel()
    masses = np.asarray(weights, dtype=float).ravel()
    if holes.size < 1 or not np.all(np.isfinite(holes)):
        raise ValueError(f"hole_angles_deg = {holes.tolist()} must be a non-empty list of angles in deg")
    if masses.size < 1 or not np.all(np.isfinite(masses)) or np.any(masses <= 0):
        raise ValueError(f"weights = {masses.tolist()} must be a non-empty list of masses > 0")
    options = np.concatenate([[0.0], masses])
    unit = np.exp(1j * np.radians(holes))
    # every (hole a, weight at a) with (hole b > a, weight at b); weight 0: a single weight
    at = options[None, :] * unit[:, None]                       # (N, K+1)
    a_idx, b_idx = np.triu_indices(holes.size, k=1)
    if holes.size == 1:
        candidates = at[0, :]
        (k,) = _choose(np.abs(candidates - target), options, tolerance * abs(target))
        chosen = [(0, options[k])] if k else []
        installed = candidates[k]
    else:
        pairs = at[a_idx][:, :, None] + at[b_idx][:, None, :]  # (P pairs, K+1, K+1)
        err = np.abs(pairs - target)
        mass = np.broadcast_to(options[:, None] + options[None, :], err.shape)
        p, ka, kb = _choose(err, mass, tolerance * abs(target))
        chosen = [(int(a_idx[p]), options[ka]), (int(b_idx[p]), options[kb])]
        chosen = [(h, m) for h, m in chosen if m > 0]
        installed = complex(pairs[p, ka, kb])
    placements = tuple(Placement(h, float(holes[h] % 360.0), float(m)) for h, m in chosen)
    return Split(complex(target), placements, complex(installed))
