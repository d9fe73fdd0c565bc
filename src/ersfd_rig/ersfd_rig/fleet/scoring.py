"""Scoring a monitoring system's alarms against the ground-truth log.

For each rig, every ``fault`` event opens a detection window of ``window`` [s] of simulated time.
The first alarm of that rig inside the window detects the fault: its detection delay is
alarm time - fault time [s]. A fault without an alarm in its window is missed. An alarm that falls
in no fault window of its rig is a false alarm. Alarms are (time [s, simulated], rig) pairs, from
whatever the monitoring system raised (its /diagnostics transitions to WARN or ERROR, say).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .ground_truth import GroundTruthEvent


@dataclass(frozen=True)
class Detection:
    """One fault: ``rig``, ``time`` [s], ``kind``, and its ``delay`` [s] (None: missed)."""

    rig: str
    time: float
    kind: str
    delay: float | None


@dataclass(frozen=True)
class Score:
    """``detections`` (one per fault, in time order) and ``false_alarms`` ((time, rig) pairs)."""

    detections: tuple
    false_alarms: tuple

    def to_dict(self) -> dict:
        delays = [d.delay for d in self.detections if d.delay is not None]
        return {"faults": len(self.detections), "detected": len(delays),
                "missed": len(self.detections) - len(delays), "false_alarms": len(self.false_alarms),
                "mean_delay_s": sum(delays) / len(delays) if delays else None,
                "max_delay_s": max(delays) if delays else None,
                "detections": [d.__dict__ for d in self.detections]}


def score(events: list[GroundTruthEvent], alarms: list[tuple[float, str]], window: float) -> Score:
    """The alarms' score against the log's fault events (module docstring)."""
    if not (math.isfinite(window) and window > 0):
        raise ValueError(f"window = {window!r} s; allowed: a number > 0 s")
    faults = sorted((e for e in events if e.event == "fault"), key=lambda e: e.time)
    alarms = sorted((float(t), rig) for t, rig in alarms)
    used, detections = set(), []
    for f in faults:
        hit = next((i for i, (t, rig) in enumerate(alarms)
                    if rig == f.rig and f.time <= t <= f.time + window), None)
        detections.append(Detection(f.rig, f.time, str(f.values.get("kind", "")),
                                    None if hit is None else alarms[hit][0] - f.time))
    for i, (t, rig) in enumerate(alarms):
        if any(f.rig == rig and f.time <= t <= f.time + window for f in faults):
            used.add(i)
    return Score(tuple(detections), tuple(a for i, a in enumerate(alarms) if i not in used))
