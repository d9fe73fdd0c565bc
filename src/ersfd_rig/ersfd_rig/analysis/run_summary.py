"""The figures of one run-up: what ``ersfd-rig run-up``, ``analyze`` and ``report`` all report.

:func:`summarize` turns a measured :class:`~ersfd_rig.analysis.run_up.RunUpResult` into a
:class:`RunSummary`. The two commands normalise their inputs to a RunUpResult first: ``analyze``
runs the offline analysis of a recording, ``run-up`` rebuilds the live analysis node's result
from the curve in its message (:func:`~ersfd_rig.analysis.run_up.curve_result`). The figures therefore come from one
rule, built once per run; :func:`summary_record` is their one schema (``analyze --json``,
``summary.json``, the report and every command's text); ``run-up``'s result.json keeps the field
names it always had (:mod:`~ersfd_rig.analysis.run_up_result`).

Figures (speeds rad/s unless named rpm, amplitudes m 0-peak unless named pk-pk):
- Omega_1 = omega / w1: the paper's dimensionless speed, w1 the first forward synchronous
  critical speed without oil film (eq. 24). Without a rig model (a measured machine the rig
  does not model) there is no w1: w1 and every Omega_1 are None, the rest stands.
- 1X pk-pk amplitude in um = 2e6 x the 0-peak amplitude (m) of the order-tracked 1X vector.
- Critical speeds with their API 684 amplification factor and separation margin, as
  :func:`~ersfd_rig.analysis.curve_features.find_critical_speeds` found them on the curve.
- Peak per channel: :class:`~ersfd_rig.analysis.run_up.ChannelPeak` (the highest critical
  speed peak, else the largest point), against the theory's peak of that channel:
  error = 100 (measured - theory) / theory, %, for its speed and its amplitude.
- Block counts: published = received + lost (lost: the gaps in the block sequence).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ersfd_rig.physics.units import UM_PER_M

from ._validate import positive
from .curve_features import CriticalSpeed, rad_s_to_rpm
from .run_up import ChannelPeak, RunUpResult

PP_UM_PER_M = 2.0 * UM_PER_M   # um pk-pk per m 0-peak
DIRECTIONS = ("run_up", "run_down")   # the ramp directions: speed rising, speed falling
BOTH = "both"        # direction of the whole curve (the analysis node's), as opposed to DIRECTIONS


def margin_range(speed_range) -> tuple[float, float] | None:
    """The operating range (N_min, N_max), rad/s, of the separation margins; None when the rig
    sets none (``operation.speed_range`` with N_min = 0)."""
    lo, hi = (float(v) for v in speed_range)
    return (lo, hi) if lo > 0 else None


def _error_percent(measured: float, theory: float) -> float | None:
    """100 (measured - theory) / theory, %; None when the theory value is not > 0."""
    return 100.0 * (measured - theory) / theory if theory > 0 else None


@dataclass(frozen=True)
class TheoryPeak:
    """Largest steady-state theory response of one channel: ``speed`` rad/s, ``amplitude`` m 0-peak."""

    speed: float
    amplitude: float


@dataclass(frozen=True)
class CriticalSummary:
    """One critical speed of the curve of ``direction`` (``BOTH``, ``"run_up"`` or ``"run_down"``)."""

    direction: str
    critical: CriticalSpeed   # speed rad/s, peak m 0-peak, half-power speeds, AF, separation margin
    omega_1: float | None     # Omega_1 = speed / w1 (None: no w1)
    peak_pp_um: float         # um pk-pk


@dataclass(frozen=True)
class PeakSummary:
    """The largest 1X response of one channel, measured and (if known) in theory."""

    peak: ChannelPeak
    speed_rpm: float
    omega_1: float | None                   # speed / w1 (None: no w1)
    amplitude_pp_um: float                  # um pk-pk
    theory: TheoryPeak | None
    theory_omega_1: float | None            # theory.speed / w1
    theory_pp_um: float | None              # um pk-pk
    speed_error_percent: float | None       # 100 (measured - theory) / theory speed
    amplitude_error_percent: float | None   # 100 (measured - theory) / theory amplitude (None: theory 0)


@dataclass(frozen=True)
class RunSummary:
    """The figures of a run-up (see the module docstring)."""

    w1: float | None                            # rad/s (None: no rig model)
    w1_rpm: float | None
    operating_range: tuple[float, float] | None  # rad/s, of the separation margins
    speed_range: tuple[float, float] | None     # rad/s, lowest and highest measured curve point
    directions: tuple[str, ...]                 # ramp directions with a curve of their own, sorted
    critical_speeds: tuple[CriticalSummary, ...]  # the whole curve's (BOTH) first, then each direction's
    peaks: tuple[PeakSummary, ...]              # one per channel, in the result's order
    revolutions: int
    blocks_received: int
    blocks_lost: int
    samples_received: int                       # per channel

    def critical_speeds_of(self, direction: str = BOTH) -> tuple[CriticalSummary, ...]:
        return tuple(c for c in self.critical_speeds if c.direction == direction)

    @property
    def blocks_published(self) -> int:
        return self.blocks_received + self.blocks_lost

    @property
    def samples_per_block(self) -> int:
        return self.samples_received // self.blocks_received if self.blocks_received else 0

    @property
    def samples_lost(self) -> int:
        """Per channel, counting a lost block as the mean received one."""
        return self.blocks_lost * self.samples_per_block


def _ratio(speed: float, w1: float | None) -> float | None:
    """Omega_1 = speed / w1, None without w1."""
    return None if w1 is None else speed / w1


def _critical(direction: str, c: CriticalSpeed, w1: float | None) -> CriticalSummary:
    return CriticalSummary(direction=direction, critical=c, omega_1=_ratio(c.speed, w1),
                           peak_pp_um=PP_UM_PER_M * c.peak_amplitude)


def _peak(p: ChannelPeak, theory: TheoryPeak | None, w1: float | None) -> PeakSummary:
    return PeakSummary(
        peak=p, speed_rpm=float(rad_s_to_rpm(p.speed)), omega_1=_ratio(p.speed, w1),
        amplitude_pp_um=PP_UM_PER_M * p.amplitude, theory=theory,
        theory_omega_1=None if theory is None else _ratio(theory.speed, w1),
        theory_pp_um=None if theory is None else PP_UM_PER_M * theory.amplitude,
        speed_error_percent=None if theory is None else _error_percent(p.speed, theory.speed),
        amplitude_error_percent=None if theory is None else _error_percent(p.amplitude, theory.amplitude))


def summarize(result: RunUpResult, w1: float | None, theory: Mapping[str, TheoryPeak] | None = None,
              directions: Mapping[str, RunUpResult] | None = None) -> RunSummary:
    """The figures of a run-up.

    Args:
        result: the measured curve of the whole run (the analysis node's result).
        w1: first forward synchronous critical speed without film, rad/s (> 0, eq. 24); None
            without a rig model (no Omega_1 then).
        theory: channel name -> its theory peak (channels not in it get no comparison).
        directions: ramp direction -> the result of that direction's revolutions alone.
    """
    w1 = None if w1 is None else positive("w1", w1, "rad/s")
    theory = theory or {}
    directions = dict(sorted((directions or {}).items()))
    if BOTH in directions:
        raise ValueError(f"directions: {BOTH!r} names the whole curve; got directions {list(directions)}")
    criticals = [_critical(d, c, w1) for d, res in [(BOTH, result), *directions.items()] for c in res.critical_speeds]
    speeds = np.asarray(result.speeds, dtype=float)
    return RunSummary(
        w1=w1, w1_rpm=None if w1 is None else float(rad_s_to_rpm(w1)), operating_range=result.operating_range,
        speed_range=(float(speeds.min()), float(speeds.max())) if speeds.size else None,
        directions=tuple(directions), critical_speeds=tuple(criticals),
        peaks=tuple(_peak(p, theory.get(p.name), w1) for p in result.peaks),
        revolutions=result.revolutions, blocks_received=result.blocks_received,
        blocks_lost=result.blocks_lost, samples_received=result.samples_received)


def summary_record(s: RunSummary, *, source: str | None, complete_file: bool, parameters_from: str,
                   damper_type: str, theory: dict | None, contacts: dict | None, rrd: str | None = None,
                   live_curve: dict | None = None, faults: list | None = None,
                   keyphasor_lost_blocks: int = 0, corrupt_chunks: list | None = None,
                   ramp_direction: str | None = None, rig_model: str | None = None) -> dict:
    """The run's figures in the one schema that ``analyze --json`` (``summary``), the report
    (``summary.json``, report.md/.html) and every command's text print, for ``s`` and the facts
    of where the run came from: ``source`` (recording path, None: the live analysis node),
    ``theory`` (``TheoryCurves.to_dict()``), ``contacts`` (``ContactSummary.to_dict()``; None: not
    followed), the views' ``rrd`` path, ``live_curve`` (``LiveCheck.to_dict()``), the injected
    ``faults`` (``FaultEventSample.to_dict()`` each) and the ``keyphasor_lost_blocks``, and the
    recording's ``corrupt_chunks`` (``CorruptChunk.to_dict()`` each: skipped, their messages lost),
    and the ``ramp_direction`` (run_up | run_down) of a curve that is not split by direction (the
    live node's): those keys only in a run that has them, so a run without keeps the schema.
    ``rig_model``: what is missing when the run has no rig model (key ``rig_model_missing``,
    with ``no_separation_margins`` when no operating range was given either; absent with a model)."""
    criticals = []
    for row in s.critical_speeds:
        c, sep = row.critical, row.critical.separation
        criticals.append({
            "direction": row.direction, "channel": c.channel, "speed_rad_s": c.speed,
            "speed_rpm": c.speed_rpm, "omega_1": row.omega_1, "peak_amplitude_pp_um": row.peak_pp_um,
            "amplification_factor": c.amplification_factor, "af_basis": c.af_basis,
            "separation_margin_percent": None if sep is None else sep.margin_percent,
            "separation_position": None if sep is None else sep.position,
            "required_margin_percent": None if sep is None else sep.required_percent,
            "margin_passes": None if sep is None else sep.passes})
    peaks = [{"channel": p.peak.name, "speed_rad_s": p.peak.speed, "speed_rpm": p.speed_rpm,
              "omega_1": p.omega_1, "amplitude_pp_um": p.amplitude_pp_um,
              "amplification_factor": p.peak.amplification_factor,
              "theory_speed_rad_s": None if p.theory is None else p.theory.speed,
              "theory_omega_1": p.theory_omega_1, "theory_amplitude_pp_um": p.theory_pp_um,
              "amplitude_error_percent": p.amplitude_error_percent} for p in s.peaks]
    record = {
        "source": source, "complete_file": complete_file,
        "parameters_from": parameters_from, "damper_type": damper_type,
        "w1_rad_s": s.w1, "w1_rpm": s.w1_rpm,
        "operating_range_rad_s": None if s.operating_range is None else list(s.operating_range),
        "speed_range_rad_s": None if s.speed_range is None else list(s.speed_range),
        "directions": list(s.directions),
        "critical_speeds": criticals, "peaks": peaks,
        "theory": theory, "contacts": contacts,
        "revolutions": s.revolutions, "blocks_received": s.blocks_received,
        "blocks_lost": s.blocks_lost, "rrd": rrd, "live_curve": live_curve,
    }
    if faults or keyphasor_lost_blocks:
        record.update(faults=list(faults or []), keyphasor_lost_blocks=int(keyphasor_lost_blocks))
    if ramp_direction is not None:
        record.update(ramp_direction=ramp_direction)
    if corrupt_chunks:
        record.update(corrupt_chunks=list(corrupt_chunks),
                      messages_lost_in_corrupt_chunks=sum(c["messages_lost"] or 0 for c in corrupt_chunks))
    if rig_model is not None:
        record["rig_model_missing"] = rig_model
        if s.operating_range is None:
            record["no_separation_margins"] = "no operating range given with the recording"
    return record
