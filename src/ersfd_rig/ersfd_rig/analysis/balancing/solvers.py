"""Correction solvers of influence-coefficient balancing: least squares and min-max.

The residual 1X after corrections W (N planes, complex) is ``R = A + H W`` (M points). Both
solvers are convention-free: they only use consistent complex arithmetic.

- Least squares (Goodman 1964): minimise sum_i w_i |R_i|^2. With D = diag(sqrt(w)),
  W = -pinv(D H) D A; for M = N and an invertible H this is the exact solution W = -H^-1 A.
  With per-plane limits |W_j| <= Wmax_j the constrained minimum is taken instead.
- Min-max (Foiles, Allaire and Gunter 2000): minimise max_i |R_i| subject to |W_j| <= Wmax_j.
  Over complex magnitudes this is a second-order cone programme; it is solved here in epigraph
  form, minimise t subject to t^2 >= |R_i|^2 and Wmax_j^2 >= |W_j|^2 (smooth quadratic
  constraints in the real and imaginary parts), by SLSQP from the least-squares answer pulled
  inside the mass limits. The problem is convex, so a converged SLSQP point is the optimum.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize


def residual(influence: np.ndarray, initial: np.ndarray, corrections: np.ndarray) -> np.ndarray:
    """R = A + H W, the 1X predicted with the corrections installed."""
    return np.asarray(initial, complex) + np.asarray(influence, complex) @ np.asarray(corrections, complex)


def _check(influence: np.ndarray, initial: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = np.atleast_2d(np.asarray(influence, dtype=complex))
    a = np.asarray(initial, dtype=complex).ravel()
    if h.shape[0] != a.size:
        raise ValueError(f"influence coefficients have {h.shape[0]} rows (points) but the initial 1X "
                         f"has {a.size} points")
    if h.shape[0] < h.shape[1]:
        raise ValueError(f"{h.shape[1]} correction planes need at least as many measurement points, "
                         f"got {h.shape[0]}")
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(a))):
        raise ValueError("influence coefficients and initial 1X must be finite")
    return h, a


def _limits(max_mass, n: int) -> np.ndarray | None:
    if max_mass is None:
        return None
    limits = np.asarray(max_mass, dtype=float).ravel()
    if limits.size != n or np.any(~np.isfinite(limits)) or np.any(~(limits > 0)):
        raise ValueError(f"max_mass = {limits.tolist()} must be {n} finite numbers > 0, one per plane")
    return limits


def _weights(weights, m: int) -> np.ndarray:
    w = np.ones(m) if weights is None else np.asarray(weights, dtype=float).ravel()
    if w.size != m or np.any(~np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"weights = {w.tolist()} must be {m} finite numbers >= 0, one per point")
    return w


def least_squares(influence: np.ndarray, initial: np.ndarray, weights: np.ndarray | None = None,
                  max_mass: np.ndarray | None = None) -> np.ndarray:
    """Corrections W minimising sum_i w_i |A_i + (H W)_i|^2; ``weights`` w_i >= 0 (default 1).

    With ``max_mass`` and an unconstrained answer beyond a limit, the same sum is minimised
    subject to |W_j| <= max_mass[j] (a convex quadratic programme with quadratic constraints,
    SLSQP from the answer pulled inside the limits)."""
    h, a = _check(influence, initial)
    d = np.sqrt(_weights(weights, a.size))
    w = -np.linalg.lstsq(d[:, None] * h, d * a, rcond=None)[0]
    limits = _limits(max_mass, h.shape[1])
    if limits is None or np.all(np.abs(w) <= limits):
        return w
    return _constrained(d[:, None] * h, d * a, limits, w, objective="sum")


def _pack(w: np.ndarray, t: float) -> np.ndarray:
    return np.concatenate([w.real, w.imag, [t]])


def min_max(influence: np.ndarray, initial: np.ndarray, max_mass: np.ndarray | None = None,
            weights: np.ndarray | None = None) -> np.ndarray:
    """Corrections W minimising max_i w_i |A_i + (H W)_i| with |W_j| <= ``max_mass[j]`` (None: no
    limit); ``weights`` w_i >= 0 (default 1) rate the points, e.g. by their alarm levels."""
    h, a = _check(influence, initial)
    w = _weights(weights, a.size)
    hw, aw = w[:, None] * h, w * a
    return _constrained(hw, aw, _limits(max_mass, h.shape[1]), least_squares(hw, aw), objective="max")


def _constrained(h: np.ndarray, a: np.ndarray, limits, start: np.ndarray, objective: str,
                 tol: float = 1e-12) -> np.ndarray:
    """SLSQP on x = [Re W, Im W, t], scaled to the largest 1X and the start's largest mass.

    objective "max": minimise t subject to t^2 >= |R_i|^2 (the min-max epigraph);
    "sum": minimise sum |R_i|^2 (t unused). Both subject to |W_j|^2 <= limit_j^2."""
    n = h.shape[1]
    scale_r = max(float(np.max(np.abs(a))), 1e-300)
    scale_w = max(float(np.max(np.abs(start))), 1e-300)
    hs, as_ = h * (scale_w / scale_r), a / scale_r
    lim = None if limits is None else limits / scale_w
    w0 = start / scale_w
    if lim is not None:
        w0 = w0 * np.minimum(1.0, 0.999 * lim / np.maximum(np.abs(w0), 1e-300))

    def unpack(x):
        return x[:n] + 1j * x[n:2 * n], x[-1]

    def r_of(x):
        return as_ + hs @ unpack(x)[0]

    def r2_jac(x):
        # d|r_i|^2/d(Re w) = 2 Re(conj(r) H), d/d(Im w) = -2 Im(conj(r) H)
        g = np.conj(r_of(x))[:, None] * hs
        return np.hstack([2 * g.real, -2 * g.imag])

    constraints = []
    if objective == "max":
        fun, jac = (lambda x: x[-1]), (lambda x: np.eye(x.size)[-1])
        constraints.append(dict(type="ineq", fun=lambda x: x[-1] ** 2 - np.abs(r_of(x)) ** 2,
                                jac=lambda x: np.hstack([-r2_jac(x), 2 * x[-1] * np.ones((as_.size, 1))])))
    else:
        fun = lambda x: float(np.sum(np.abs(r_of(x)) ** 2))
        jac = lambda x: np.concatenate([r2_jac(x).sum(axis=0), [0.0]])
    if lim is not None:
        constraints.append(dict(
            type="ineq", fun=lambda x: lim ** 2 - np.abs(unpack(x)[0]) ** 2,
            jac=lambda x: np.hstack([np.diag(-2 * x[:n]), np.diag(-2 * x[n:2 * n]), np.zeros((n, 1))])))
    t0 = float(np.max(np.abs(as_ + hs @ w0))) * 1.01 + 1e-12
    result = minimize(fun, np.concatenate([w0.real, w0.imag, [t0]]), jac=jac, method="SLSQP",
                      constraints=constraints, options=dict(maxiter=1000, ftol=tol))
    if not result.success:
        raise RuntimeError(f"balancing with mass limits did not converge: {result.message}")
    return unpack(result.x)[0] * scale_w
