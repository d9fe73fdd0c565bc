"""The channel map: which DAQ channels are the probes and the keyphasor, and how to read them.

A YAML file, parsed and validated here into a frozen :class:`ChannelMap`. Every key, its unit and
its allowed range (``None`` = optional)::

    sample_rate: 25600          # Hz, (0, 1e7]; optional when the file carries it (TDMS
                                #   wf_increment, UFF58 abscissa increment, MDF4 or a time column)
    time: "Time"                # optional time channel or column [s]
    rotation: ccw               # ccw | cw, seen from the driving end (default ccw)
    keyphasor:                  # a once-per-revolution pulse channel ...
      channel: "Keyphasor"
      threshold: 2.5            # V, [-1000, 1000]; default midway between the pulse levels
      hysteresis: 0.5           # V, (0, 1000]; default 10 % of the pulse height
      edge: rising              # rising | falling
      angle_deg: 0              # deg, [-360, 360]: where the mark sits in the probes' angle frame
      pulses_per_rev: 1         # 1, [1, 1024]
      max_period_change: 0.3    # 1, (0, 1): largest change of the pulse period from one pulse to
                                #   the next before the pulses are called irregular
      # speed_channel: "RPM"    # ... or a speed channel instead (then no 1X phase); at the
      # speed_unit: rpm         #   probes' rate, or its own (interpolated): rpm | Hz | rad/s
    probes:                     # >= 1 probe pairs
      - name: brg1              # identifier [A-Za-z][A-Za-z0-9_]*; channels brg1_x, brg1_y
        station: damper         # a rig station name (damper, disk, support1..3) or z [m], [-100, 100]
        x: {channel: "Prox 1X", angle_deg: 45}     # deg, [-360, 360]
        y: {channel: "Prox 1Y", angle_deg: 135}
        sensitivity: 7.874      # in `unit`, (0, 1e9]: V = gap_voltage - sensitivity * d
        unit: V/mm              # V/mm | mV/um | V/mil | V/m, or m | mm | um | mil (a displacement)
        gap_voltage: -9.5       # V, [-100, 100]; optional, else each channel's mean is removed
        saturation: [-23, -1]   # V; optional linear range: samples outside it count as saturated
    slow_roll: [60, 90]         # rad/s, 0 <= lo < hi <= 1e5: 1X vector of this band subtracted
    operating_range: [160, 185] # rad/s, 0 <= lo < hi <= 1e5 (separation margins)
    rig: paper_table1.yaml      # optional rig file: relative to the map, or a bundled one
    direction: auto             # run_up | run_down | auto
    csv: {delimiter: ";", decimal: ","}   # optional; detected when absent

Channel names are the file's: TDMS ``group/channel`` (or ``channel`` where unique), HDF5 a
dataset path, MAT a variable (``struct/field`` for a field), UFF58 a record's name (id1) or
number, CSV/TSV a header name, MDF4 a channel name.

Sign convention (the rig's ProbeBlock): a probe reads V = gap_voltage - sensitivity * d, d the
shaft's displacement towards the probe. ``rotation: cw`` mirrors the probe angles (theta -> -theta)
so the rig's frame, in which the shaft turns from +x towards +y, holds.

Unknown keys are refused with the list of known ones; a value out of range names the key, the
value, the unit and the range (:class:`MapError`).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from ersfd_rig.physics.parameters import STATIONS

# V/m per (unit) of a probe's sensitivity; displacement units: m per unit of the channel
SENSITIVITY_UNITS = {"V/mm": 1e3, "mV/um": 1e3, "V/mil": 1.0 / 25.4e-6, "V/m": 1.0}
DISPLACEMENT_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "mil": 25.4e-6}
SPEED_UNITS = {"rpm": math.pi / 30.0, "Hz": 2.0 * math.pi, "rad/s": 1.0}
ROTATIONS = ("ccw", "cw")
EDGES = ("rising", "falling")
DIRECTIONS = ("run_up", "run_down", "auto")
DECIMALS = (".", ",")
_IDENTIFIER = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
MAX_RATE = 1e7      # Hz
MAX_SPEED = 1e5     # rad/s
MAX_VOLTS = 1000.0  # V


class MapError(ValueError):
    """A channel map key that is missing, unknown, of the wrong kind or out of its range."""


@dataclass(frozen=True)
class ProbeChannel:
    """One probe of a pair: the file's channel and its measuring angle [rad] (rig frame, ccw)."""

    channel: str
    angle: float


@dataclass(frozen=True)
class ProbePairMap:
    """A probe pair: ``name`` (its channels ``name_x``, ``name_y``), station, conversion."""

    name: str
    station: str | float
    x: ProbeChannel
    y: ProbeChannel
    sensitivity: float        # V/m (0 for a displacement channel)
    displacement_scale: float  # m per channel unit for a displacement channel, else 0
    gap_voltage: float | None  # V
    saturation: tuple[float, float] | None  # V

    @property
    def channels(self) -> tuple[ProbeChannel, ProbeChannel]:
        return (self.x, self.y)

    @property
    def channel_names(self) -> tuple[str, str]:
        return (f"{self.name}_x", f"{self.name}_y")


@dataclass(frozen=True)
class KeyphasorMap:
    """The speed reference: a pulse ``channel`` or a ``speed_channel`` (rad/s per unit ``speed_scale``)."""

    channel: str | None
    threshold: float | None   # V
    hysteresis: float | None  # V
    edge: str
    angle: float              # rad
    pulses_per_rev: int
    max_period_change: float  # 1
    speed_channel: str | None
    speed_scale: float        # rad/s per unit of the speed channel


@dataclass(frozen=True)
class ChannelMap:
    """A parsed map (module docstring); ``source`` is the file it came from (None: a mapping)."""

    sample_rate: float | None
    time: str | None
    rotation: str
    keyphasor: KeyphasorMap
    probes: tuple[ProbePairMap, ...]
    slow_roll: tuple[float, float] | None
    operating_range: tuple[float, float] | None
    rig: str | None
    direction: str
    csv_delimiter: str | None
    csv_decimal: str | None
    source: Path | None = None
    text: str = ""

    @property
    def channels(self) -> list[str]:
        """Every file channel the map reads (time, keyphasor or speed, probes), each once."""
        names = [self.time, self.keyphasor.channel, self.keyphasor.speed_channel]
        names += [c.channel for p in self.probes for c in p.channels]
        return list(dict.fromkeys(n for n in names if n))

    @property
    def probe_channel_names(self) -> list[str]:
        """The recording's probe channel names (``name_x``, ``name_y`` per pair, in map order)."""
        return [n for p in self.probes for n in p.channel_names]

    def rig_path(self) -> Path | None:
        """The rig file: relative to the map's folder, else a bundled one (config/), else None."""
        if self.rig is None:
            return None
        from ersfd_rig.physics.parameters import DEFAULT_CONFIG

        candidates = [Path(self.rig)]
        if self.source is not None and not Path(self.rig).is_absolute():
            candidates.insert(0, self.source.parent / self.rig)
        candidates.append(DEFAULT_CONFIG.parent / self.rig)
        for path in candidates:
            if path.is_file():
                return path
        raise MapError(f"rig = {self.rig!r}: no such file beside the map or among the bundled rig files "
                       f"({', '.join(p.name for p in sorted(DEFAULT_CONFIG.parent.glob('*.yaml')))})")


TOP_KEYS = ("sample_rate", "time", "rotation", "keyphasor", "probes", "slow_roll", "operating_range",
            "rig", "direction", "csv")
KEYPHASOR_KEYS = ("channel", "threshold", "hysteresis", "edge", "angle_deg", "pulses_per_rev",
                  "max_period_change", "speed_channel", "speed_unit")
PROBE_KEYS = ("name", "station", "x", "y", "sensitivity", "unit", "gap_voltage", "saturation")
AXIS_KEYS = ("channel", "angle_deg")
CSV_KEYS = ("delimiter", "decimal")


def _known(where: str, node, keys) -> dict:
    if not isinstance(node, dict):
        raise MapError(f"{where or 'map'}: expected a mapping with keys {', '.join(keys)}; got {node!r}")
    unknown = [k for k in node if k not in keys]
    if unknown:
        raise MapError(f"{where + '.' if where else ''}{unknown[0]}: unknown map key; known keys here: "
                       f"{', '.join(keys)}")
    return node


def _number(where: str, value, unit: str, lo: float, hi: float, *, lo_open=False, hi_open=False,
            integer=False) -> float:
    rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and int(value) != value):
        raise MapError(f"{where} = {value!r}: must be {kind} in {unit}, allowed range {rng}")
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        raise MapError(f"{where} = {value!r} {unit}: out of the allowed range {rng} {unit}")
    return int(v) if integer else v


def _choice(where: str, value, choices) -> str:
    if value not in choices:
        raise MapError(f"{where} = {value!r}: must be one of {', '.join(choices)}")
    return value


def _text(where: str, value) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = str(value)   # a UFF58 record number, a numeric column header
    if not isinstance(value, str) or not value:
        raise MapError(f"{where} = {value!r}: must be a non-empty channel name (text)")
    return value


def _band(where: str, value, unit: str, hi: float) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise MapError(f"{where} = {value!r}: must be [low, high] in {unit}, 0 <= low < high <= {hi:g}")
    lo_v = _number(f"{where}[0]", value[0], unit, 0.0, hi)
    hi_v = _number(f"{where}[1]", value[1], unit, 0.0, hi)
    if not lo_v < hi_v:
        raise MapError(f"{where} = {list(value)} {unit}: low must be < high (allowed 0 <= low < high <= {hi:g})")
    return lo_v, hi_v


def _angle(where: str, node: dict, mirror: bool) -> float:
    deg = _number(f"{where}.angle_deg", node.get("angle_deg", 0.0), "deg", -360.0, 360.0)
    return math.radians(-deg if mirror else deg)


def _keyphasor(node, mirror: bool) -> KeyphasorMap:
    node = _known("keyphasor", node, KEYPHASOR_KEYS)
    channel, speed = node.get("channel"), node.get("speed_channel")
    if (channel is None) == (speed is None):
        raise MapError("keyphasor: give exactly one of channel (a pulse channel) or speed_channel "
                       f"(got channel = {channel!r}, speed_channel = {speed!r})")
    scale = 0.0
    if speed is not None:
        scale = SPEED_UNITS[_choice("keyphasor.speed_unit", node.get("speed_unit", "rpm"), tuple(SPEED_UNITS))]
    threshold = node.get("threshold")
    hysteresis = node.get("hysteresis")
    return KeyphasorMap(
        channel=None if channel is None else _text("keyphasor.channel", channel),
        threshold=None if threshold is None else _number("keyphasor.threshold", threshold, "V",
                                                         -MAX_VOLTS, MAX_VOLTS),
        hysteresis=None if hysteresis is None else _number("keyphasor.hysteresis", hysteresis, "V", 0.0,
                                                           MAX_VOLTS, lo_open=True),
        edge=_choice("keyphasor.edge", node.get("edge", "rising"), EDGES),
        angle=_angle("keyphasor", node, mirror),
        pulses_per_rev=_number("keyphasor.pulses_per_rev", node.get("pulses_per_rev", 1), "pulses/rev", 1, 1024,
                               integer=True),
        max_period_change=_number("keyphasor.max_period_change", node.get("max_period_change", 0.3), "1",
                                  0.0, 1.0, lo_open=True, hi_open=True),
        speed_channel=None if speed is None else _text("keyphasor.speed_channel", speed),
        speed_scale=scale)


def _station(where: str, value) -> str | float:
    if isinstance(value, str):
        return _choice(where, value, STATIONS)
    return _number(where, value, "m", -100.0, 100.0)


def _probe(i: int, node, mirror: bool) -> ProbePairMap:
    where = f"probes[{i}]"
    node = _known(where, node, PROBE_KEYS)
    for key in ("name", "station", "x", "y", "sensitivity", "unit"):
        if key not in node:
            raise MapError(f"{where}.{key}: missing (a probe pair needs {', '.join(PROBE_KEYS[:6])})")
    name = node["name"]
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise MapError(f"{where}.name = {name!r}: must be an identifier (a letter, then letters, digits, _)")
    axes = []
    for axis in ("x", "y"):
        sub = _known(f"{where}.{axis}", node[axis], AXIS_KEYS)
        if "channel" not in sub:
            raise MapError(f"{where}.{axis}.channel: missing")
        axes.append(ProbeChannel(_text(f"{where}.{axis}.channel", sub["channel"]),
                                 _angle(f"{where}.{axis}", sub, mirror)))
    unit = _choice(f"{where}.unit", node["unit"], tuple(SENSITIVITY_UNITS) + tuple(DISPLACEMENT_UNITS))
    sensitivity = _number(f"{where}.sensitivity", node["sensitivity"], unit, 0.0, 1e9, lo_open=True)
    volts = unit in SENSITIVITY_UNITS
    gap = node.get("gap_voltage")
    saturation = node.get("saturation")
    if saturation is not None:
        if not isinstance(saturation, (list, tuple)) or len(saturation) != 2:
            raise MapError(f"{where}.saturation = {saturation!r}: must be [low, high] in V")
        lo = _number(f"{where}.saturation[0]", saturation[0], "V", -MAX_VOLTS, MAX_VOLTS)
        hi = _number(f"{where}.saturation[1]", saturation[1], "V", -MAX_VOLTS, MAX_VOLTS)
        if not lo < hi:
            raise MapError(f"{where}.saturation = {list(saturation)} V: low must be < high")
        saturation = (lo, hi)
    return ProbePairMap(
        name=name, station=_station(f"{where}.station", node["station"]), x=axes[0], y=axes[1],
        sensitivity=sensitivity * SENSITIVITY_UNITS[unit] if volts else 0.0,
        displacement_scale=0.0 if volts else sensitivity * DISPLACEMENT_UNITS[unit],
        gap_voltage=None if gap is None else _number(f"{where}.gap_voltage", gap, "V", -100.0, 100.0),
        saturation=saturation)


def _probes(node, mirror: bool) -> tuple[ProbePairMap, ...]:
    if not isinstance(node, list) or not node:
        raise MapError(f"probes = {node!r}: must be a list of one or more probe pairs")
    probes = tuple(_probe(i, p, mirror) for i, p in enumerate(node))
    names = [n for p in probes for n in (p.name,)]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise MapError(f"probes: name {dup[0]!r} is used by more than one pair; names must be unique")
    return probes


def parse_map(node, source: Path | None = None, text: str = "") -> ChannelMap:
    """Validate a map given as a mapping (e.g. ``yaml.safe_load`` of the file)."""
    node = _known("", node, TOP_KEYS)
    for key in ("keyphasor", "probes"):
        if key not in node:
            raise MapError(f"{key}: missing (a map needs keyphasor and probes)")
    rotation = _choice("rotation", node.get("rotation", "ccw"), ROTATIONS)
    mirror = rotation == "cw"
    csv = _known("csv", node.get("csv") or {}, CSV_KEYS)
    delimiter = csv.get("delimiter")
    if delimiter is not None and (not isinstance(delimiter, str) or len(delimiter) != 1):
        raise MapError(f"csv.delimiter = {delimiter!r}: must be one character, e.g. ',', ';' or a tab")
    rate = node.get("sample_rate")
    rig = node.get("rig")
    if rig is not None and not isinstance(rig, str):
        raise MapError(f"rig = {rig!r}: must be a file name (text)")
    return ChannelMap(
        sample_rate=None if rate is None else _number("sample_rate", rate, "Hz", 0.0, MAX_RATE, lo_open=True),
        time=None if node.get("time") is None else _text("time", node["time"]),
        rotation=rotation,
        keyphasor=_keyphasor(node["keyphasor"], mirror),
        probes=_probes(node["probes"], mirror),
        slow_roll=None if node.get("slow_roll") is None else _band("slow_roll", node["slow_roll"], "rad/s", MAX_SPEED),
        operating_range=(None if node.get("operating_range") is None
                         else _band("operating_range", node["operating_range"], "rad/s", MAX_SPEED)),
        rig=rig,
        direction=_choice("direction", node.get("direction", "auto"), DIRECTIONS),
        csv_delimiter=delimiter,
        csv_decimal=None if csv.get("decimal") is None else _choice("csv.decimal", csv["decimal"], DECIMALS),
        source=source, text=text)


def load_map(path) -> ChannelMap:
    """Read and validate the map file at ``path``."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise MapError(f"--map {path}: cannot read ({exc.strerror})") from exc
    try:
        node = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapError(f"--map {path}: not valid YAML ({str(exc).splitlines()[0]})") from exc
    return parse_map(node, source=path.resolve(), text=text)
