"""The dynamic ring's boss rows: their bending stiffness and their unilateral radial force.

Unilateral elastic contacts (:mod:`ring`: e3 the inner film's eccentricity, e2 the outer's, c_in
and c_out their gaps to the bosses), radial force ``k_b (e3 - c_in)`` while e3 > c_in (inner
bosses on the race) and ``k_b (e2 - c_out)`` while e2 > c_out (outer bosses on the housing), k_b
the ring's bending between bosses. The rows are staggered, so a boss of one row loads the ring midway
between two bosses of the other row, span ``l = 2 pi R / n_b``; by the symmetry of the periodic
pattern the ring's slope is zero at those supports, and for l << R (2 pi / n_b = 0.52 rad at
n_b = 12) the curvature changes the stiffness little, so the span is a straight beam fixed at
both ends with a central load (Roark's Formulas for Stress and Strain, Young & Budynas, 7th ed.,
Table 8.1, both ends fixed, concentrated load at midspan: ``y = W l^3 / (192 E I)``)::

    k_b = 192 E I / l^3,    I = L h01^3 / 12

(E ``damper.ring_modulus``, h01 ``damper.ring_thickness``, L ``damper.length``, n_b
``damper.boss_count``). The film model is axisymmetric, so the row acts as one boss under the
load.
"""
import math

import numpy as np


def boss_stiffness(radius: float, length: float, thickness: float, modulus: float, bosses: int) -> float:
    """k_b = 192 E I / l^3 [N/m] with I = L h01^3 / 12 [m^4], l = 2 pi R / n_b [m] (module docstring)."""
    span = 2.0 * math.pi * radius / bosses
    inertia = length * thickness ** 3 / 12.0
    return 192.0 * modulus * inertia / span ** 3


def boss_force(e, gap: float, stiffness: float):
    """Radial force [N] of a boss row at relative eccentricity e [m]: ``k_b (e - gap)`` beyond the gap."""
    return stiffness * np.maximum(np.asarray(e, float) - gap, 0.0)
