"""Rig parameters: one typed, validated set covering Table 1 of the paper and what it leaves out.

The shipped default is ``config/paper_table1.yaml`` (the paper's Table 1 rig). A parameter file
must set every key; ``overrides`` (the CLI's ``--set key=value``) change single dotted keys.
Every value is checked against its allowed range; a missing, unknown, non-finite or
out-of-range value raises :class:`ParameterError` naming the key, the value, the unit and the
allowed range.

Derived quantities (omega_0, w1, U, B, mode shapes, the proportional support damping) are not
stored here: :mod:`ersfd_rig.physics.rotor` and :mod:`ersfd_rig.physics.linear` compute them.
"""
from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from ersfd_rig.physics.ring_states import RING_STATE_CHOICES

DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "config" / "paper_table1.yaml"
"""The paper's Table 1 rig as shipped in the source tree (also installed to share/ersfd_rig/config)."""

STATIONS = ("damper", "disk", "support1", "support2", "support3")
"""Named axial stations a probe may sit at (see :meth:`RigParameters.station_z`)."""


class ParameterError(ValueError):
    """A rig parameter is missing, unknown, non-finite or out of its allowed range."""


def _p(unit: str, lo: float | None = None, hi: float | None = None, *, choices: tuple = (),
       symbol: str = "", lo_open: bool = False, optional: bool = False, absent: Any = None):
    """Field metadata: unit, allowed range [lo, hi] (open at lo if ``lo_open``) or choices.

    ``absent``: for a key added after rig files were written (an older recording stores its rig),
    the value a file without the key means (the shipped default); None: the key is required.
    """
    return field(metadata=dict(unit=unit, lo=lo, hi=hi, choices=choices, symbol=symbol,
                               lo_open=lo_open, optional=optional, absent=absent))


@dataclass(frozen=True)
class RotorParameters:
    """4-DOF rigid rotor (eq. 15, Table 1)."""

    mass: float = _p("kg", 0.0, 1e6, symbol="m", lo_open=True)
    inertia_diametral: float = _p("kg m^2", 0.0, 1e6, symbol="J_d", lo_open=True)
    inertia_polar: float = _p("kg m^2", 0.0, 1e6, symbol="J_p")
    l1: float = _p("m", 0.0, 100.0, symbol="l_1", lo_open=True)
    l2: float = _p("m", 0.0, 100.0, symbol="l_2", lo_open=True)
    l3: float = _p("m", 0.0, 100.0, symbol="l_3", lo_open=True)


@dataclass(frozen=True)
class SupportParameters:
    """The three elastic supports (eq. 15): stiffness k_i, damping c_i or zeta1, model."""

    stiffness: tuple = _p("N/m", 0.0, 1e12, symbol="k_i", lo_open=True)
    damping: tuple | None = _p("N s/m", 0.0, 1e9, symbol="c_i", optional=True)
    zeta1: float = _p("-", 0.0, 1.0, symbol="zeta_1")
    model: str = _p("", choices=("linear", "rolling_element"))


@dataclass(frozen=True)
class BearingParameters:
    """Rolling-element bearings of the supports (eq. 13-14), used by ``supports.model = rolling_element``."""

    kind: str = _p("", choices=("ball", "roller"))
    n_elements: int = _p("-", 3, 200, symbol="N_b")
    inner_race_radius: float = _p("m", 0.0, 10.0, symbol="R_bi", lo_open=True)
    outer_race_radius: float = _p("m", 0.0, 10.0, symbol="R_bo", lo_open=True)
    preload: float = _p("m", 0.0, 1e-3, symbol="-delta_0*", lo_open=True)
    stiffness_ratio: float = _p("-", 1.0, 1e6, lo_open=True)
    element_damping: float = _p("N s/m", 0.0, 1e9, symbol="c_j")


@dataclass(frozen=True)
class DamperParameters:
    """The ERSFD / SFD at support 2 (eq. 1-12, Table 1)."""

    type: str = _p("", choices=("ersfd", "sfd"))
    clearance: float = _p("m", 0.0, 0.1, symbol="c", lo_open=True)
    radius: float = _p("m", 0.0, 10.0, symbol="R", lo_open=True)
    length: float = _p("m", 0.0, 10.0, symbol="L", lo_open=True)
    viscosity: float = _p("Pa s", 0.0, 100.0, symbol="mu")
    boss_height: float = _p("m", 0.0, 0.1, symbol="h_00")
    ring_thickness: float = _p("m", 0.0, 0.1, symbol="h_01")
    seepage_velocity: float = _p("m/s", -10.0, 10.0, symbol="v_d")
    ring_state: str = _p("", choices=RING_STATE_CHOICES)
    boss_count: int = _p("-", 2, 1000, symbol="n_b", absent=12)
    ring_modulus: float = _p("Pa", 0.0, 1e13, symbol="E", lo_open=True, absent=2.1e11)
    ring_density: float = _p("kg/m^3", 0.0, 1e5, symbol="rho_r", absent=0.0)
    seepage: str = _p("", choices=("given", "holes"), absent="given")
    hole_count: int = _p("-", 1, 100000, symbol="n_h", absent=12)
    hole_diameter: float = _p("m", 0.0, 0.1, symbol="d_h", lo_open=True, absent=1.0e-3)
    oil_density: float = _p("kg/m^3", 0.0, 1e5, symbol="rho", lo_open=True, absent=850.0)
    discharge_coefficient: float = _p("-", 0.0, 1.0, symbol="C_d", lo_open=True, absent=0.61)
    eps_max: float = _p("-", 0.5, 0.9999)
    contact_stiffness: float = _p("N/m", 0.0, 1e13, lo_open=True)


@dataclass(frozen=True)
class PlaneMass:
    """A mass at an axial plane of the rotor (a balancing or trial mass; not in the paper).

    ``plane``: a station name (``disk``, ...) or an axial position z [m] (disk at 0);
    ``mass_radius``: m r [kg m]; ``angle_deg``: its angle [deg] in the rotor-fixed frame of
    ``unbalance.phase``, in the direction of rotation from the keyphasor mark.
    """

    plane: Any = _p("m or station name", -100.0, 100.0)
    mass_radius: float = _p("kg m", 0.0, 10.0, symbol="m r")
    angle_deg: float = _p("deg", -360.0, 360.0)


@dataclass(frozen=True)
class UnbalanceParameters:
    """Rotor unbalance (eq. 15 right-hand side): the disk's delta at phase, plus plane masses
    (:mod:`ersfd_rig.physics.unbalance` turns both into the rotor's forcing)."""

    delta: float = _p("kg m", 0.0, 10.0, symbol="delta")
    phase: float = _p("rad", -2 * math.pi, 2 * math.pi)
    masses: tuple = _p("list of {plane, mass_radius, angle_deg}", absent=())


@dataclass(frozen=True)
class OperationParameters:
    """Operating speed range, for API 684 separation margins (not in the paper)."""

    speed_range: tuple = _p("rad/s", 0.0, 1e5)


@dataclass(frozen=True)
class MonitoringParameters:
    """Vibration severity limits of the probes' shaft relative displacement (not in the paper).

    Zone boundaries S_pp = k / sqrt(n) um pk-pk, n in r/min (ISO 7919-3 Annex A / ISO 20816-3;
    see ``analysis.vibration_zones``), API 670 alert/danger set-points, and the probe output's
    OK band (a voltage outside it: probe fault).
    """

    zone_ab: float = _p("um (r/min)^0.5", 0.0, 1e6, symbol="k_AB", lo_open=True)
    zone_bc: float = _p("um (r/min)^0.5", 0.0, 1e6, symbol="k_BC", lo_open=True)
    zone_cd: float = _p("um (r/min)^0.5", 0.0, 1e6, symbol="k_CD", lo_open=True)
    min_speed_rpm: float = _p("r/min", 0.0, 1e6, lo_open=True)
    alert: float = _p("m", 0.0, 1.0, lo_open=True)
    danger: float = _p("m", 0.0, 1.0, lo_open=True)
    probe_ok_min: float = _p("V", -50.0, 50.0)
    probe_ok_max: float = _p("V", -50.0, 50.0)


@dataclass(frozen=True)
class ProbeParameters:
    """An X/Y pair of virtual proximity probes at one axial station (not in the paper)."""

    name: str = _p("")
    station: Any = _p("m or station name", -100.0, 100.0)
    angle_x_deg: float = _p("deg", -360.0, 360.0)
    angle_y_deg: float = _p("deg", -360.0, 360.0)
    sensitivity: float = _p("V/m", 0.0, 1e6, lo_open=True)
    gap_voltage: float = _p("V", -50.0, 50.0)
    noise: float = _p("m", 0.0, 1e-2)
    runout: float = _p("m", 0.0, 1e-2)


@dataclass(frozen=True)
class RigParameters:
    """The whole rig. Build it with :func:`load_parameters`."""

    rotor: RotorParameters
    supports: SupportParameters
    bearing: BearingParameters
    damper: DamperParameters
    unbalance: UnbalanceParameters
    operation: OperationParameters
    monitoring: MonitoringParameters
    probes: tuple  # of ProbeParameters

    def station_z(self, station: str | float) -> float:
        """Axial position z [m] of a named station (disk at z = 0, see model.md) or a number."""
        r = self.rotor
        named = {"damper": r.l2, "disk": 0.0, "support1": r.l1 + r.l2, "support2": r.l2,
                 "support3": -r.l3}
        if isinstance(station, str):
            return named[station]
        return float(station)

    def probe_channels(self) -> tuple[list[str], list[float], list[float]]:
        """(channel names, axial positions z [m], measuring-axis angles [rad] from +x towards +y)
        of the probe channels: ``<name>_x`` then ``<name>_y`` of each ``probes`` pair, in the
        order of ProbeBlock's channels."""
        names = [f"{p.name}_{axis}" for p in self.probes for axis in ("x", "y")]
        positions = [self.station_z(p.station) for p in self.probes for _ in ("x", "y")]
        angles = [math.radians(a) for p in self.probes for a in (p.angle_x_deg, p.angle_y_deg)]
        return names, positions, angles

    @property
    def support_z(self) -> tuple[float, float, float]:
        """Axial positions z_i [m] of supports 1, 2, 3: (l1 + l2, l2, -l3)."""
        return (self.station_z("support1"), self.station_z("support2"), self.station_z("support3"))

    def replace(self, **changes: Any) -> "RigParameters":
        """A copy with dotted keys changed and validated, e.g. ``replace(**{"damper.type": "sfd"})``."""
        return load_parameters(self.to_dict(), changes)

    def to_dict(self) -> dict:
        """Plain nested dict (the YAML layout)."""
        return _to_plain(dataclasses.asdict(self))


SECTIONS = {
    "rotor": RotorParameters, "supports": SupportParameters, "bearing": BearingParameters,
    "damper": DamperParameters, "unbalance": UnbalanceParameters, "operation": OperationParameters,
    "monitoring": MonitoringParameters,
}
_TUPLE_LENGTHS = {("supports", "stiffness"): 3, ("supports", "damping"): 3, ("operation", "speed_range"): 2}


def _to_plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    return value


def _range_text(meta: Mapping) -> str:
    if meta["choices"]:
        return "one of " + ", ".join(meta["choices"])
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    unit = "" if meta["unit"] == "-" else meta["unit"]
    return f"{left}{lo:g}, {hi:g}] {unit}".rstrip()


def _fail(key: str, value: Any, meta: Mapping, why: str) -> None:
    unit = f" {meta['unit']}" if meta["unit"] not in ("", "-") and not meta["choices"] else ""
    raise ParameterError(f"parameter {key} = {value!r}{unit} {why}; allowed: {_range_text(meta)}")


def _check_number(key: str, value: Any, meta: Mapping, integer: bool = False) -> float | int:
    if isinstance(value, str):
        # PyYAML (YAML 1.1) reads "1.0e6" (no exponent sign) as text: accept numeric text.
        try:
            value = float(value)
        except ValueError:
            _fail(key, value, meta, "is not a number")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(key, value, meta, "is not a number")
    if integer and float(value) != int(value):
        _fail(key, value, meta, "is not a whole number")
    if not math.isfinite(value):
        _fail(key, value, meta, "is not finite")
    lo, hi = meta["lo"], meta["hi"]
    if (lo is not None and (value < lo or (meta["lo_open"] and value == lo))) or (hi is not None and value > hi):
        _fail(key, value, meta, "is out of range")
    return int(value) if integer else float(value)


def _check_field(section: str, f: dataclasses.Field, value: Any, key: str) -> Any:
    meta = f.metadata
    if value is None:
        if meta["optional"]:
            return None
        _fail(key, value, meta, "is empty")
    if meta["choices"]:
        if value not in meta["choices"]:
            _fail(key, value, meta, "is not allowed")
        return value
    length = _TUPLE_LENGTHS.get((section, f.name))
    if length is not None:
        if not isinstance(value, (list, tuple)) or len(value) != length:
            _fail(key, value, meta, f"must be a list of {length} numbers")
        return tuple(_check_number(f"{key}[{i}]", v, meta) for i, v in enumerate(value))
    if f.name == "masses":
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"parameter {key} = {value!r} must be a list of {{plane: disk | z in m, "
                                 f"mass_radius: kg m, angle_deg: deg}}")
        return tuple(_build(PlaneMass, m, f"{key}.{i}", "unbalance") for i, m in enumerate(value))
    if f.name in ("station", "plane"):
        if isinstance(value, str):
            if value not in STATIONS:
                raise ParameterError(f"parameter {key} = {value!r} is not a station; allowed: "
                                     f"{', '.join(STATIONS)} or an axial position z in [-100, 100] m")
            return value
        return _check_number(key, value, meta)
    if f.name == "name":
        if not isinstance(value, str) or not value.isidentifier():
            raise ParameterError(f"parameter {key} = {value!r} must be a name of letters, digits and _")
        return value
    return _check_number(key, value, meta, integer=f.type in ("int", int))


def _build(cls, data: Any, prefix: str, section: str):
    if not isinstance(data, Mapping):
        raise ParameterError(f"parameter {prefix} must be a mapping of keys, got {data!r}")
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ParameterError(f"unknown parameter {prefix}.{unknown[0]}; known keys of {prefix}: {', '.join(names)}")
    values = {}
    for f in dataclasses.fields(cls):
        key = f"{prefix}.{f.name}"
        if f.name not in data and f.metadata["absent"] is not None:
            values[f.name] = f.metadata["absent"]
            continue
        if f.name not in data:
            raise ParameterError(f"parameter {key} is missing ({f.metadata['unit'] or 'text'}, allowed: "
                                 f"{_range_text(f.metadata)}); start from {DEFAULT_CONFIG.name}")
        values[f.name] = _check_field(section, f, data[f.name], key)
    return cls(**values)


def _cross_checks(p: RigParameters) -> None:
    """Checks that involve more than one key."""
    lo, hi = p.operation.speed_range
    if hi < lo:
        raise ParameterError(f"parameter operation.speed_range = [{lo:g}, {hi:g}] rad/s must be increasing")
    b = p.bearing
    if b.outer_race_radius <= b.inner_race_radius:
        raise ParameterError(f"parameter bearing.outer_race_radius = {b.outer_race_radius:g} m must exceed "
                             f"bearing.inner_race_radius = {b.inner_race_radius:g} m")
    m = p.monitoring
    if not m.zone_ab < m.zone_bc < m.zone_cd:
        raise ParameterError(f"parameters monitoring.zone_ab, zone_bc, zone_cd = {m.zone_ab:g}, {m.zone_bc:g}, "
                             f"{m.zone_cd:g} um (r/min)^0.5 must be increasing")
    if not m.alert < m.danger:
        raise ParameterError(f"parameter monitoring.danger = {m.danger:g} m must exceed monitoring.alert = "
                             f"{m.alert:g} m")
    if not m.probe_ok_min < m.probe_ok_max:
        raise ParameterError(f"parameter monitoring.probe_ok_max = {m.probe_ok_max:g} V must exceed "
                             f"monitoring.probe_ok_min = {m.probe_ok_min:g} V")
    names = [probe.name for probe in p.probes]
    if len(set(names)) != len(names):
        raise ParameterError(f"parameter probes: names must be unique, got {names}")
    r = p.rotor
    if r.inertia_polar > 2.0 * r.inertia_diametral * (1 + 1e-9):
        # Perpendicular-axis theorem: any rigid body has Jp <= 2 Jd (equality: a thin disk).
        raise ParameterError(f"parameter rotor.inertia_polar = {r.inertia_polar:g} kg m^2 exceeds "
                             f"2 J_d = {2 * r.inertia_diametral:g} kg m^2, impossible for a rigid body")


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``["damper.clearance=2e-4", "supports.stiffness=[1e6, 3e6, 6e6]"]`` -> dict (values parsed as YAML)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set {item!r}: expected KEY=VALUE, e.g. damper.clearance=2.5e-4")
        try:
            out[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ParameterError(f"--set {item!r}: value is not valid YAML ({exc.problem})") from None
    return out


def _apply_override(data: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ParameterError(f"unknown parameter {key}: {where} is not an index of a list of {len(node)}")
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            raise ParameterError(f"unknown parameter {key}; known sections: {', '.join(list(SECTIONS) + ['probes'])}")
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise ParameterError(f"unknown parameter {key}")
        node[int(last)] = value
    elif isinstance(node, dict) and last in node:
        node[last] = value
    else:
        known = ", ".join(node) if isinstance(node, dict) else ""
        raise ParameterError(f"unknown parameter {key}" + (f"; known keys there: {known}" if known else ""))


def read_yaml(path: str | Path) -> dict:
    """Read a parameter file into a dict, with a clear error for a missing or malformed file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {path}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"parameter file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"parameter file {path} must hold a mapping of sections, got {type(data).__name__}")
    return data


def with_default_sections(data: Mapping) -> dict:
    """``data`` with every section it lacks taken from the shipped Table 1 rig: for rig
    parameters stored in a recording made before that section existed (e.g. ``monitoring``),
    so an old recording stays readable. A parameter file given by a user is not completed."""
    defaults = read_yaml(DEFAULT_CONFIG)
    return {**{k: v for k, v in defaults.items() if k not in data}, **data}


def load_parameters(source: str | Path | Mapping | None = None,
                    overrides: Mapping[str, Any] | None = None) -> RigParameters:
    """Load and validate the rig.

    ``source``: a YAML path, an already parsed mapping, or None for the paper's Table 1 rig.
    ``overrides``: dotted keys (``"damper.clearance"``, ``"probes.0.noise"``) to values.
    """
    if source is None:
        data = read_yaml(DEFAULT_CONFIG)
    elif isinstance(source, Mapping):
        data = copy.deepcopy(dict(source))
    else:
        data = read_yaml(source)
    for key, value in (overrides or {}).items():
        _apply_override(data, key, value)
    known = list(SECTIONS) + ["probes"]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ParameterError(f"unknown parameter section {unknown[0]}; known sections: {', '.join(known)}")
    sections = {}
    for name, cls in SECTIONS.items():
        if name not in data:
            raise ParameterError(f"parameter section {name} is missing; start from {DEFAULT_CONFIG.name}")
        sections[name] = _build(cls, data[name], name, name)
    probes = data.get("probes")
    if not isinstance(probes, list) or not probes:
        raise ParameterError(f"parameter probes = {probes!r} must be a non-empty list of probe stations")
    sections["probes"] = tuple(_build(ProbeParameters, pr, f"probes.{i}", "probes") for i, pr in enumerate(probes))
    params = RigParameters(**sections)
    _cross_checks(params)
    return params
