"""ISO 21940-11 balance quality: the permissible residual unbalance and the grade a rotor meets.

U_per = 9549 G m / n [g mm] (ISO 21940-11:2016, eq. 1 with G = e_per omega): G the balance
quality grade [mm/s], m the rotor mass [kg], n the maximum service speed [r/min]; 9549 =
1000 * 60 / (2 pi). Table 1's 643 kg rotor at 1767 r/min (185 rad/s) with 3500 g mm is G 1.0.

Allocation to the correction planes (the standard allocates to the bearing planes; for a rigid
rotor whose correction planes are the planes of interest it applies the same lever rule there):
- one plane: all of U_per;
- two planes at z_a, z_b with the mass centre at z_g between them: U_a = U_per |z_b - z_g| / L,
  U_b = U_per |z_a - z_g| / L (L = |z_b - z_a|), each share held within [0.3, 0.7] U_per as
  ISO 21940-11 does for unequal bearing distances (a centre of mass near one plane would
  otherwise leave the other plane almost no allowance);
- three or more planes: the rotor on three elastic supports is statically indeterminate, so no
  lever rule holds; U_per is shared equally, U_per / N each, the conservative choice.
The rig's mass centre is the disk (z = 0, docs/model.md).

The grade achieved is the smallest G whose allocation covers every plane's residual unbalance:
G = max_k U_k / (share_k U_per(G=1)).
"""
from __future__ import annotations

import numpy as np

ISO_CONSTANT = 9549.0
"""[g mm r/min / (mm/s kg)] = 1000 * 60 / (2 pi), ISO 21940-11 eq. for U_per."""
MIN_SHARE, MAX_SHARE = 0.3, 0.7


def permissible_residual_unbalance(grade: float, rotor_mass: float, speed_rpm: float) -> float:
    """U_per [g mm] of grade G [mm/s] for a rotor of ``rotor_mass`` [kg] at ``speed_rpm`` [r/min]."""
    for name, value, unit in (("grade", grade, "mm/s"), ("rotor_mass", rotor_mass, "kg"),
                              ("speed_rpm", speed_rpm, "r/min")):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} {unit} must be finite and > 0")
    return ISO_CONSTANT * grade * rotor_mass / speed_rpm


def plane_shares(plane_z, centre_z: float = 0.0) -> np.ndarray:
    """Each correction plane's share of U_per (sums to 1), by the rule in the module docstring."""
    z = np.asarray(plane_z, dtype=float).ravel()
    if z.size == 1:
        return np.ones(1)
    if z.size == 2:
        length = abs(z[1] - z[0])
        if length == 0:
            return np.full(2, 0.5)
        share_a = float(np.clip(abs(z[1] - centre_z) / length, MIN_SHARE, MAX_SHARE))
        return np.array([share_a, 1.0 - share_a])
    return np.full(z.size, 1.0 / z.size)


def grade_achieved(residual_unbalance_gmm, shares, rotor_mass: float, speed_rpm: float) -> float:
    """The smallest G [mm/s] whose U_per allocation covers |U_k| [g mm] at every plane."""
    u = np.abs(np.asarray(residual_unbalance_gmm, dtype=complex).ravel())
    unit = permissible_residual_unbalance(1.0, rotor_mass, speed_rpm)
    return float(np.max(u / (np.asarray(shares, dtype=float) * unit)))
