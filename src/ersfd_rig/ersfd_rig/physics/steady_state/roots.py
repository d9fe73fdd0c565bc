"""Every root of a steady orbit's scalar amplitude equation (the shared root finder of the solvers).

Harmonic balance and single-mode averaging both reduce to one real equation per speed,
``r(e) = e |1 + k_f(e) H| - |G| = 0`` (H: receptance [m/N], G: unbalance response [m]). Every
root in (0, e_max) is found: a fine grid in e (denser towards the squeezed clearance c_s), local
extrema checked for root pairs hidden between grid points, each bracket closed by brentq. A root
with e >= c_s sits in the rub region, where the film force function supplies the contact force,
so e_max grows beyond c_s until the residual is positive; nothing here returns NaN.
"""
from __future__ import annotations

import functools
from typing import Callable

import numpy as np
import scipy.optimize

def _residual(kf, H: complex, G: complex, e):
    """r(e) = e |1 + k_f(e) H| - |G| [m]: zero on a steady circular orbit."""
    return np.asarray(e) * np.abs(1.0 + kf(e) * H) - abs(G)


def _scalar_residual(kf, H: complex, G: complex) -> Callable[[float], float]:
    """r(e) of :func:`_residual` for one e [m], through ``kf.scalar`` when the film has a scalar
    path (the same kernel without the array wrapping: the same numbers, faster)."""
    scalar = getattr(kf, "scalar", None)
    if scalar is None:
        return lambda v: float(_residual(kf, H, G, v))
    g = abs(G)
    return lambda v: v * abs(1.0 + scalar(v) * H) - g


@functools.lru_cache(maxsize=8)
def _root_grid(grid_points: int) -> tuple[np.ndarray, np.ndarray]:
    """(eps grid in (0, 1), extension factors beyond 1) of :func:`amplitude_roots` (read-only)."""
    eps = np.concatenate([np.linspace(1e-4, 0.95, grid_points),
                          1.0 - np.geomspace(0.05, 1e-5, grid_points // 4)[1:]])
    extension = 1.0 + np.geomspace(1e-5, 1.0, 40)
    eps.flags.writeable = False
    extension.flags.writeable = False
    return eps, extension


def amplitude_roots(kf: Callable, H: complex, G: complex, clearance: float,
                    grid_points: int = 400) -> np.ndarray:
    """All roots e [m] of ``e |1 + k_f(e) H| = |G|`` on (0, e_max), ascending.

    ``kf``: vectorised k_f(e) [N/m]; ``clearance`` [m], the squeezed clearance c_s, scales the grid
    (denser towards e = c_s); e_max grows beyond c_s into the rub region until the residual is positive.
    """
    return residual_roots(lambda e: _residual(kf, H, G, e), abs(G), clearance, grid_points,
                          scalar=_scalar_residual(kf, H, G))


def residual_roots(residual: Callable, response: float, clearance: float, grid_points: int = 400,
                   scalar: Callable[[float], float] | None = None) -> np.ndarray:
    """All roots x [m] of a vectorised amplitude residual r(x) [m] on (0, x_max), ascending
    (:func:`amplitude_roots`' grid and bracketing; ``response`` |G| [m] only names the error;
    ``scalar``: r for one x, if faster than the vectorised one)."""
    c = clearance
    eps, extension = _root_grid(grid_points)
    e = eps * c
    r = residual(e)
    factor = 1.0
    while r[-1] <= 0.0:
        if factor > 1e4:
            raise ValueError(f"no steady orbit below e = {e[-1]:.3g} m: the unbalance response "
                             f"|G_u| = {response:.3g} m is beyond the rub model's reach")
        e_new = c * factor * extension
        e = np.concatenate([e, e_new])
        r = np.concatenate([r, residual(e_new)])
        factor *= 2.0
    f = scalar if scalar is not None else (lambda v: float(residual(np.asarray(v))))
    brackets = []
    negative = r <= 0.0
    # sign changes between grid points, and (where the sign does not change) interior local
    # extrema on the wrong side of zero, which may hide a root pair between grid points
    change = negative[:-1] != negative[1:]
    inner = np.zeros(len(e) - 1, dtype=bool)
    mid = r[1:-1]
    is_min = (mid > 0) & (mid < r[:-2]) & (mid <= r[2:])
    is_max = (mid <= 0) & (mid > r[:-2]) & (mid >= r[2:])
    inner[1:] = is_min | is_max
    for i in np.flatnonzero(change | inner):
        if change[i]:
            brackets.append((e[i], e[i + 1]))
        else:
            # a root pair between grid points: a local minimum above zero or maximum below zero
            lo, hi = e[i - 1], e[i + 1]
            sign = 1.0 if is_min[i - 1] else -1.0
            opt = scipy.optimize.minimize_scalar(lambda v: sign * f(v), bounds=(lo, hi),
                                                 method="bounded", options=dict(xatol=1e-12 * c))
            if opt.fun < 0:  # f crosses zero at the extremum: two roots
                brackets += [(lo, opt.x), (opt.x, hi)]
    roots = [scipy.optimize.brentq(f, a, b, xtol=1e-14 * c, rtol=1e-13) for a, b in brackets]
    return np.unique(np.round(np.asarray(roots) / (1e-12 * c)) * (1e-12 * c))
