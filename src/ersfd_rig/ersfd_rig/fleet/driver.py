"""Driving one rig along its timeline, ROS-free: given the rig's simulated time, the speed
commands and fault injections due, and the ground-truth lines they make.

The ROS side calls :meth:`RigDriver.step` with the simulated time the rig reports (its RigState)
and sends what comes back: a :class:`SpeedCommand` as a SpeedSetpoint (omega ramps at
``acceleration`` towards ``speed``; acceleration 0 holds) and a :class:`Injection` through the
simulator's inject_fault service. Each segment of the profile becomes one command at its start,
except coasts and trips: the drag law's exponential-plus-linear decay is sent as a straight
line per ``coast_step`` [s] of simulated time (the chord of omega(t) over the step), so the
rig's speed departs from the law by at most dt^2 max|omega''| / 8 = dt^2 (omega_0 + a/b) /
(8 tau^2) (6 mrad/s for Table 1 from 170 rad/s with dt = 1 s steps).

The ground truth of the profile and wear events is written when the driver sends them, at the
rig's simulated time then (at most one step of the caller after the planned time); a fault's
line is written by the caller when the simulator publishes its FaultEvent (the time the fault
acted), so the log holds what happened, not what was planned.
"""
from __future__ import annotations

from dataclasses import dataclass

from .scenario import RigTimeline

COAST_STEP = 1.0
"""s of simulated time per straight piece of a coast-down's set-point."""
RAMP_ACCELERATION_MAX = 1e3
"""rad/s^2: the acceleration a ramp of zero duration is sent with (a step of speed)."""


@dataclass(frozen=True)
class SpeedCommand:
    """omega ramps at ``acceleration`` [rad/s^2] towards ``speed`` [rad/s] (0: hold); ``kind``
    the profile segment it belongs to."""

    speed: float
    acceleration: float
    kind: str


@dataclass(frozen=True)
class Injection:
    """A fault spec for the simulator's inject_fault (a fault or a wear step) planned at ``time`` [s]."""

    spec: str
    event: str
    time: float


@dataclass(frozen=True)
class Step:
    """What is due at one call: ``commands`` (speed, then injections) and the ground-truth
    ``events`` (time [s], event, values) to write for them."""

    commands: tuple
    events: tuple


class RigDriver:
    """One rig's timeline played against the rig's own simulated time (module docstring)."""

    def __init__(self, timeline: RigTimeline, coast_step: float = COAST_STEP):
        if not coast_step > 0.0:
            raise ValueError(f"coast_step = {coast_step!r} s; allowed: > 0 s")
        self.timeline = timeline
        self.coast_step = float(coast_step)
        self._pending = list(timeline.events)   # in time order
        self._segment = None
        self._coast_until = None

    @property
    def done(self) -> bool:
        """True once every event of the timeline is sent and the run's duration is reached."""
        return not self._pending and self._coast_until is None

    def step(self, t: float) -> Step:
        """The commands and events due at simulated time ``t`` [s]."""
        commands, events = [], []
        while self._pending and self._pending[0].time <= t:
            e = self._pending.pop(0)
            if e.event in ("ramp", "change", "hold", "coast", "trip"):
                self._segment = self.timeline.profile.segment_at(e.time)
                self._coast_until = None
                commands.append(self._segment_command(self._segment, t))
                events.append((t, e.event, dict(e.values)))
            elif e.fault is not None:
                commands.append(Injection(e.fault.spec, e.event, e.time))
                if e.event == "wear":
                    events.append((t, e.event, dict(e.values)))
            else:
                events.append((t, e.event, dict(e.values)))
        seg = self._segment
        if seg is not None and seg.kind in ("coast", "trip") and self._coast_until is not None and t >= self._coast_until:
            commands.append(self._coast_command(seg, t))
        speeds = [c for c in commands if isinstance(c, SpeedCommand)]
        ordered = speeds[-1:] + [c for c in commands if isinstance(c, Injection)]
        return Step(tuple(ordered), tuple(events))

    def _segment_command(self, seg, t: float) -> SpeedCommand:
        if seg.kind in ("coast", "trip"):
            return self._coast_command(seg, t)
        if seg.kind == "hold":
            return SpeedCommand(seg.w1, 0.0, seg.kind)
        rate = abs(seg.w1 - seg.w0) / seg.duration if seg.duration > 0 else RAMP_ACCELERATION_MAX
        return SpeedCommand(seg.w1, min(rate, RAMP_ACCELERATION_MAX), seg.kind)

    def _coast_command(self, seg, t: float) -> SpeedCommand:
        """The chord of the coast's omega(t) from ``t`` over one step (ending at the segment's end)."""
        end = seg.t0 + seg.duration
        t1 = min(t + self.coast_step, end)
        w_now, w_next = self.timeline.profile.speed(t), self.timeline.profile.speed(t1)
        self._coast_until = t1 if t1 < end else None
        rate = (w_now - w_next) / (t1 - t) if t1 > t else 0.0
        return SpeedCommand(w_next, max(rate, 0.0), seg.kind)
