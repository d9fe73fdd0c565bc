"""Operating profiles: a rig's speed set-point omega_set(t) [rad/s] against simulated time t [s].

A profile is a list of segments run one after the other from t = 0 at rest:

``ramp: {to: W, duration: T}``  and  ``change: {to: W, duration: T}``
    the set-point moves linearly from where it is to ``W`` [rad/s] in ``T`` [s] (a start-up ramp
    is a ramp from rest; a speed change is the same motion between two running speeds).
``hold: {duration: T}``
    the set-point stays for ``T`` [s].
``coast: {}``  and  ``trip: {}``
    the drive lets go: the rotor coasts down under its own drag until it stops. A *coast* is an
    ordered shut-down, a *trip* an unplanned one (the ground-truth log tells them apart); the
    speed follows the same law. ``duration`` may cut either short; the default runs to rest.

Coast-down law: with the drive off, only the drag torque T_d = a + b omega acts (a [N m]: the
bearings' and seals' friction, speed-independent; b [N m s/rad]: windage and the viscous
drag of the oil, proportional to speed), so J_p domega/dt = -(a + b omega) gives

    omega(t) = (omega_0 + a/b) exp(-t / tau) - a/b,   tau = J_p / b,

an exponential decay (windage) plus a linear one (friction), which stops at
t_stop = tau ln(1 + b omega_0 / a). J_p [kg m^2] is the rotor's polar inertia. The defaults
(a = 2 N m, b = 0.5 N m s/rad) give tau = 60 s for Table 1's J_p = 30 kg m^2 and about 3.8 min
from 170 rad/s to rest, the order of a large machine's run-down.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ersfd_rig.physics.parameters import ParameterError

KINDS = ("ramp", "change", "hold", "coast", "trip")
SPEED_RANGE = (0.0, 1e4)          # rad/s
DURATION_RANGE = (0.0, 1e7)       # s
DRAG_FRICTION = 2.0
"""a [N m]: default speed-independent drag torque of a coasting rotor (bearings, seals)."""
DRAG_VISCOUS = 0.5
"""b [N m s/rad]: default drag torque per rad/s of a coasting rotor (windage, oil drag)."""


@dataclass(frozen=True)
class CoastDown:
    """The drag law T_d = a + b omega [N m] of a rotor of polar inertia ``inertia`` J_p [kg m^2]."""

    inertia: float
    friction: float = DRAG_FRICTION
    viscous: float = DRAG_VISCOUS

    @property
    def tau(self) -> float:
        """tau = J_p / b [s]."""
        return self.inertia / self.viscous

    def speed(self, omega_0: float, t: float) -> float:
        """omega [rad/s] ``t`` [s] after the drive let go at ``omega_0`` [rad/s] (0 once stopped)."""
        ratio = self.friction / self.viscous
        return max(0.0, (omega_0 + ratio) * math.exp(-t / self.tau) - ratio)

    def stop_time(self, omega_0: float) -> float:
        """t_stop = tau ln(1 + b omega_0 / a) [s]."""
        return self.tau * math.log1p(self.viscous * omega_0 / self.friction)


@dataclass(frozen=True)
class Segment:
    """One segment: ``kind``, its start ``t0`` [s] and length ``duration`` [s], the set-point at
    its start ``w0`` and its end ``w1`` [rad/s]."""

    kind: str
    t0: float
    duration: float
    w0: float
    w1: float


def _number(where: str, key: str, value, unit: str, lo: float, hi: float) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and lo <= value <= hi
    if not ok:
        raise ParameterError(f"{where}: {key} = {value!r} {unit}; allowed: a number in [{lo:g}, {hi:g}] {unit}")
    return float(value)


class Profile:
    """A rig's speed set-point against simulated time, from the segments of the module docstring.

    ``spec``: a list of one-key mappings (``[{"ramp": {"to": 170, "duration": 30}}, ...]``);
    ``coast``: the drag law coasts and trips follow; ``where``: how errors name the profile.
    """

    def __init__(self, spec, coast: CoastDown, where: str = "profile"):
        if not isinstance(spec, list) or not spec:
            raise ParameterError(f"{where} = {spec!r}; allowed: a non-empty list of segments ({', '.join(KINDS)})")
        self.coast = coast
        self.segments: list[Segment] = []
        t, w = 0.0, 0.0
        for i, item in enumerate(spec):
            seg = self._segment(item, f"{where}[{i}]", t, w)
            self.segments.append(seg)
            t, w = seg.t0 + seg.duration, seg.w1

    def _segment(self, item, where: str, t: float, w: float) -> Segment:
        if not isinstance(item, dict) or len(item) != 1 or next(iter(item)) not in KINDS:
            raise ParameterError(f"{where} = {item!r}; allowed: one of {', '.join(f'{{{k}: ...}}' for k in KINDS)}")
        kind, args = next(iter(item.items()))
        args = args or {}
        allowed = {"ramp": {"to", "duration"}, "change": {"to", "duration"}, "hold": {"duration"},
                   "coast": {"duration"}, "trip": {"duration"}}[kind]
        unknown = sorted(set(args) - allowed)
        if unknown:
            raise ParameterError(f"{where}.{kind}: key {unknown[0]!r} unknown; allowed: {', '.join(sorted(allowed))}")
        if kind in ("ramp", "change"):
            to = _number(where, f"{kind}.to", args.get("to"), "rad/s", *SPEED_RANGE)
            return Segment(kind, t, _number(where, f"{kind}.duration", args.get("duration"), "s", *DURATION_RANGE), w, to)
        if kind == "hold":
            return Segment(kind, t, _number(where, "hold.duration", args.get("duration"), "s", *DURATION_RANGE), w, w)
        stop = self.coast.stop_time(w)
        length = stop if "duration" not in args else min(stop, _number(where, f"{kind}.duration", args["duration"],
                                                                       "s", *DURATION_RANGE))
        return Segment(kind, t, length, w, self.coast.speed(w, length))

    @property
    def end(self) -> float:
        """s: when the last segment ends (the set-point holds its last value after)."""
        last = self.segments[-1]
        return last.t0 + last.duration

    def segment_at(self, t: float) -> Segment:
        """The segment running at ``t`` [s] (the last one after the profile's end)."""
        for seg in self.segments:
            if t < seg.t0 + seg.duration:
                return seg
        return self.segments[-1]

    def speed(self, t: float) -> float:
        """omega_set [rad/s] at simulated time ``t`` [s]."""
        seg = self.segment_at(max(0.0, t))
        dt = min(max(0.0, t - seg.t0), seg.duration)
        if seg.kind in ("coast", "trip"):
            return self.coast.speed(seg.w0, dt)
        if seg.duration <= 0.0:
            return seg.w1
        return seg.w0 + (seg.w1 - seg.w0) * dt / seg.duration
