"""Rolling-element support model (paper eq. 13-14, model.md), in series with a squirrel cage.

Used when ``supports.model = rolling_element``; the paper's own numerics (and the rig's default)
use the equivalent linear k_i, c_i of Table 1.

Bearing (eq. 14)
----------------
Element j sits at azimuth ``theta_j = 2 pi (j - 1) / N_b + theta_cage`` and carries the radial
force ``k_j [delta_j]_+^alpha`` with ``delta_j = (u - w) . n_j + p`` (n_j = (cos theta_j,
sin theta_j); u [m] the inner ring (rotor station), w [m] the outer ring; ``p = -delta_0*`` [m]
the preload, ``bearing.preload`` > 0: every element is compressed by p at rest), plus the element
damping ``c_j (u' - w') . n_j`` while it is in contact (delta_j > 0; eq. 14's [.]_+ read as "only
in contact", a viscous contact damper). alpha = 3/2 (ball) or 10/9 (roller).
Eq. 13's series stiffness ``k_j = k_s1 k_s2 / (k_s1 + k_s2)`` (model.md: the printed denominator is
a typo) is one element constant here, fixed as below. Cage angle: ``theta_cage = phi R_bi /
(R_bi + R_bo)`` with phi the spin angle, i.e. eq. 14's ``w_cage t`` with ``w_cage = w R_bi /
(R_bi + R_bo)``, generalised to a varying speed.

Series squirrel cage and the element constant
---------------------------------------------
Each support i replaces the linear k_i by the bearing in series with a squirrel cage of stiffness
k_cage,i. ``bearing.stiffness_ratio`` r (> 1) is the bearing's radial stiffness over k_i at the
preloaded rest state, so the cage takes the rest in series::

    K_b = r k_i,    k_cage = k_i r / (r - 1)   (1/k_i = 1/K_b + 1/k_cage)
    k_j = K_b / (alpha p^(alpha - 1) N_b / 2)   [N/m^alpha]

(with all elements in contact, sum_j cos^2 theta_j = N_b/2 for any cage angle when N_b >= 3, so
K_b is isotropic). The small-motion stiffness of the whole support about the rest state is then
exactly k_i, at any cage angle. Larger motion unloads elements (delta_j <= 0) and gives the
varying-compliance ripple at ``N_b w_cage``.

The outer ring / cage end is massless: its displacement w solves the elastic balance
``sum_j k_j [delta_j]_+^alpha n_j = k_cage w`` by Newton's method (started from the linear split
``w = u (r - 1) / r``, so the force is a pure function of (u, u', theta_cage)); the outer ring's velocity
is the tangent of that split, ``w' = (K_t + k_cage)^-1 K_t u'`` (K_t the bearing's tangent
stiffness). The small element damping is left out of the ring's balance. The force the support
puts on the rotor is ``-(F_el + F_damp)``; :func:`support_force` returns ``F = F_el + F_damp``,
the reaction taken on the left-hand side like ``k_i u`` (and the support's own damping c_i of
eq. 15 stays in parallel, in the C matrix).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ersfd_rig.physics.kernel_cache import kernel
from ersfd_rig.physics.parameters import BearingParameters, ParameterError

ALPHA = {"ball": 1.5, "roller": 10.0 / 9.0}
"""Load-deflection exponent alpha of eq. 14 [-]."""

BP_KJ, BP_ALPHA, BP_NB, BP_PRELOAD, BP_CJ, BP_KCAGE, BP_RATIO, BP_CAGE = range(8)
BP_SIZE = 8
_NEWTON_MAX = 30


@kernel(error_model="numpy")
def _elements(bp, cage_angle, rx, ry):
    """Elastic bearing force (fx, fy) [N] and tangent stiffness at relative displacement r [m]."""
    kj, alpha, nb, pre = bp[BP_KJ], bp[BP_ALPHA], int(bp[BP_NB]), bp[BP_PRELOAD]
    fx = fy = kxx = kxy = kyy = 0.0
    for j in range(nb):
        th = 2.0 * math.pi * j / nb + cage_angle
        cs, sn = math.cos(th), math.sin(th)
        d = rx * cs + ry * sn + pre
        if d > 0.0:
            f = kj * d ** alpha
            kt = kj * alpha * d ** (alpha - 1.0)
            fx += f * cs
            fy += f * sn
            kxx += kt * cs * cs
            kxy += kt * cs * sn
            kyy += kt * sn * sn
    return fx, fy, kxx, kxy, kyy


@kernel(error_model="numpy")
def support_force(bp, cage_angle, ux, uy, vx, vy):
    """One rolling-element support: (fx, fy, wx, wy, iterations).

    ``bp``: the support's parameter row; ``cage_angle`` [rad]; u [m], v [m/s] the rotor station's
    displacement and velocity. Returns the reaction (fx, fy) [N] taken on the left-hand side, the
    massless outer ring's displacement w [m] and the Newton iterations used (-1: no convergence).
    """
    kc, ratio = bp[BP_KCAGE], bp[BP_RATIO]
    wx, wy = ux * (ratio - 1.0) / ratio, uy * (ratio - 1.0) / ratio
    scale = math.hypot(ux, uy) + bp[BP_PRELOAD]
    it = -1
    for n in range(_NEWTON_MAX):
        fx, fy, kxx, kxy, kyy = _elements(bp, cage_angle, ux - wx, uy - wy)
        gx, gy = fx - kc * wx, fy - kc * wy
        # d(residual)/dw = -(K_t + kc I): Newton step w += (K_t + kc I)^-1 g
        a, b, d = kxx + kc, kxy, kyy + kc
        det = a * d - b * b
        dx = (d * gx - b * gy) / det
        dy = (a * gy - b * gx) / det
        wx += dx
        wy += dy
        if abs(dx) + abs(dy) <= 1e-14 * scale:
            it = n + 1
            break
    fx, fy, kxx, kxy, kyy = _elements(bp, cage_angle, ux - wx, uy - wy)
    # outer-ring velocity: tangent of the static split
    a, b, d = kxx + kc, kxy, kyy + kc
    det = a * d - b * b
    tx, ty = kxx * vx + kxy * vy, kxy * vx + kyy * vy
    wvx = (d * tx - b * ty) / det
    wvy = (a * ty - b * tx) / det
    rvx, rvy = vx - wvx, vy - wvy
    cj, nb, pre = bp[BP_CJ], int(bp[BP_NB]), bp[BP_PRELOAD]
    if cj > 0.0:
        rx, ry = ux - wx, uy - wy
        for j in range(nb):
            th = 2.0 * math.pi * j / nb + cage_angle
            cs, sn = math.cos(th), math.sin(th)
            if rx * cs + ry * sn + pre > 0.0:
                fd = cj * (rvx * cs + rvy * sn)
                fx += fd * cs
                fy += fd * sn
    return fx, fy, wx, wy, it


@kernel(error_model="numpy")
def _support_many(bp, cage, ux, uy, vx, vy, out):
    for i in range(ux.size):
        fx, fy, wx, wy, it = support_force(bp, cage[i], ux[i], uy[i], vx[i], vy[i])
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i] = fx, fy, wx, wy, it


@dataclass(frozen=True)
class RollingBearingSupports:
    """The three supports' rolling bearings and squirrel cages (see the module docstring).

    ``element_stiffness`` k_j [N/m^alpha] and ``cage_stiffness`` k_cage [N/m] per support,
    ``alpha`` [-], ``n_elements`` N_b, ``preload`` p [m], ``element_damping`` c_j [N s/m],
    ``cage_ratio`` R_bi / (R_bi + R_bo) [-] (w_cage / w), ``stiffness_ratio`` r [-].
    """

    kind: str
    alpha: float
    n_elements: int
    preload: float
    element_damping: float
    stiffness_ratio: float
    cage_ratio: float
    support_stiffness: tuple[float, float, float]
    element_stiffness: tuple[float, float, float]
    cage_stiffness: tuple[float, float, float]

    @classmethod
    def from_parameters(cls, bearing: BearingParameters, support_stiffness) -> "RollingBearingSupports":
        """Element and cage constants so each support's small-motion stiffness is its k_i [N/m]."""
        b = bearing
        r = b.stiffness_ratio
        if not r > 1.0:
            raise ParameterError(f"parameter bearing.stiffness_ratio = {r!r} must exceed 1 (the squirrel cage "
                                 "in series must be stiffer than nothing); allowed: (1, 1e6]")
        alpha = ALPHA[b.kind]
        k = tuple(float(v) for v in support_stiffness)
        kj = tuple(r * ki / (alpha * b.preload ** (alpha - 1.0) * b.n_elements / 2.0) for ki in k)
        kc = tuple(ki * r / (r - 1.0) for ki in k)
        return cls(kind=b.kind, alpha=alpha, n_elements=b.n_elements, preload=b.preload,
                   element_damping=b.element_damping, stiffness_ratio=r,
                   cage_ratio=b.inner_race_radius / (b.inner_race_radius + b.outer_race_radius),
                   support_stiffness=k, element_stiffness=kj, cage_stiffness=kc)

    @property
    def matrix(self) -> np.ndarray:
        """(3, BP_SIZE) parameter rows of the numba kernels, one per support."""
        out = np.zeros((3, BP_SIZE))
        for i in range(3):
            out[i] = (self.element_stiffness[i], self.alpha, self.n_elements, self.preload,
                      self.element_damping, self.cage_stiffness[i], self.stiffness_ratio, self.cage_ratio)
        return out

    def cage_angle(self, phi):
        """Cage angle [rad] at spin angle phi [rad]: ``phi R_bi / (R_bi + R_bo)`` (eq. 14)."""
        return self.cage_ratio * np.asarray(phi, float)

    def force(self, support: int, u, v, phi):
        """Support ``support`` (0, 1, 2) reaction: returns (F (..., 2) [N], w (..., 2) [m]).

        ``u`` (..., 2) station displacement [m], ``v`` (..., 2) velocity [m/s], ``phi`` spin angle
        [rad], broadcast together.
        """
        if support not in (0, 1, 2):
            raise ParameterError(f"support index = {support!r}; allowed: 0, 1, 2")
        u, v = np.asarray(u, float), np.asarray(v, float)
        phi = np.asarray(phi, float)
        shape = np.broadcast_shapes(u.shape[:-1], v.shape[:-1], phi.shape)
        ux, uy, vx, vy = (np.ascontiguousarray(np.broadcast_to(a, shape)).ravel()
                          for a in (u[..., 0], u[..., 1], v[..., 0], v[..., 1]))
        cage = np.ascontiguousarray(np.broadcast_to(self.cage_angle(phi), shape)).ravel()
        for name, arr in (("u", ux), ("u", uy), ("v", vx), ("v", vy), ("phi", cage)):
            if not np.all(np.isfinite(arr)):
                raise ParameterError(f"bearing input {name} is not finite; allowed: finite numbers")
        out = np.empty((5, ux.size))
        _support_many(self.matrix[support], cage, ux, uy, vx, vy, out)
        if np.any(out[4] < 0):
            raise ParameterError("bearing outer-ring balance did not converge (displacement far beyond "
                                 "the bearing's range)")
        f = np.stack([out[0], out[1]], axis=-1).reshape(shape + (2,))
        w = np.stack([out[2], out[3]], axis=-1).reshape(shape + (2,))
        return f, w
