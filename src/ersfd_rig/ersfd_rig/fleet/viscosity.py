"""Oil viscosity against temperature: Walther's equation (ASTM D341) for a named ISO VG grade.

Walther / ASTM D341 (the straight lines of the viscosity-temperature chart)::

    log10(log10(nu + 0.7)) = A - B log10(T)

with nu the kinematic viscosity [mm^2/s = cSt] and T the absolute temperature [K]. A and B follow
from two points of the oil: its 40 C and 100 C kinematic viscosities. The plain ``nu + 0.7``
form holds for nu >= 2 mm^2/s (ASTM D341 adds a correction below); temperatures whose viscosity
falls below that are refused rather than extrapolated.

Grades (ISO 3448): the grade number is the kinematic viscosity at 40 C in mm^2/s, the midpoint of
a +-10 % band (VG 32: 28.8-35.2 mm^2/s). ISO 3448 does not fix the 100 C value; the table takes
the values commonly tabulated for mineral oils of viscosity index VI ~ 100 (ASTM D2270 reference
oils), which is what a turbine or hydraulic oil of that grade is.

Density for the dynamic viscosity mu = rho nu: rho(T) = rho_15 / (1 + alpha (T - 15 C)), with
rho_15 the density at 15 C [kg/m^3] and alpha = 6.4e-4 1/K, the volumetric expansion of a
mineral oil (ASTM D1250 / API MPMS 11.1 give 6-7e-4 1/K for lube oils).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ersfd_rig.physics.parameters import ParameterError

ZERO_CELSIUS = 273.15
"""K at 0 C."""

GRADES = {   # ISO VG grade -> (nu_40 [mm^2/s], ISO 3448 midpoint; nu_100 [mm^2/s], VI ~ 100 mineral oil)
    "VG10": (10.0, 2.6), "VG15": (15.0, 3.4), "VG22": (22.0, 4.3), "VG32": (32.0, 5.4),
    "VG46": (46.0, 6.8), "VG68": (68.0, 8.7), "VG100": (100.0, 11.4), "VG150": (150.0, 14.7),
    "VG220": (220.0, 19.0), "VG320": (320.0, 24.1), "VG460": (460.0, 30.4), "VG680": (680.0, 39.4),
}
THERMAL_EXPANSION = 6.4e-4
"""alpha [1/K]: volumetric thermal expansion of a mineral oil (density law in the docstring)."""
NU_MIN = 2.0
"""mm^2/s: Walther's plain form holds down to this kinematic viscosity (ASTM D341)."""
TEMPERATURE_RANGE = (-30.0, 200.0)
"""C: the temperatures an oil temperature may take."""


def _walther(nu: float) -> float:
    return math.log10(math.log10(nu + 0.7))


@dataclass(frozen=True)
class Oil:
    """A lubricating oil: Walther's constants ``a``, ``b`` (log10 log10 (nu + 0.7) = a - b log10 T,
    nu in mm^2/s, T in K) and ``density_15`` rho_15 [kg/m^3]."""

    grade: str
    a: float
    b: float
    density_15: float

    def kinematic_viscosity(self, temperature_c: float) -> float:
        """nu [m^2/s] at ``temperature_c`` [C] (Walther)."""
        _check_temperature(temperature_c)
        t = temperature_c + ZERO_CELSIUS
        nu = 10.0 ** (10.0 ** (self.a - self.b * math.log10(t))) - 0.7
        if nu < NU_MIN:
            raise ParameterError(f"oil temperature = {temperature_c:g} C: {self.grade} would be at {nu:.3g} mm^2/s, "
                                 f"below the {NU_MIN:g} mm^2/s that Walther's equation holds for; allowed: a lower "
                                 f"temperature")
        return nu * 1e-6

    def density(self, temperature_c: float) -> float:
        """rho [kg/m^3] at ``temperature_c`` [C]."""
        _check_temperature(temperature_c)
        return self.density_15 / (1.0 + THERMAL_EXPANSION * (temperature_c - 15.0))

    def dynamic_viscosity(self, temperature_c: float) -> float:
        """mu = rho nu [Pa s] at ``temperature_c`` [C]: the damper's ``damper.viscosity``."""
        return self.density(temperature_c) * self.kinematic_viscosity(temperature_c)


def _check_temperature(temperature_c: float) -> None:
    lo, hi = TEMPERATURE_RANGE
    if not (math.isfinite(temperature_c) and lo <= temperature_c <= hi):
        raise ParameterError(f"oil temperature = {temperature_c!r} C; allowed: [{lo:g}, {hi:g}] C")


def oil_from_points(grade: str, nu_40: float, nu_100: float, density_15: float) -> Oil:
    """The oil through (40 C, ``nu_40``) and (100 C, ``nu_100``) [mm^2/s] of Walther's chart."""
    t40, t100 = math.log10(40.0 + ZERO_CELSIUS), math.log10(100.0 + ZERO_CELSIUS)
    w40, w100 = _walther(nu_40), _walther(nu_100)
    b = (w40 - w100) / (t100 - t40)
    return Oil(grade, w40 + b * t40, b, density_15)


def iso_vg_oil(grade: str, density_15: float = 870.0) -> Oil:
    """The oil of ISO VG ``grade`` ("VG32", "ISO VG 32" or "32"), rho_15 ``density_15`` [kg/m^3]."""
    key = "VG" + str(grade).upper().replace("ISO", "").replace("VG", "").strip()
    if key not in GRADES:
        raise ParameterError(f"oil grade = {grade!r}; allowed: ISO VG {', '.join(g[2:] for g in GRADES)}")
    if not (math.isfinite(density_15) and 600.0 <= density_15 <= 1200.0):
        raise ParameterError(f"oil density_15 = {density_15!r} kg/m^3; allowed: [600, 1200] kg/m^3")
    return oil_from_points(key, *GRADES[key], density_15)
