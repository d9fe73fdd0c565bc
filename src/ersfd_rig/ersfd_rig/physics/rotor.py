"""The 4-DOF rigid rotor on three elastic supports (paper eq. 15-18).

Generalized coordinates ``q = [x, y, theta_x, theta_y]`` (m, m, rad, rad) of the disk centre.
A station at axial position z moves ``u = T(z) q = (x + z theta_y, y - z theta_x)``; supports sit
at z1 = l1 + l2, z2 = l2, z3 = -l3, the ERSFD at z = l2 (model.md).

Equation of motion (eq. 15, film and bearing forces aside)::

    M q'' + (C + omega G) q' + K q = f

with ``M = diag(m, m, J_d, J_d)``, ``K = sum_i k_i T(z_i)^T T(z_i)`` (giving eq. 15's blocks
K11 = sum k_i, K12 = sum k_i z_i, K22 = sum k_i z_i^2), ``C`` the same from c_i, and the
gyroscopic terms ``J_p omega theta_y'`` in the theta_x equation and ``-J_p omega theta_x'`` in the
theta_y equation (eq. 15). With ``J_p > 0`` the forward conical mode stiffens with speed.

A force (F_x, F_y) acting on the rotor at station z enters ``f`` as ``T(z)^T [F_x, F_y]``. The
film force of eq. 12 is the reaction the film takes on the left-hand side (model.md), i.e. the
film pushes the rotor with ``-(F_x, F_y)``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ersfd_rig.physics.parameters import RigParameters
from ersfd_rig.physics.unbalance import UnbalanceForcing

N_DOF = 4
"""Degrees of freedom: x, y, theta_x, theta_y."""


def station_matrix(z: float) -> np.ndarray:
    """(2, 4) map T(z) from q to the station displacement [u_x, u_y] [m] at axial position z [m]."""
    return np.array([[1.0, 0.0, 0.0, z],
                     [0.0, 1.0, -z, 0.0]])


def assemble_supports(coefficients, positions) -> np.ndarray:
    """(4, 4) matrix ``sum_i a_i T(z_i)^T T(z_i)`` of isotropic supports (eq. 15).

    ``coefficients``: a_i (stiffness k_i [N/m] or damping c_i [N s/m]); ``positions``: z_i [m].
    """
    out = np.zeros((N_DOF, N_DOF))
    for a, z in zip(coefficients, positions):
        t = station_matrix(z)
        out += a * (t.T @ t)
    return out


def undamped_rest_frequencies(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Natural frequencies [rad/s] of ``M q'' + K q = 0`` (no speed, no damping), ascending.

    Each value appears twice (the x-theta_y and y-theta_x planes are identical).
    """
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None))


def proportional_damping_factor(zeta1: float, w1_rest: float) -> float:
    """beta [s] of the default support damping ``c_i = beta k_i`` (model.md).

    ``beta = 2 zeta1 / w1_rest`` gives the first rest mode the damping ratio ``zeta1`` [-]
    (stiffness-proportional damping: mode n gets ``zeta_n = beta w_n / 2``); w1_rest [rad/s].
    """
    return 2.0 * zeta1 / w1_rest


@dataclass(frozen=True)
class RotorModel:
    """Linear matrices of the rotor-support system (eq. 15), in SI units.

    ``M`` [kg, kg m^2], ``K`` [N/m, N, N m], ``C`` [N s/m, N s, N m s], ``G`` [kg m^2] (multiply by
    the spin speed omega [rad/s]); DOF order ``[x, y, theta_x, theta_y]``.
    """

    params: RigParameters
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    support_stiffness: tuple[float, float, float]
    support_damping: tuple[float, float, float]
    support_z: tuple[float, float, float]
    damper_z: float

    @classmethod
    def from_parameters(cls, p: RigParameters) -> "RotorModel":
        """Assemble eq. 15 from the rig parameters.

        Support damping: ``supports.damping`` when given, else ``c_i = beta k_i`` with
        ``beta = 2 zeta1 / w1_rest`` and w1_rest the lowest undamped natural frequency at rest.
        """
        r = p.rotor
        M = np.diag([r.mass, r.mass, r.inertia_diametral, r.inertia_diametral])
        G = np.zeros((N_DOF, N_DOF))
        G[2, 3] = r.inertia_polar    # J_d thx'' + J_p omega thy' (eq. 15, third line)
        G[3, 2] = -r.inertia_polar   # J_d thy'' - J_p omega thx' (eq. 15, fourth line)
        z = p.support_z
        k = tuple(float(v) for v in p.supports.stiffness)
        K = assemble_supports(k, z)
        if p.supports.damping is not None:
            c = tuple(float(v) for v in p.supports.damping)
        else:
            beta = proportional_damping_factor(p.supports.zeta1, undamped_rest_frequencies(M, K)[0])
            c = tuple(beta * v for v in k)
        C = assemble_supports(c, z)
        for a in (M, K, C, G):
            a.setflags(write=False)
        return cls(params=p, M=M, K=K, C=C, G=G, support_stiffness=k, support_damping=c,
                   support_z=tuple(float(v) for v in z), damper_z=float(p.station_z("damper")))

    def station_matrix(self, z: float) -> np.ndarray:
        """(2, 4) T(z): ``[u_x, u_y] = T q`` at axial position z [m] (``x + z thy, y - z thx``)."""
        return station_matrix(z)

    @property
    def damper_matrix(self) -> np.ndarray:
        """(2, 4) T(l2) of the ERSFD station (model.md: x_d = x + l2 thy, y_d = y - l2 thx)."""
        return station_matrix(self.damper_z)

    def unbalance_force(self, phi, omega, alpha=0.0) -> np.ndarray:
        """(..., 4) generalized unbalance force [N, N, N m, N m] (eq. 15 right-hand side, model.md).

        ``phi``: spin angle [rad]; ``omega``: speed [rad/s]; ``alpha``: acceleration [rad/s^2].
        The disk's ``F_x = delta (omega^2 cos a + alpha sin a)``, ``F_y = delta (omega^2 sin a -
        alpha cos a)`` with ``a = phi + unbalance.phase``, plus the plane masses' forces and
        moments (:mod:`ersfd_rig.physics.unbalance`).
        """
        return self.unbalance.force(phi, omega, alpha)

    @functools.cached_property
    def unbalance(self) -> UnbalanceForcing:
        """The rig's :class:`~ersfd_rig.physics.unbalance.UnbalanceForcing` (static + couple)."""
        return UnbalanceForcing.from_parameters(self.params)

    def rest_frequencies(self) -> np.ndarray:
        """The two distinct undamped natural frequencies at rest [rad/s], ascending."""
        return undamped_rest_frequencies(self.M, self.K)[::2].copy()
