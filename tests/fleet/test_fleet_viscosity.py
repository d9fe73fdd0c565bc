"""Walther / ASTM D341 oil viscosity against the grade's own points and the chart's straight line."""
import math

import numpy as np
import pytest

from ersfd_rig.fleet.viscosity import GRADES, THERMAL_EXPANSION, ZERO_CELSIUS, iso_vg_oil, oil_from_points
from ersfd_rig.physics.parameters import ParameterError


@pytest.mark.parametrize("grade", sorted(GRADES))
def test_grade_passes_through_its_40_and_100_c_points(grade):
    oil = iso_vg_oil(grade)
    nu_40, nu_100 = GRADES[grade]
    assert oil.kinematic_viscosity(40.0) == pytest.approx(nu_40 * 1e-6, rel=1e-12)
    assert oil.kinematic_viscosity(100.0) == pytest.approx(nu_100 * 1e-6, rel=1e-12)


def test_iso_3448_midpoint_is_the_grade_number():
    # ISO 3448: the grade is the 40 C kinematic viscosity in mm^2/s, band +-10 %
    for grade, (nu_40, _) in GRADES.items():
        assert nu_40 == float(grade[2:])


def test_between_and_beyond_the_points_lies_on_the_chart_line():
    """ASTM D341's chart: log log (nu + 0.7) is a straight line in log T. Fit that line to the
    two points by least squares (numpy) and compare at other temperatures."""
    oil = iso_vg_oil("VG46")
    x = np.log10(np.array([40.0, 100.0]) + ZERO_CELSIUS)
    y = np.log10(np.log10(np.array(GRADES["VG46"]) + 0.7))
    slope, intercept = np.polyfit(x, y, 1)
    for t in (0.0, 25.0, 60.0, 80.0, 120.0):
        expected = 10 ** (10 ** (intercept + slope * math.log10(t + ZERO_CELSIUS))) - 0.7
        assert oil.kinematic_viscosity(t) * 1e6 == pytest.approx(expected, rel=1e-9)


def test_viscosity_falls_with_temperature_and_grades_are_ordered():
    temps = np.linspace(0.0, 100.0, 21)
    for grade in GRADES:
        oil = iso_vg_oil(grade)
        nu = [oil.kinematic_viscosity(t) for t in temps]
        assert all(a > b for a, b in zip(nu, nu[1:]))
    assert iso_vg_oil("VG32").kinematic_viscosity(70.0) < iso_vg_oil("VG46").kinematic_viscosity(70.0)


def test_dynamic_viscosity_is_density_times_kinematic():
    oil = iso_vg_oil("ISO VG 32", density_15=870.0)
    t = 60.0
    rho = 870.0 / (1.0 + THERMAL_EXPANSION * (t - 15.0))
    assert oil.density(15.0) == 870.0
    assert oil.dynamic_viscosity(t) == pytest.approx(rho * oil.kinematic_viscosity(t), rel=1e-12)


def test_bad_input_names_the_value_and_range():
    with pytest.raises(ParameterError, match=r"oil grade = 'VG33'.*allowed: ISO VG"):
        iso_vg_oil("VG33")
    with pytest.raises(ParameterError, match=r"oil temperature = 250.0 C; allowed: \[-30, 200\] C"):
        iso_vg_oil("VG32").kinematic_viscosity(250.0)
    with pytest.raises(ParameterError, match=r"below the 2 mm\^2/s"):
        oil_from_points("thin", 4.0, 2.1, 850.0).kinematic_viscosity(190.0)
