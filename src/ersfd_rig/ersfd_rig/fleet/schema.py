"""FLEET.yaml: a fleet of rigs, each with its parameters, operating profile, wear and faults.

SI units throughout (s, rad/s, m, kg m, C for oil temperatures). Every key but ``rigs`` is
optional::

    seed: 7                  # the seed of every random choice (spreads, random faults)
    base: null               # rig file every rig starts from; null: the paper's Table 1 rig
    duration: 3600.0         # [s] simulated; the command's --duration overrides it
    coast_down: {friction: 2.0, viscous: 0.5}   # drag torque a + b w of coasts and trips
                                                # (a [N m], b [N m s/rad]; fleet/profiles.py)
    spreads:                 # seeded random spreads of the base rig's values, per rig
      damper.clearance: {relative: 0.03}        # x = x0 (1 + 0.03 z), z ~ N(0, 1) cut at +-3
      unbalance.phase: {uniform: [-3.14159, 3.14159]}   # x ~ U(lo, hi)
    profiles:                # named operating profiles (fleet/profiles.py): lists of segments
      duty: [{ramp: {to: 170.0, duration: 30.0}}, {hold: {duration: 600.0}},
             {change: {to: 180.0, duration: 10.0}}, {trip: {}}]
    profile: duty            # the rigs' default profile; default: ramp to 170 rad/s in 30 s, hold
    wear:                    # the rigs' default wear laws (fleet/wear.py)
      unbalance_growth: {rate: 1.0e-7}          # [kg m/s]
      clearance_growth: {rate: 1.0e-11}         # [m/s]
      oil_temperature: {start: 40.0, end: 70.0, time_constant: 900.0, grade: VG32}
      update_interval: 10.0                     # [s]
    random_faults:           # a Poisson process per rig (seeded), of the existing fault kinds
      mean_interval: 7200.0  # [s] mean simulated time between two faults of one rig
      kinds: ["rub:clearance=2e-4", "blade_loss:delta=2e-3,angle=90"]
      window: [60.0, 3600.0] # [s] faults fire only in this span
    rigs:                    # a count (that many rigs rig00, rig01, ...) or a list:
      - name: rig00          # the rig's ROS namespace (recording/rig_namespace.py's rule)
        profile: duty
        overrides: {damper.clearance: 2.8e-4}   # dotted keys, after the spreads
        wear: {...}          # replaces the fleet's wear for this rig
        faults:              # scheduled: a fault spec of physics/faults.py (no @ trigger)
          - {at: 300.0, fault: "blade_loss:delta=1e-3,angle=30"}     # at [s] simulated

Every error names the key, the value, its unit and the allowed range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ersfd_rig.physics.parameters import ParameterError
from ersfd_rig.recording.rig_namespace import NAME_RULE, check_namespace

TOP_KEYS = ("seed", "base", "duration", "coast_down", "spreads", "profiles", "profile", "wear", "random_faults", "rigs")
RIG_KEYS = ("name", "profile", "overrides", "wear", "faults")
DEFAULT_PROFILE = [{"ramp": {"to": 170.0, "duration": 30.0}}, {"hold": {"duration": 1e7}}]
"""Ramp to 170 rad/s (inside Table 1's operating range, past the first critical) in 30 s, then hold."""
DEFAULT_SPREADS = {"damper.clearance": {"relative": 0.03}, "unbalance.delta": {"relative": 0.2},
                   "unbalance.phase": {"uniform": [-math.pi, math.pi]}, "supports.stiffness": {"relative": 0.05}}
"""`--rigs N`: machining tolerance on the clearance, balance quality and its angle, and support
stiffness as built: the spread between nominally identical rigs."""
DEFAULT_DURATION = 600.0
"""s of simulated time a fleet runs when neither FLEET.yaml nor --duration says."""
RIG_COUNT_RANGE = (1, 4096)


@dataclass(frozen=True)
class RigSpec:
    """One rig as FLEET.yaml writes it (``faults``: (at [s], spec) pairs)."""

    name: str
    profile: str | None = None
    overrides: dict = field(default_factory=dict)
    wear: dict | None = None
    faults: tuple = ()


@dataclass(frozen=True)
class FleetSpec:
    """A parsed FLEET.yaml (module docstring); values checked, physics not yet built."""

    rigs: tuple
    seed: int = 0
    base: str | None = None
    duration: float = DEFAULT_DURATION
    coast_down: dict = field(default_factory=dict)
    spreads: dict = field(default_factory=dict)
    profiles: dict = field(default_factory=dict)
    profile: str | None = None
    wear: dict = field(default_factory=dict)
    random_faults: dict = field(default_factory=dict)


def _fail(key: str, value, allowed: str):
    raise ParameterError(f"fleet {key} = {value!r}; allowed: {allowed}")


def _mapping(key: str, value) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        _fail(key, value, "a mapping")
    return dict(value)


def _number(key: str, value, unit: str, lo: float, hi: float) -> float:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and lo <= value <= hi):
        _fail(key, value, f"a number in [{lo:g}, {hi:g}] {unit}")
    return float(value)


def _rig(i: int, item) -> RigSpec:
    key = f"rigs[{i}]"
    item = _mapping(key, item)
    unknown = sorted(set(item) - set(RIG_KEYS))
    if unknown:
        _fail(f"{key}.{unknown[0]}", item[unknown[0]], f"keys {', '.join(RIG_KEYS)}")
    name = item.get("name", f"rig{i:02d}")
    try:
        name = check_namespace(name, f"{key}.name") if isinstance(name, str) and name.strip("/") else None
    except ValueError:
        name = None
    if name is None:
        _fail(f"{key}.name", item.get("name"), f"a rig's ROS namespace: {NAME_RULE}")
    faults = []
    for j, f in enumerate(item.get("faults") or []):
        f = _mapping(f"{key}.faults[{j}]", f)
        if set(f) != {"at", "fault"} or not isinstance(f["fault"], str):
            _fail(f"{key}.faults[{j}]", f, "{at: S [s], fault: SPEC}")
        if "@" in f["fault"]:
            _fail(f"{key}.faults[{j}].fault", f["fault"], "a fault spec without @ (the time is `at`)")
        faults.append((_number(f"{key}.faults[{j}].at", f["at"], "s", 0.0, 1e9), f["fault"]))
    return RigSpec(name, item.get("profile"), _mapping(f"{key}.overrides", item.get("overrides")),
                   item.get("wear"), tuple(faults))


def _rigs(value) -> tuple:
    if isinstance(value, int) and not isinstance(value, bool):
        lo, hi = RIG_COUNT_RANGE
        if not lo <= value <= hi:
            _fail("rigs", value, f"a count in [{lo}, {hi}] or a list of rigs")
        return tuple(RigSpec(f"rig{i:02d}") for i in range(value))
    if not isinstance(value, list) or not value:
        _fail("rigs", value, "a count or a non-empty list of rigs")
    rigs = tuple(_rig(i, item) for i, item in enumerate(value))
    names = [r.name for r in rigs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        _fail("rigs[].name", twice[0], "a name given to one rig only")
    return rigs


def parse_fleet(data) -> FleetSpec:
    """A FLEET.yaml mapping as a :class:`FleetSpec`; ParameterError naming the key at fault."""
    data = _mapping("(file)", data)
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        _fail(unknown[0], data[unknown[0]], f"keys {', '.join(TOP_KEYS)}")
    if "rigs" not in data:
        _fail("rigs", None, "a count or a list of rigs (required)")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        _fail("seed", seed, "an integer >= 0")
    profiles = _mapping("profiles", data.get("profiles"))
    spec = FleetSpec(_rigs(data["rigs"]), seed, data.get("base"),
                     _number("duration", data.get("duration", DEFAULT_DURATION), "s", 0.0, 1e9),
                     _mapping("coast_down", data.get("coast_down")), _mapping("spreads", data.get("spreads")),
                     profiles, data.get("profile"), _mapping("wear", data.get("wear")),
                     _mapping("random_faults", data.get("random_faults")))
    for rig in spec.rigs:
        name = rig.profile or spec.profile
        if name is not None and name not in profiles:
            _fail(f"profile of {rig.name}", name, f"a name under profiles: {', '.join(profiles) or '(none given)'}")
    return spec


def load_fleet(path: str | Path) -> FleetSpec:
    """FLEET.yaml at ``path``; a ``base`` rig file is taken relative to the fleet file's folder."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(f"fleet file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"fleet file {path}: not YAML ({exc})") from None
    spec = parse_fleet(data)
    if spec.base is not None:
        base = Path(spec.base)
        spec = FleetSpec(**{**spec.__dict__, "base": str(base if base.is_absolute() else path.parent / base)})
    return spec


def fleet_of(count: int, seed: int = 0, duration: float = DEFAULT_DURATION) -> FleetSpec:
    """`--rigs N`: N Table 1 rigs spread by :data:`DEFAULT_SPREADS`, the default profile."""
    return parse_fleet({"rigs": count, "seed": seed, "duration": duration, "spreads": DEFAULT_SPREADS})
