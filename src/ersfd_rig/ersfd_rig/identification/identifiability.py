"""Identifiability of a fit from its Jacobian's singular values.

**Identifiability.** From the singular values of the weighted Jacobian: ``condition`` is
s_max / s_min in the fit's coordinates. The directions are the right singular vectors of the
Jacobian with unit columns (each key's sensitivity normalised, so the answer depends neither on
units nor on the noise), mapped back to the fit's coordinates; the smallest such singular
value's inverse is Brun, Reichert and Kuensch's (2001) collinearity index. A direction is
*poorly determined* when its singular value is below 1 / :data:`COLLINEARITY_LIMIT` (the
response's change along it is compensated to within 10 % by the other keys: collinear, however
small the noise). The keys carrying such a direction (a coefficient above :data:`LOADING` of its
largest), and any key whose own 95 % half-width exceeds :data:`POOR_HALF_WIDTH` (too noisy: 10 %
in a log coordinate, 0.1 rad in the phase), are the ``poorly_determined`` keys.
``combinations`` are those directions, the changes of the coordinates along which the response
stays (nearly) the same; ``determined`` the combinations the data do fix, the functionals
constant along all of them. For example, the film's damping goes as mu / c^3, so with viscosity
and clearance fitted the response barely changes along (3, 1) in (log mu, log c): that direction
is poorly determined and ``log mu - 3 log c`` is what the data fix.
"""
from __future__ import annotations

import math

import numpy as np

from ersfd_rig.identification.parameter_space import ParameterSpace

POOR_HALF_WIDTH = 0.1        # a key with a wider 95 % half-width (in its coordinate) is poorly determined
COLLINEARITY_LIMIT = 10.0    # Brun et al.'s collinearity index above which a direction is poorly determined
LOADING = 0.3                # a key whose share of a poorly determined direction exceeds this (of the largest)


def identifiability(space: ParameterSpace, jacobian: np.ndarray, covariance: np.ndarray, t95: float) -> dict:
    """The identifiability of the fit (module docstring) from its weighted ``jacobian`` and the
    ``covariance`` of its coordinates, ``t95`` the Student t factor of a 95 % interval."""
    J = jacobian
    s = np.linalg.svd(J, compute_uv=False)
    norms = np.maximum(np.linalg.norm(J, axis=0), 1e-300)
    _, s_unit, Vt = np.linalg.svd(J / norms, full_matrices=False)   # unit columns (Brun et al.)
    cov = covariance
    marginal = t95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
    poor_keys, combinations, poor_dirs = set(), [], []
    for su, v in zip(s_unit, Vt):
        if su >= 1.0 / COLLINEARITY_LIMIT:
            continue
        dx = v / norms                       # the direction in the fit's coordinates
        dx = dx / np.linalg.norm(dx)
        poor_dirs.append(dx)
        half = t95 * math.sqrt(max(float(dx @ cov @ dx), 0.0))
        combinations.append(dict(_combination(space, dx), singular_value=float(su), ci95_half_width=half))
        poor_keys.update(space.names[i] for i in np.flatnonzero(np.abs(dx) > LOADING * np.abs(dx).max()))
    poor_keys.update(n for n, h in zip(space.names, marginal) if h > POOR_HALF_WIDTH)
    return {"condition": float(s[0] / max(s[-1], 1e-300)), "singular_values": s.tolist(),
            "collinearity_index": float(1.0 / max(s_unit[-1], 1e-300)),
            "poorly_determined": [n for n in space.names if n in poor_keys],
            "combinations": combinations, "determined": _determined(space, poor_dirs)}


def _combination(space: ParameterSpace, v: np.ndarray) -> dict:
    """A vector ``v`` over the fit's coordinates as text and numbers, scaled so that its largest
    coefficient is +1."""
    v = v / v[np.argmax(np.abs(v))]
    terms = {space.coordinate_label(i): float(c) for i, c in enumerate(v) if abs(c) >= 0.05}
    text = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.2f} {label}" for label, c in terms.items())
    return {"terms": terms, "vector": v.tolist(), "text": text.lstrip("+ ").strip()}


def _determined(space: ParameterSpace, poor: list) -> list:
    """The combinations the data fix when ``poor`` directions are not: a basis of the linear
    functionals that stay constant along every poor direction (their orthogonal complement in
    the fit's coordinates); none when no direction is poor (every key is determined)."""
    if not poor:
        return []
    _, sv, Vt = np.linalg.svd(np.array(poor))
    rank = int(np.sum(sv > 1e-12))
    return [_combination(space, v) for v in Vt[rank:]]
