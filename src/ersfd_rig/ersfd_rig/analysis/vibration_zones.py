"""Vibration severity of shaft relative displacement: ISO 7919 / ISO 20816 zones and API 670 set-points.

Zone boundaries (ISO 7919-3:2009 Annex A, carried into ISO 20816-3 for shaft relative
vibration of coupled industrial machines; the same form is in ISO 7919-2 / ISO 20816-2): the
peak-to-peak shaft displacement relative to the bearing, S_pp, measured in one direction, is
judged against

    S_pp(A/B) = k_AB / sqrt(n),  S_pp(B/C) = k_BC / sqrt(n),  S_pp(C/D) = k_CD / sqrt(n)   [um],

with n the shaft speed in r/min and k the standard's coefficients (ISO 7919-3 Figure A.1:
k_AB = 4800, k_BC = 9000, k_CD = 13200 um (r/min)^0.5). Zone A: newly commissioned machines;
B: acceptable for unrestricted long-term operation; C: unsatisfactory for long-term operation;
D: severe enough to cause damage. The standard applies from about 1000 r/min up; below
``min_speed_rpm`` the boundaries are held at their value there (the curves grow without bound
as n -> 0, which would make any vibration at slow roll "zone A").

API 670 (machinery protection systems) adds two fixed set-points on the same measured value,
independent of speed: *alert* (first-level alarm) and *danger* (shutdown level).

The diagnostic level of a reading follows ROS diagnostic_msgs: zone A and B -> OK, zone C or
at/above the alert set-point -> WARN, zone D or at/above danger -> ERROR (the worse of the two).

Units at the interface: displacement m (peak-to-peak), speed rad/s; the coefficients keep the
standard's um (r/min)^0.5 so they can be copied from it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ersfd_rig.physics.units import RPM_PER_RAD_S

ZONES = ("A", "B", "C", "D")

OK, WARN, ERROR = 0, 1, 2
"""Levels as diagnostic_msgs/DiagnosticStatus (OK = 0, WARN = 1, ERROR = 2; STALE = 3 is the node's)."""

_ZONE_LEVEL = {"A": OK, "B": OK, "C": WARN, "D": ERROR}


@dataclass(frozen=True)
class ZoneLimits:
    """ISO 7919 / 20816 zone coefficients and API 670 set-points (``monitoring`` in the rig file).

    ``zone_ab``, ``zone_bc``, ``zone_cd``: k [um (r/min)^0.5] of S_pp = k / sqrt(n), increasing.
    ``min_speed_rpm``: n [r/min] below which the boundaries are those at this speed (> 0).
    ``alert``, ``danger``: API 670 set-points [m pk-pk], alert < danger.
    """

    zone_ab: float
    zone_bc: float
    zone_cd: float
    min_speed_rpm: float
    alert: float
    danger: float

    def __post_init__(self):
        for name in ("zone_ab", "zone_bc", "zone_cd", "min_speed_rpm", "alert", "danger"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be finite and > 0, got {value!r}")
        if not self.zone_ab < self.zone_bc < self.zone_cd:
            raise ValueError(f"zone_ab < zone_bc < zone_cd required (um (r/min)^0.5), got "
                             f"{self.zone_ab:g}, {self.zone_bc:g}, {self.zone_cd:g}")
        if not self.alert < self.danger:
            raise ValueError(f"alert < danger required (m pk-pk), got {self.alert:g}, {self.danger:g}")

    @classmethod
    def from_parameters(cls, monitoring) -> "ZoneLimits":
        """From ``physics.parameters.MonitoringParameters`` (or anything with those fields)."""
        return cls(monitoring.zone_ab, monitoring.zone_bc, monitoring.zone_cd, monitoring.min_speed_rpm,
                   monitoring.alert, monitoring.danger)

    def boundaries(self, speed: float) -> tuple[float, float, float]:
        """(A/B, B/C, C/D) boundaries [m pk-pk] at shaft speed ``speed`` [rad/s]: k / sqrt(n) um."""
        n = max(abs(float(speed)) * RPM_PER_RAD_S, self.min_speed_rpm)
        root = math.sqrt(n)
        return tuple(k / root * 1e-6 for k in (self.zone_ab, self.zone_bc, self.zone_cd))


@dataclass(frozen=True)
class Severity:
    """Judgement of one reading: ``zone`` A..D, API 670 ``alarm`` ("", "alert", "danger"),
    diagnostic ``level`` (OK/WARN/ERROR) and the boundaries used [m pk-pk]."""

    zone: str
    alarm: str
    level: int
    boundaries: tuple[float, float, float]


def classify(displacement_pp: float, speed: float, limits: ZoneLimits) -> Severity:
    """Zone, API 670 alarm and diagnostic level of a shaft displacement ``displacement_pp``
    [m pk-pk] at ``speed`` [rad/s]. A boundary value belongs to the higher zone."""
    s = float(displacement_pp)
    if not (math.isfinite(s) and s >= 0):
        raise ValueError(f"displacement_pp: must be finite and >= 0 m, got {displacement_pp!r}")
    bounds = limits.boundaries(speed)
    zone = ZONES[sum(s >= b for b in bounds)]
    alarm = "danger" if s >= limits.danger else "alert" if s >= limits.alert else ""
    alarm_level = {"danger": ERROR, "alert": WARN, "": OK}[alarm]
    return Severity(zone, alarm, max(_ZONE_LEVEL[zone], alarm_level), bounds)
