"""The ground-truth event log: what happened to which rig when, for scoring a monitoring system's
alarms (detection delay = alarm time - event time; an alarm with no event before it is false).

JSON lines, one event per line, flushed as written (a run that dies keeps every line before)::

    {"time": 120.0, "wall_time": 1766253000.123, "rig": "rig00", "event": "fault",
     "values": {"kind": "rub", "spec": "rub:clearance=0.0002", "clearance": 0.0002}}

``time`` [s] is simulated time since the fleet started; ``wall_time`` [s] Unix time when it was
written; ``rig`` the rig's name (its ROS namespace); ``event`` one of :data:`EVENTS`; ``values``
the event's numbers in SI units (keys per event in the `fleet` section of README.md).
"""
from __future__ import annotations

import json
import math
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path

EVENTS = ("start", "ramp", "change", "hold", "coast", "trip", "wear", "fault", "diagnostics", "stop")
"""start: the rig's parameters at t = 0; ramp/change/hold/coast/trip: a profile segment begins;
wear: a wear update (the parameters it sets); fault: a fault fired; diagnostics: a rig's
/diagnostics level changed (as published); stop: the rig's run ended (its counts)."""
KEYS = ("time", "wall_time", "rig", "event", "values")


class GroundTruthError(ValueError):
    """A ground-truth log line is not an event of this schema."""


@dataclass(frozen=True)
class GroundTruthEvent:
    """One line: ``time`` [s simulated], ``wall_time`` [s Unix], ``rig``, ``event``, ``values``."""

    time: float
    rig: str
    event: str
    values: dict = field(default_factory=dict)
    wall_time: float = 0.0


def _check(event: GroundTruthEvent, where: str) -> GroundTruthEvent:
    if event.event not in EVENTS:
        raise GroundTruthError(f"{where}: event = {event.event!r}; allowed: {', '.join(EVENTS)}")
    if not (isinstance(event.time, (int, float)) and math.isfinite(event.time) and event.time >= 0.0):
        raise GroundTruthError(f"{where}: time = {event.time!r} s; allowed: a number >= 0 s (simulated)")
    if not isinstance(event.rig, str) or not event.rig:
        raise GroundTruthError(f"{where}: rig = {event.rig!r}; allowed: a rig name")
    if not isinstance(event.values, dict):
        raise GroundTruthError(f"{where}: values = {event.values!r}; allowed: a mapping")
    return event


class GroundTruthLog:
    """Appends events to ``path`` (created with its folder), one flushed line each.

    ``clock``: wall time [s] of a line (passed in so tests need no real time)."""

    def __init__(self, path: str | Path, clock=_time.time):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("a", encoding="utf-8")
        self._clock = clock

    def write(self, time: float, rig: str, event: str, values: dict | None = None) -> GroundTruthEvent:
        """Writes one event; returns it as written."""
        record = _check(GroundTruthEvent(float(time), rig, event, dict(values or {}), self._clock()), "ground truth")
        line = json.dumps({k: asdict(record)[k] for k in KEYS}, allow_nan=False)
        self._file.write(line + "\n")
        self._file.flush()
        return record

    def close(self) -> None:
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_events(path: str | Path) -> list[GroundTruthEvent]:
    """The events of a log in file order; GroundTruthError naming the line that is not one."""
    events = []
    for number, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path}:{number}"
        try:
            data = json.loads(line)
        except json.JSONDecodeError as exc:
            raise GroundTruthError(f"{where}: not JSON ({exc.msg})") from None
        if not isinstance(data, dict) or set(KEYS) - set(data):
            raise GroundTruthError(f"{where}: keys {sorted(data) if isinstance(data, dict) else data!r}; "
                                   f"needed: {', '.join(KEYS)}")
        events.append(_check(GroundTruthEvent(data["time"], data["rig"], data["event"], data["values"],
                                              data["wall_time"]), where))
    return events
