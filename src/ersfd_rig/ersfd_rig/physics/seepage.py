"""Seepage through the elastic ring's holes (``damper.seepage = holes``, dynamic ring only).

``damper.seepage = given`` keeps the paper's v_d (``damper.seepage_velocity``, the same in both
films as printed in eq. 1-2). With ``holes`` the seepage is a result: oil flows through the ring's
n_h holes of diameter d_h from the film of higher pressure to the other one, and enters each
film's Reynolds equation as v_d does (eq. 1-5): with the holes' volume flow Q [m^3/s] from the
inner to the outer film spread over the ring's surface 2 pi R L,

    v_d,in = Q / (2 pi R L) = beta v_h,    v_d,out = -v_d,in,    beta = n_h (pi d_h^2 / 4) / (2 pi R L)

(v_h [m/s] the mean velocity in a hole; outflow of the inner film is inflow of the outer one:
the volume is conserved, unlike the given mode's equal signs).

Which pressures
---------------
Each hole sees the pressure difference across the ring at its own angle; the holes are taken in
one row at mid-length (z = 0, where the short-bearing pressure peaks) and evenly spread round the
ring, so that together they see the circumferential mean of each film's mid-length pressure
(the pi-film's pressure over its positive half, zero in the cavitated half;
:func:`oil_film.mean_pressure`). The law below is applied to that mean difference: exact for its
viscous part (linear), for the orifice part it neglects the spread of the holes' pressures
around the mean.

Hole law
--------
A hole through the ring (length h01 = ``damper.ring_thickness``, 0.35 mm at Table 1, shorter
than its diameter) is a short tube: its pressure drop is the laminar Hagen-Poiseuille loss plus
the orifice (entry and exit) loss, added in series (Idelchik, Handbook of Hydraulic Resistance,
3rd ed., diagram 4-9 ("thick orifice"); Blevins, Applied Fluid Dynamics Handbook, 1984, Table
6-8)::

    dp = a_h v_h + b_h v_h |v_h|,    a_h = 32 mu h01 / d_h^2 [Pa s/m],    b_h = rho / (2 C_d^2) [kg/m^3]

The orifice part alone would give an infinite conductance at dp = 0 and the viscous part alone
overestimates the flow of a 1 mm hole 140-fold at 1 bar (its v_h = dp d^2 / (32 mu h01) is
1300 m/s, the orifice's sqrt(2 dp / rho) C_d 9 m/s): the sum is right at both ends. d_h -> 0
gives v_d -> 0 (a_h -> inf).

Since every film force and pressure is affine in the velocities for fixed whirl signs, the
pressure difference is affine in v_h, ``dp = A0 + A1 beta v_h``, and the law reduces to one
quadratic with a closed-form root (:func:`hole_velocity`).
"""
from __future__ import annotations

import math

from ersfd_rig.physics.kernel_cache import kernel


def hole_coefficients(viscosity: float, thickness: float, radius: float, length: float, count: int,
                      diameter: float, density: float, discharge: float) -> tuple[float, float, float]:
    """(a_h [Pa s/m], b_h [kg/m^3], beta [-]) of the hole law (module docstring)."""
    a_h = 32.0 * viscosity * thickness / diameter ** 2
    b_h = density / (2.0 * discharge ** 2)
    beta = count * (0.25 * math.pi * diameter ** 2) / (2.0 * math.pi * radius * length)
    return a_h, b_h, beta


@kernel(error_model="numpy")
def hole_velocity(alpha, b_h, a0):
    """v_h [m/s] with ``alpha v_h + b_h v_h |v_h| = a0`` (alpha [Pa s/m] = a_h - A1 beta, a0 [Pa]):
    the root of the quadratic on the side of a0, in the cancellation-free form
    ``2 a0 / (alpha + sqrt(alpha^2 + 4 b_h |a0|))``."""
    root = math.sqrt(alpha * alpha + 4.0 * b_h * abs(a0))
    den = alpha + root
    if den <= 0.0:
        return 0.0
    return 2.0 * a0 / den
