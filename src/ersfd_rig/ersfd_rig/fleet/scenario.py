"""A fleet as per-rig timelines: each rig's parameters at t = 0, its speed set-point against
simulated time, and the events that change it (profile segments, wear updates, faults), in time
order, the same for every host that runs a part of the fleet.

Random draws are seeded per rig from (fleet seed, rig index), so a rig's spread and its random
faults do not depend on how many rigs the fleet has or which part of it a host runs.

Parts (`fleet --part K/N`): rig i (0-based, in FLEET.yaml's order) belongs to part
(i mod N) + 1: a stable split in which part sizes differ by at most one rig.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ersfd_rig.physics.faults import Fault, parse_fault
from ersfd_rig.physics.parameters import ParameterError, RigParameters, load_parameters

from .profiles import CoastDown, Profile, DRAG_FRICTION, DRAG_VISCOUS
from .schema import DEFAULT_PROFILE, FleetSpec, RigSpec
from .wear import Wear, parse_wear, wear_fault

SPREAD_CUT = 3.0
"""A relative spread's z ~ N(0, 1) is cut at +-3 (a rig built outside 3 sigma is not built)."""


@dataclass(frozen=True)
class TimelineEvent:
    """At simulated ``time`` [s]: ``event`` (ground_truth.EVENTS) with its ``values`` (SI);
    ``fault``: what a live rig is sent through inject_fault (a fault event's fault, a wear
    event's ``wear`` step), else None."""

    time: float
    event: str
    values: dict
    fault: Fault | None = None


@dataclass(frozen=True)
class RigTimeline:
    """One rig of the fleet: ``index`` in the fleet, ``name``, ``params`` at t = 0, its
    ``profile`` (speed set-point), ``wear`` and ``events`` over the fleet's ``duration`` [s]."""

    index: int
    name: str
    params: RigParameters
    profile: Profile
    wear: Wear
    events: tuple
    duration: float

    def speed(self, t: float) -> float:
        """omega_set [rad/s] at ``t`` [s]."""
        return self.profile.speed(t)


def _spread_value(key: str, rule, base, rng: np.random.Generator):
    if not isinstance(rule, dict) or len(rule) != 1 or next(iter(rule)) not in ("relative", "uniform"):
        raise ParameterError(f"fleet spreads.{key} = {rule!r}; allowed: {{relative: S}} or {{uniform: [LO, HI]}}")
    kind, arg = next(iter(rule.items()))
    if kind == "relative":
        if not (isinstance(arg, (int, float)) and math.isfinite(arg) and 0.0 <= arg <= 0.3):
            raise ParameterError(f"fleet spreads.{key}.relative = {arg!r}; allowed: a fraction in [0, 0.3]")
        draw = lambda x: float(x) * (1.0 + arg * float(np.clip(rng.standard_normal(), -SPREAD_CUT, SPREAD_CUT)))
    else:
        ok = isinstance(arg, list) and len(arg) == 2 and all(isinstance(v, (int, float)) for v in arg) and arg[0] <= arg[1]
        if not ok:
            raise ParameterError(f"fleet spreads.{key}.uniform = {arg!r}; allowed: [LO, HI] with LO <= HI, "
                                 f"in the key's unit")
        draw = lambda x: float(rng.uniform(arg[0], arg[1]))
    return [draw(x) for x in base] if isinstance(base, (list, tuple)) else draw(base)


def _lookup(data: dict, key: str):
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ParameterError(f"fleet spreads key {key!r} is not a rig parameter (e.g. damper.clearance)")
        node = node[part]
    return node


def rig_parameters(spec: FleetSpec, base: RigParameters, index: int, rig: RigSpec) -> RigParameters:
    """The rig's parameters: ``base``, spread by the fleet's seeded spreads, then its overrides."""
    rng = np.random.default_rng([spec.seed, index, 0])
    data = base.to_dict()
    changes = {key: _spread_value(key, rule, _lookup(data, key), rng) for key, rule in sorted(spec.spreads.items())}
    try:
        return load_parameters(data, {**changes, **rig.overrides})
    except ParameterError as exc:
        raise ParameterError(f"rig {rig.name}: {exc}") from None


def _random_faults(spec: FleetSpec, index: int, duration: float, channels) -> list[tuple[float, str]]:
    rf = spec.random_faults
    if not rf:
        return []
    unknown = sorted(set(rf) - {"mean_interval", "kinds", "window"})
    if unknown:
        raise ParameterError(f"fleet random_faults.{unknown[0]}: unknown; allowed: mean_interval, kinds, window")
    mean = rf.get("mean_interval")
    if not (isinstance(mean, (int, float)) and math.isfinite(mean) and mean > 0):
        raise ParameterError(f"fleet random_faults.mean_interval = {mean!r} s; allowed: a number > 0 s")
    kinds = rf.get("kinds")
    if not isinstance(kinds, list) or not kinds:
        raise ParameterError(f"fleet random_faults.kinds = {kinds!r}; allowed: a non-empty list of fault specs")
    for k in kinds:
        parse_fault(k, channels)
    lo, hi = rf.get("window", [0.0, duration])
    rng = np.random.default_rng([spec.seed, index, 1])
    out, t = [], float(lo)
    while True:
        t += float(rng.exponential(mean))
        if t > min(hi, duration):
            return out
        out.append((t, kinds[int(rng.integers(len(kinds)))]))


def _profile_events(profile: Profile, duration: float) -> list[TimelineEvent]:
    return [TimelineEvent(s.t0, s.kind, {"from": s.w0, "to": s.w1, "duration": s.duration})
            for s in profile.segments if s.t0 <= duration]


def rig_timeline(spec: FleetSpec, base: RigParameters, index: int, duration: float | None = None) -> RigTimeline:
    """Rig ``index`` of ``spec`` as a :class:`RigTimeline` over ``duration`` [s] (default: the fleet's)."""
    rig = spec.rigs[index]
    duration = spec.duration if duration is None else duration
    wear = parse_wear(rig.wear if rig.wear is not None else spec.wear)
    params = rig_parameters(spec, base, index, rig)
    if wear.active:
        params = params.replace(**wear.values(params, 0.0))
    coast = CoastDown(params.rotor.inertia_polar, float(spec.coast_down.get("friction", DRAG_FRICTION)),
                      float(spec.coast_down.get("viscous", DRAG_VISCOUS)))
    name = rig.profile or spec.profile
    profile = Profile(spec.profiles[name] if name else DEFAULT_PROFILE, coast, f"profile {name or '(default)'}")
    channels = params.probe_channels()[0]
    events = [TimelineEvent(0.0, "start", {"parameters": params.to_dict()})]
    events += _profile_events(profile, duration)
    events += [TimelineEvent(t, "wear", values, wear_fault(values)) for t, values in wear.updates(params, duration)]
    for t, text in sorted(list(rig.faults) + _random_faults(spec, index, duration, channels)):
        if t <= duration:
            try:
                fault = parse_fault(text, channels)
            except ParameterError as exc:
                raise ParameterError(f"rig {rig.name}: {exc}") from None
            events.append(TimelineEvent(t, "fault", {"kind": fault.kind, "spec": fault.spec, **fault.values}, fault))
    order = {"start": 0, "fault": 2}
    events.sort(key=lambda e: (e.time, order.get(e.event, 1)))
    return RigTimeline(index, rig.name, params, profile, wear, tuple(events), duration)


def fleet_timelines(spec: FleetSpec, duration: float | None = None, part: tuple[int, int] = (1, 1)) -> list[RigTimeline]:
    """The timelines of part ``part`` = (K, N) of the fleet's rigs (:func:`part_indices`)."""
    base = load_parameters(spec.base)
    return [rig_timeline(spec, base, i, duration) for i in part_indices(len(spec.rigs), *part)]


def parse_part(text: str) -> tuple[int, int]:
    """``K/N`` (1 <= K <= N) as (K, N); ParameterError naming the value otherwise."""
    k, sep, n = str(text).partition("/")
    try:
        k, n = int(k), int(n)
    except ValueError:
        sep = ""
    if not sep or not 1 <= k <= n:
        raise ParameterError(f"--part = {text!r}; allowed: K/N with integers 1 <= K <= N (part K of N hosts)")
    return k, n


def part_indices(count: int, k: int, n: int) -> list[int]:
    """Indices of the rigs of part ``k`` of ``n`` among ``count``: i with i mod n = k - 1."""
    if not 1 <= k <= n:
        raise ParameterError(f"part = {k}/{n}; allowed: 1 <= K <= N")
    return [i for i in range(count) if i % n == k - 1]
