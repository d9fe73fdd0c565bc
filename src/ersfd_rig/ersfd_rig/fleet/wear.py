"""Slow degradation: the rig's parameters against simulated time t [s].

Three laws, each optional (FLEET.yaml's ``wear``):

``unbalance_growth: {rate: R}``
    delta(t) = delta_0 + R t, R [kg m/s]: deposits building up or erosion on the disk
    (``unbalance.delta``; its phase is kept).
``clearance_growth: {rate: R}``
    c(t) = c_0 + R t, R [m/s]: the damper's journal and housing wearing
    (``damper.clearance``).
``oil_temperature: {start: T0, end: T1, time_constant: TAU, grade: VG, density_15: RHO}``
    the oil warms as a first-order system, T(t) = T1 + (T0 - T1) exp(-t / TAU) [C], and the
    damper's viscosity follows it, mu(t) = rho(T) nu(T) of ISO VG ``grade`` by Walther's
    equation (:mod:`ersfd_rig.fleet.viscosity`; ``damper.viscosity``). TAU [s]; RHO [kg/m^3].

A live rig takes the values in steps: every ``update_interval`` [s] of simulated time (default
10 s) the laws' values are sent to the simulator as one ``wear`` fault (physics/faults.py, through
the simulator's inject_fault service, so it is published as a FaultEvent like any fault), so a
slow drift costs a handful of messages an hour and every step is one line of the ground-truth
log.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ersfd_rig.physics.faults import Fault, parse_fault
from ersfd_rig.physics.parameters import ParameterError, RigParameters

from .viscosity import Oil, TEMPERATURE_RANGE, iso_vg_oil

UPDATE_INTERVAL = 10.0
"""s: default simulated time between two wear updates of a live rig."""
FAULT_KEYS = {"unbalance.delta": "delta", "damper.clearance": "clearance", "damper.viscosity": "viscosity"}
"""The rig parameter each wear law sets -> its key in a ``wear`` fault spec."""
LAWS = ("unbalance_growth", "clearance_growth", "oil_temperature", "update_interval")


def _number(key: str, value, unit: str, lo: float, hi: float) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and lo <= value <= hi
    if not ok:
        raise ParameterError(f"wear.{key} = {value!r} {unit}; allowed: a number in [{lo:g}, {hi:g}] {unit}")
    return float(value)


@dataclass(frozen=True)
class OilTemperature:
    """T(t) = ``end`` + (``start`` - ``end``) exp(-t / ``time_constant``) [C, s] of ``oil``."""

    oil: Oil
    start: float
    end: float
    time_constant: float

    def temperature(self, t: float) -> float:
        """T [C] at ``t`` [s]."""
        return self.end + (self.start - self.end) * math.exp(-t / self.time_constant)


@dataclass(frozen=True)
class Wear:
    """A rig's wear laws (module docstring); a rate of 0 or an absent oil law: no change."""

    unbalance_rate: float = 0.0
    clearance_rate: float = 0.0
    oil: OilTemperature | None = None
    update_interval: float = UPDATE_INTERVAL

    @property
    def active(self) -> bool:
        return bool(self.unbalance_rate or self.clearance_rate or self.oil)

    def values(self, base: RigParameters, t: float) -> dict:
        """The dotted keys the laws set at ``t`` [s], from the rig's values ``base`` at t = 0."""
        out = {}
        if self.unbalance_rate:
            out["unbalance.delta"] = base.unbalance.delta + self.unbalance_rate * t
        if self.clearance_rate:
            out["damper.clearance"] = base.damper.clearance + self.clearance_rate * t
        if self.oil:
            out["damper.viscosity"] = self.oil.oil.dynamic_viscosity(self.oil.temperature(t))
        return out

    def updates(self, base: RigParameters, duration: float) -> list[tuple[float, dict]]:
        """(t [s], values) of every update in (0, ``duration``], every ``update_interval`` s."""
        if not self.active:
            return []
        count = int(math.floor(duration / self.update_interval + 1e-9))
        return [(k * self.update_interval, self.values(base, k * self.update_interval)) for k in range(1, count + 1)]


def wear_fault(values: dict) -> Fault:
    """The ``wear`` fault (physics/faults.py) that brings a live rig to ``values`` (dotted keys)."""
    return parse_fault("wear:" + ",".join(f"{FAULT_KEYS[k]}={v:.17g}" for k, v in values.items()))


def parse_wear(spec) -> Wear:
    """FLEET.yaml's ``wear`` mapping as :class:`Wear` (None or {}: no wear)."""
    spec = spec or {}
    if not isinstance(spec, dict):
        raise ParameterError(f"wear = {spec!r}; allowed: a mapping of {', '.join(LAWS)}")
    unknown = sorted(set(spec) - set(LAWS))
    if unknown:
        raise ParameterError(f"wear: law {unknown[0]!r} unknown; allowed: {', '.join(LAWS)}")
    rate = {}
    for law, unit, hi in (("unbalance_growth", "kg m/s", 1e-2), ("clearance_growth", "m/s", 1e-5)):
        args = spec.get(law) or {}
        if set(args) - {"rate"}:
            raise ParameterError(f"wear.{law}: keys {sorted(args)}; allowed: rate [{unit}]")
        rate[law] = _number(f"{law}.rate", args.get("rate", 0.0), unit, 0.0, hi)
    interval = _number("update_interval", spec.get("update_interval", UPDATE_INTERVAL), "s", 1e-3, 1e6)
    return Wear(rate["unbalance_growth"], rate["clearance_growth"], _oil_temperature(spec.get("oil_temperature")),
                interval)


def _oil_temperature(args) -> OilTemperature | None:
    if not args:
        return None
    allowed = {"start", "end", "time_constant", "grade", "density_15"}
    unknown = sorted(set(args) - allowed)
    if unknown:
        raise ParameterError(f"wear.oil_temperature: key {unknown[0]!r} unknown; allowed: {', '.join(sorted(allowed))}")
    lo, hi = TEMPERATURE_RANGE
    oil = iso_vg_oil(args.get("grade", "VG32"), _number("oil_temperature.density_15", args.get("density_15", 870.0),
                                                        "kg/m^3", 600.0, 1200.0))
    law = OilTemperature(oil, _number("oil_temperature.start", args.get("start"), "C", lo, hi),
                         _number("oil_temperature.end", args.get("end"), "C", lo, hi),
                         _number("oil_temperature.time_constant", args.get("time_constant"), "s", 1e-3, 1e7))
    for t in (law.start, law.end):
        oil.kinematic_viscosity(t)   # refuses a temperature beyond Walther's range now, not mid-run
    return law
