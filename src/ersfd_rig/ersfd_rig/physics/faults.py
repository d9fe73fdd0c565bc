"""Faults a run can have injected, so a monitoring system's alarms meet a known cause.

A fault is written as ``KIND[:key=value,...][@time=S | @speed=W]``:

``blade_loss:delta=D,angle=A``
    a piece leaves the rotor: an unbalance ``D`` [kg m] at ``A`` [deg] from the keyphasor mark
    is added to the rig's (vector sum with ``unbalance.delta`` at ``unbalance.phase``).
``rub:clearance=C``
    the damper's radial clearance drops to ``C`` [m] (e.g. a distorted housing): the journal
    meets the housing, and the rub contact acts, at a smaller orbit.
``oil_loss:duration=T``
    the damper's oil drains: its viscosity mu falls linearly from the rig's value to 0 over
    ``T`` [s] of simulated time (T = 0: at once), leaving the supports without the film.
``probe:channel=NAME,mode=stuck|out_of_range[,voltage=V]``
    a probe channel fails: *stuck* holds the reading it had when the fault came; *out_of_range*
    reads as if the probe output were ``V`` [V] (default 0 V, an open circuit), far outside the
    probe's linear range.
``plane_mass:plane=P,mass_radius=MR,angle=A``
    a mass is fitted to the rotor (a balancing trial or correction): the mass at axial plane
    ``P`` (a station name such as ``disk``, or z [m]) becomes ``MR`` [kg m] at ``A`` [deg]
    (rotor-fixed, with rotation from the keyphasor mark), replacing the one there
    (``unbalance.masses``); ``mass_radius=0`` removes it.
``wear:delta=D,clearance=C,viscosity=MU`` (each key optional, one at least)
    slow degradation reaches a new step (a fleet's wear laws send one every few seconds): the
    values the wear laws give now, the disk's unbalance ``D`` [kg m], the damper's clearance
    ``C`` [m] and the oil's viscosity ``MU`` [Pa s]. Unbalance and clearance change by what the
    wear added since its last step (along the present unbalance angle), so a blade loss or a
    rub before it stays; the viscosity is set, except while an oil loss drains the damper.
``keyphasor_loss[:duration=T]``
    the once-per-turn reference stops for ``T`` [s] (default: for good): no shaft angle or speed
    is published, so the order tracking cannot work; the analysis pauses the curve and says so.

``@time=S`` fires the fault ``S`` [s] of simulated time after the run-up's ramp begins,
``@speed=W`` when the rig first reaches ``W`` [rad/s] during the ramp (either direction); with
neither, it fires at once (a fault injected on a running rig).
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field

from .parameters import STATIONS, ParameterError, RigParameters

KINDS = ("blade_loss", "rub", "oil_loss", "probe", "keyphasor_loss", "plane_mass", "wear")
_KEYS = {"blade_loss": {"delta": ("kg m", 0.0, 10.0), "angle": ("deg", -360.0, 360.0)},
         "rub": {"clearance": ("m", 0.0, 0.1)},
         "oil_loss": {"duration": ("s", 0.0, 1e6)},
         "probe": {"channel": None, "mode": ("stuck", "out_of_range"), "voltage": ("V", -50.0, 50.0)},
         "keyphasor_loss": {"duration": ("s", 0.0, 1e6)},
         "plane_mass": {"plane": "plane", "mass_radius": ("kg m", 0.0, 10.0), "angle": ("deg", -360.0, 360.0)},
         "wear": {"delta": ("kg m", 0.0, 10.0), "clearance": ("m", 0.0, 0.1), "viscosity": ("Pa s", 0.0, 100.0)}}
_REQUIRED = {"blade_loss": ("delta", "angle"), "rub": ("clearance",), "oil_loss": ("duration",),
             "probe": ("channel", "mode"), "keyphasor_loss": (), "plane_mass": ("plane", "mass_radius", "angle"), "wear": ()}
_TRIGGERS = {"time": ("s", 0.0, 1e6), "speed": ("rad/s", 0.0, 1e5)}


@dataclass(frozen=True)
class Fault:
    """One fault: ``kind``, its ``values`` (numbers in the units above, text for channel/mode),
    its trigger (``trigger`` "time", "speed" or "" = at once, at ``trigger_value`` s or rad/s) and
    the ``spec`` it was written as."""

    kind: str
    values: dict = field(default_factory=dict)
    trigger: str = ""
    trigger_value: float = 0.0
    spec: str = ""

    def describe(self) -> str:
        v = self.values
        text = {
            "blade_loss": lambda: f"blade loss: unbalance {v['delta']:g} kg m added at {v['angle']:g} deg",
            "rub": lambda: f"rub: damper clearance reduced to {v['clearance']:g} m",
            "oil_loss": lambda: f"damper oil loss: viscosity to 0 over {v['duration']:g} s",
            "probe": lambda: f"probe fault: {v['channel']} {v['mode'].replace('_', ' ')}"
                             + (f" ({v.get('voltage', 0.0):g} V)" if v["mode"] == "out_of_range" else ""),
            "keyphasor_loss": lambda: "keyphasor lost" + (f" for {v['duration']:g} s" if "duration" in v else ""),
            "wear": lambda: "wear: " + ", ".join(f"{k} {v[k]:g} {_KEYS['wear'][k][0]}" for k in v),
            "plane_mass": lambda: (f"plane mass at {v['plane']}: " + (f"{v['mass_radius']:g} kg m at {v['angle']:g} deg"
                                                                      if v["mass_radius"] > 0 else "removed")),
        }[self.kind]()
        return text


def _number(spec: str, key: str, text: str, unit: str, lo: float, hi: float) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ParameterError(f"fault {spec!r}: {key} = {text!r} {unit}; allowed: a number in [{lo:g}, {hi:g}] {unit}")
    return value


def _plane(spec: str, text: str) -> str | float:
    if text in STATIONS:
        return text
    try:
        return _number(spec, "plane", text, "m", -100.0, 100.0)
    except ParameterError:
        raise ParameterError(f"fault {spec!r}: plane = {text!r}; allowed: a station ({', '.join(STATIONS)}) "
                             f"or an axial position z in [-100, 100] m") from None


def parse_fault(spec: str, channel_names=()) -> Fault:
    """``spec`` (module docstring) as a :class:`Fault`; ParameterError naming what is wrong.
    ``channel_names``: the rig's probe channels, which a probe fault must name one of."""
    text = spec.strip()
    body, _, trigger_text = text.partition("@")
    kind, _, args = body.partition(":")
    kind = kind.strip()
    if kind not in KINDS:
        raise ParameterError(f"fault {spec!r}: kind {kind!r} unknown; allowed: {', '.join(KINDS)}")
    values: dict = {}
    for item in filter(None, (a.strip() for a in args.split(","))):
        key, sep, value = item.partition("=")
        allowed = _KEYS[kind]
        if not sep or key not in allowed:
            raise ParameterError(f"fault {spec!r}: {item!r} is not KEY=VALUE with a key of {kind}: "
                                 f"{', '.join(allowed) or 'none'}")
        rule = allowed[key]
        if rule == "plane":
            values[key] = _plane(spec, value)
        elif rule is None:
            if channel_names and value not in channel_names:
                raise ParameterError(f"fault {spec!r}: channel {value!r} is not a probe channel; allowed: "
                                     f"{', '.join(channel_names)}")
            values[key] = value
        elif isinstance(rule[1], str):
            if value not in rule:
                raise ParameterError(f"fault {spec!r}: {key} = {value!r}; allowed: {', '.join(rule)}")
            values[key] = value
        else:
            values[key] = _number(spec, key, value, *rule)
    missing = [k for k in _REQUIRED[kind] if k not in values]
    if missing:
        raise ParameterError(f"fault {spec!r}: {kind} needs {', '.join(f'{k}=...' for k in missing)}")
    if kind in ("rub", "wear") and values.get("clearance", 1.0) <= 0.0:
        raise ParameterError(f"fault {spec!r}: clearance must be > 0 m")
    if kind == "wear" and not values:
        raise ParameterError(f"fault {spec!r}: wear needs one of delta=..., clearance=..., viscosity=...")
    trigger, trigger_value = "", 0.0
    if trigger_text:
        key, sep, value = trigger_text.partition("=")
        if not sep or key.strip() not in _TRIGGERS:
            raise ParameterError(f"fault {spec!r}: trigger {trigger_text!r}; allowed: @time=S (s after the "
                                 f"ramp begins) or @speed=W (rad/s)")
        trigger = key.strip()
        trigger_value = _number(spec, trigger, value.strip(), *_TRIGGERS[trigger])
    return Fault(kind, values, trigger, trigger_value, text)


def faulted_parameters(params: RigParameters, fault: Fault, original: RigParameters,
                       elapsed: float = 0.0) -> RigParameters | None:
    """The rig after a physical fault ``elapsed`` s after it fired (None: the fault is not a rig
    change). ``original``: the rig before any fault (oil loss falls from its viscosity)."""
    v = fault.values
    if fault.kind == "blade_loss":
        u = params.unbalance
        total = u.delta * cmath.exp(1j * u.phase) + v["delta"] * cmath.exp(1j * math.radians(v["angle"]))
        return params.replace(**{"unbalance.delta": abs(total), "unbalance.phase": cmath.phase(total)})
    if fault.kind == "rub":
        return params.replace(**{"damper.clearance": v["clearance"]})
    if fault.kind == "plane_mass":
        z = params.station_z(v["plane"])
        kept = [m for m in params.to_dict()["unbalance"]["masses"] if params.station_z(m["plane"]) != z]
        new = [dict(plane=v["plane"], mass_radius=v["mass_radius"], angle_deg=v["angle"])] if v["mass_radius"] > 0 else []
        return params.replace(**{"unbalance.masses": kept + new})
    if fault.kind == "oil_loss":
        T = v["duration"]
        left = 0.0 if T <= 0 else max(0.0, 1.0 - elapsed / T)
        return params.replace(**{"damper.viscosity": original.damper.viscosity * left})
    return None


OIL_STEP = 0.1
TIME_TOLERANCE = 1e-9
"""s: a time trigger or a duration counts as met this close to it (block start times are float
sums of block lengths: a block ending exactly at a trigger must fire it)."""
"""s: the viscosity of an oil-loss fault is updated in steps of this much simulated time."""


@dataclass
class FaultEventRecord:
    """A fault that began (``active``) or ended at simulated time ``t`` [s], speed ``speed`` [rad/s]."""

    fault: Fault
    t: float
    speed: float
    active: bool


class FaultSchedule:
    """The faults of a run: when each fires, the rig it leaves, its effect on the probe signals.

    Thread-safe enough for one writer of new faults (a service) and one stepping thread: new
    faults are appended to a list the stepping thread takes at its next :meth:`step`.
    """

    def __init__(self, params: RigParameters, channel_names=()):
        self.original = params
        self.params = params
        self.channel_names = tuple(channel_names)
        self._pending: list[Fault] = []
        self._new: list[Fault] = []
        self._active: list[tuple[Fault, float]] = []   # (fault, time it fired)
        self._ramp_start: float | None = None
        self._last_speed: float | None = None
        self._oil_updated = -math.inf
        self._stuck: dict[int, float] = {}             # channel index -> held reading [m]
        self._worn = {"delta": params.unbalance.delta, "clearance": params.damper.clearance}  # wear's last values
        self.keyphasor_lost = False

    def add(self, fault: Fault | str) -> Fault:
        """Schedule ``fault`` (a :class:`Fault` or its spec); returns the parsed fault."""
        if isinstance(fault, str):
            fault = parse_fault(fault, self.channel_names)
        self._new.append(fault)
        return fault

    def ramp_started(self, t: float) -> None:
        """The run-up's ramp began at ``t`` [s]: @time triggers count from here, @speed ones arm."""
        if self._ramp_start is None:
            self._ramp_start = float(t)

    def _fires(self, fault: Fault, t: float, speed: float) -> bool:
        if fault.trigger == "":
            return True
        if self._ramp_start is None:
            return False
        if fault.trigger == "time":
            return t - self._ramp_start >= fault.trigger_value - TIME_TOLERANCE
        last = speed if self._last_speed is None else self._last_speed
        return (last - fault.trigger_value) * (speed - fault.trigger_value) <= 0.0

    def next_change(self, t: float, speed: float, target_speed: float, acceleration: float) -> float | None:
        """The earliest simulated time [s] after ``t`` at which :meth:`step` may begin or end a
        fault or change the oil film, with the speed [rad/s] ramping at ``acceleration``
        [rad/s^2] towards ``target_speed`` [rad/s]; None if nothing is due. A producer of long
        blocks ends its block there, so faults fire on the same block_duration grid at any pace."""
        times = []
        if self._ramp_start is not None:
            for fault in self._pending + self._new:
                if fault.trigger == "time":
                    times.append(self._ramp_start + fault.trigger_value)
                elif fault.trigger == "speed" and acceleration > 0.0:
                    ahead, room = fault.trigger_value - speed, target_speed - speed
                    if ahead * room > 0.0 and abs(ahead) <= abs(room):
                        times.append(t + abs(ahead) / acceleration)
        for fault, fired in self._active:
            if fault.kind == "keyphasor_loss" and "duration" in fault.values:
                times.append(fired + fault.values["duration"])
            elif fault.kind == "oil_loss":
                times.append(self._oil_updated + OIL_STEP)
        later = [x for x in times if x > t + TIME_TOLERANCE]
        return min(later) if later else None

    def step(self, t: float, speed: float) -> tuple[list[FaultEventRecord], RigParameters | None]:
        """At simulated time ``t`` [s] and speed ``speed`` [rad/s] (before the next block): the
        faults that begin or end now, and the rig to go on with if it changed (else None)."""
        while self._new:
            self._pending.append(self._new.pop(0))
        events, changed = [], False
        for fault in [f for f in self._pending if self._fires(f, t, speed)]:
            self._pending.remove(fault)
            if fault.kind != "wear":      # a wear step is done once applied: nothing lasts (nor piles up)
                self._active.append((fault, t))
            events.append(FaultEventRecord(fault, t, speed, True))
            if fault.kind in ("blade_loss", "rub", "plane_mass"):
                self.params = faulted_parameters(self.params, fault, self.original)
                changed = True
            elif fault.kind == "wear":
                self.params, changed = self._worn_parameters(fault), True
            elif fault.kind == "keyphasor_loss":
                self.keyphasor_lost = True
        for fault, fired in list(self._active):
            if fault.kind == "oil_loss" and self.params.damper.viscosity > 0.0 and t - self._oil_updated >= OIL_STEP - 1e-9:
                self.params = faulted_parameters(self.params, fault, self.original, t - fired)
                self._oil_updated, changed = t, True
            if (fault.kind == "keyphasor_loss" and "duration" in fault.values
                    and t - fired >= fault.values["duration"] - TIME_TOLERANCE):
                self._active.remove((fault, fired))
                self.keyphasor_lost = any(f.kind == "keyphasor_loss" for f, _ in self._active)
                events.append(FaultEventRecord(fault, t, speed, False))
        self._last_speed = speed
        return events, (self.params if changed else None)

    def _worn_parameters(self, fault: Fault) -> RigParameters:
        """The rig after a wear step (module docstring): increments on unbalance and clearance."""
        v, p, changes = fault.values, self.params, {}
        if "delta" in v:
            changes["unbalance.delta"] = max(0.0, p.unbalance.delta + v["delta"] - self._worn["delta"])
        if "clearance" in v:
            changes["damper.clearance"] = max(1e-9, p.damper.clearance + v["clearance"] - self._worn["clearance"])
        if "viscosity" in v and not any(f.kind == "oil_loss" for f, _ in self._active):
            changes["damper.viscosity"] = v["viscosity"]
        self._worn.update({k: v[k] for k in ("delta", "clearance") if k in v})
        return p.replace(**changes)

    def probe_readings(self, x, gap_voltages, sensitivities):
        """The probe readings (C, n) [m] as the failed probes give them (a copy if any failed).

        stuck: the reading of the channel's first sample after the fault, held; out_of_range:
        the displacement at which the output gap_voltage - sensitivity x reaches ``voltage``."""
        probe_faults = [f for f, _ in self._active if f.kind == "probe"]
        if not probe_faults:
            return x
        x = x.copy()
        for fault in probe_faults:
            c = self.channel_names.index(fault.values["channel"])
            if fault.values["mode"] == "stuck":
                held = self._stuck.setdefault(c, float(x[c, 0]))
            else:
                held = (gap_voltages[c] - fault.values.get("voltage", 0.0)) / sensitivities[c]
            x[c, :] = held
        return x
