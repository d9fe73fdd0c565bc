"""Vibration zones against the standard's own numbers: ISO 7919-3 Annex A boundaries
S_pp = 4800 / 9000 / 13200 / sqrt(n) um (n in r/min), evaluated here by hand at chosen speeds,
and the API 670 set-points; plus the `monitoring` section of the rig file."""
import math

import pytest

from ersfd_rig.analysis.vibration_zones import ERROR, OK, WARN, ZoneLimits, classify
from ersfd_rig.physics.parameters import ParameterError, load_parameters

RAD_S_PER_RPM = 2 * math.pi / 60


def _limits(**kw):
    base = dict(zone_ab=4800.0, zone_bc=9000.0, zone_cd=13200.0, min_speed_rpm=1000.0, alert=1.0, danger=2.0)
    return ZoneLimits(**{**base, **kw})


@pytest.mark.parametrize("rpm, ab, bc, cd", [
    # the standard's values: 4800/sqrt(3600) = 80 um, 9000/60 = 150 um, 13200/60 = 220 um
    (3600.0, 80.0, 150.0, 220.0),
    (1600.0, 120.0, 225.0, 330.0),    # sqrt(1600) = 40
    (10000.0, 48.0, 90.0, 132.0),     # sqrt(10000) = 100
])
def test_boundaries_are_k_over_root_n_micrometres(rpm, ab, bc, cd):
    bounds = _limits().boundaries(rpm * RAD_S_PER_RPM)
    assert bounds == pytest.approx((ab * 1e-6, bc * 1e-6, cd * 1e-6), rel=1e-12)


def test_below_the_minimum_speed_the_boundaries_are_held():
    limits = _limits(min_speed_rpm=1600.0)
    held = limits.boundaries(1600.0 * RAD_S_PER_RPM)
    assert limits.boundaries(0.0) == held and limits.boundaries(100.0 * RAD_S_PER_RPM) == held
    assert held == pytest.approx((120e-6, 225e-6, 330e-6), rel=1e-12)


@pytest.mark.parametrize("um_pp, zone, level", [
    (0.0, "A", OK), (79.9, "A", OK), (80.0, "B", OK), (149.9, "B", OK),
    (150.0, "C", WARN), (219.9, "C", WARN), (220.0, "D", ERROR), (900.0, "D", ERROR),
])
def test_zone_and_level_at_3600_rpm(um_pp, zone, level):
    s = classify(um_pp * 1e-6, 3600.0 * RAD_S_PER_RPM, _limits())
    assert (s.zone, s.level, s.alarm) == (zone, level, "")


def test_api_670_set_points_raise_the_level_in_any_zone():
    limits = _limits(alert=50e-6, danger=70e-6)
    speed = 3600.0 * RAD_S_PER_RPM          # zone A up to 80 um
    assert classify(49e-6, speed, limits).level == OK
    alert = classify(50e-6, speed, limits)
    assert (alert.zone, alert.alarm, alert.level) == ("A", "alert", WARN)
    danger = classify(75e-6, speed, limits)
    assert (danger.zone, danger.alarm, danger.level) == ("A", "danger", ERROR)


def test_bad_readings_and_limits_are_refused():
    with pytest.raises(ValueError, match="displacement_pp"):
        classify(math.nan, 100.0, _limits())
    with pytest.raises(ValueError, match="zone_ab < zone_bc < zone_cd"):
        _limits(zone_bc=4000.0)
    with pytest.raises(ValueError, match="alert < danger"):
        _limits(alert=3.0)


def test_rig_file_monitoring_section_is_loaded_and_validated():
    m = load_parameters().monitoring
    assert (m.zone_ab, m.zone_bc, m.zone_cd, m.min_speed_rpm) == (4800.0, 9000.0, 13200.0, 1000.0)
    assert ZoneLimits.from_parameters(m).boundaries(3600 * RAD_S_PER_RPM)[0] == pytest.approx(80e-6)
    with pytest.raises(ParameterError, match=r"monitoring.alert = -1.*out of range.*\(0, 1\] m"):
        load_parameters(None, {"monitoring.alert": -1.0})
    with pytest.raises(ParameterError, match="monitoring.zone_ab.*increasing"):
        load_parameters(None, {"monitoring.zone_ab": 9500.0})
    with pytest.raises(ParameterError, match="monitoring.danger.*must exceed"):
        load_parameters(None, {"monitoring.danger": 1e-4})
