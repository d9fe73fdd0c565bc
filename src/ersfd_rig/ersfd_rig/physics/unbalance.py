"""The rotor's unbalance forcing: the disk's unbalance and masses at axial planes, as one
static unbalance at the disk and one couple unbalance (model.md's f_u, generalised).

A mass m r [kg m] at axial position z [m] and angle a_k (rotor-fixed, in the direction of
rotation from the keyphasor mark, the frame of ``unbalance.phase``) turns with the spin angle
phi at speed w and acceleration alpha, so it pulls on the shaft at z with

    F_x = m r (w^2 cos b + alpha sin b),   F_y = m r (w^2 sin b - alpha cos b),   b = phi + a_k,

i.e. F_x + i F_y = m r e^{i a_k} e^{i phi} (w^2 - i alpha), and through the station map the
supports use (u = (x + z theta_y, y - z theta_x), virtual work F . du) it adds the moments

    M_thx = -z F_y,   M_thy = +z F_x.

Summed over the disk's unbalance (delta at unbalance.phase, z = 0) and the plane masses, the
forcing is fixed by two complex numbers:

    U_s = delta e^{i phase} + sum_k m_k r_k e^{i a_k}        [kg m]   static unbalance at the disk
    U_c = sum_k z_k m_k r_k e^{i a_k}                         [kg m^2] couple unbalance

and f_u = [S_x, S_y, -C_y, C_x] with S = U_s e^{i phi} (w^2 - i alpha), C = U_c e^{i phi}
(w^2 - i alpha). For the steady synchronous orbit at speed w (alpha = 0) this is
f_u = Re(F e^{i phi}) with F = w^2 [U_s, -i U_s, i U_c, U_c]; in the complex coordinates of
eq. 18 (:mod:`linear`: q1 = x + i y, q2 = l2 (theta_y - i theta_x)) a rotating force at z
enters as [1, z / l2] F, so the forcing is w^2 [U_s, U_c / l2].
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

from ersfd_rig.physics.parameters import RigParameters

N_DOF = 4


@dataclass(frozen=True)
class UnbalanceForcing:
    """The static unbalance U_s [kg m] at the disk and the couple unbalance U_c [kg m^2] of a rig."""

    static: complex
    couple: complex = 0j

    @classmethod
    def from_parameters(cls, params: RigParameters) -> "UnbalanceForcing":
        u = params.unbalance
        static = u.delta * cmath.exp(1j * u.phase)
        couple = 0j
        for m in u.masses:
            v = m.mass_radius * cmath.exp(1j * math.radians(m.angle_deg))
            static += v
            couple += params.station_z(m.plane) * v
        return cls(complex(static), complex(couple))

    @property
    def reference_phase(self) -> float:
        """The angle [rad] phases are measured behind: the static unbalance's (the couple's when
        there is no static unbalance; 0 for a balanced rotor)."""
        if self.static != 0:
            return cmath.phase(self.static)
        return cmath.phase(self.couple) if self.couple != 0 else 0.0

    def force(self, phi, omega, alpha=0.0) -> np.ndarray:
        """(..., 4) generalised force f_u [N, N, N m, N m] at spin angle ``phi`` [rad], speed
        ``omega`` [rad/s] and acceleration ``alpha`` [rad/s^2] (module docstring)."""
        phi, omega, alpha = np.broadcast_arrays(np.asarray(phi, float), np.asarray(omega, float),
                                                np.asarray(alpha, float))
        turn = np.exp(1j * phi) * (omega * omega - 1j * alpha)
        s, c = self.static * turn, self.couple * turn
        out = np.empty(phi.shape + (N_DOF,))
        out[..., 0], out[..., 1] = s.real, s.imag
        out[..., 2], out[..., 3] = -c.imag, c.real
        return out

    def synchronous_amplitude(self, omega: float) -> np.ndarray:
        """(4,) complex F with f_u = Re(F e^{i phi}) on the steady orbit at ``omega`` [rad/s]."""
        w2 = float(omega) ** 2
        return w2 * np.array([self.static, -1j * self.static, 1j * self.couple, self.couple])

    def complex_vector(self, omega: float, l2: float) -> np.ndarray:
        """(2,) complex forcing w^2 [U_s, U_c / l2] [N] in eq. 18's coordinates (``l2`` [m])."""
        w2 = float(omega) ** 2
        return np.array([w2 * self.static, w2 * self.couple / l2])
