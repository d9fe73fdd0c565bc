"""The result of one ``ersfd-rig run-up``: rebuilt from the analysis node's messages, and result.json's schema.

The live analysis node sends its final curve (an AmplitudeFrequencyCurve message, with the
harmonic-balance theory it solved over the goal's speed range as TheoryCurve messages and the
block counts behind the curve). :func:`live_summary` rebuilds the node's
:class:`~ersfd_rig.analysis.run_up.RunUpResult` from them (:func:`live_result`) and its theory
without solving again (:func:`node_theory`), and summarizes both by
:func:`~ersfd_rig.analysis.run_summary.summarize`: the same rule ``ersfd-rig analyze`` applies to
a recording. :func:`run_up_summary_record` is that summary in the one schema every command
prints, with the run's injected faults (as ``analyze`` lists them from a recording).

:class:`RunUpReport` is the schema of ``result.json`` and of ``run-up --json``: its field names
(:func:`result_json_fields`' critical speeds, peaks, theory rows and block counts; the goal, the pace,
the outputs) are a contract with the scripts that read them.

The message arguments are duck-typed (``curve.speeds``, ``curve.channels[i].amplitude_1x``, ...),
so this module imports no ROS: the ROS side hands it what it received.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ersfd_rig.analysis.offline import theory_peaks
from ersfd_rig.analysis.run_summary import RunSummary, margin_range, summarize, summary_record
from ersfd_rig.analysis.run_up import ChannelCurve, RunUpResult, curve_result
from ersfd_rig.analysis.samples import FaultEventSample, stamp_seconds
from ersfd_rig.analysis.theory import StationRoots, TheoryCurves, theory_from_stations

PACE_TOLERANCE = 0.05   # achieved within 5 % of the asked factor: nothing held the run back
COUNT_KEYS = ("revolutions", "blocks_received", "blocks_lost", "samples_received")   # the curve message's


def live_result(curve, params, min_prominence: float | None = None) -> RunUpResult:
    """The live analysis node's RunUpResult, rebuilt from its AmplitudeFrequencyCurve message, with
    ``min_prominence`` the node's (None: default). The counts are the curve's own: the node's
    ``/diagnostics`` status comes on another topic and may be older or newer than the curve."""
    speeds = np.asarray(curve.speeds, dtype=float)
    channels = [ChannelCurve(c.channel_name, *(np.asarray(v, dtype=float) for v in
                                               (c.amplitude_1x, c.phase_1x, c.amplitude_2x, c.phase_2x)))
                for c in curve.channels]
    if not channels:   # no curve came (the ramp never started): the rig's channels, empty
        empty = np.zeros(0)
        channels = [ChannelCurve(name, empty, empty, empty, empty) for name in params.probe_channels()[0]]
    count = {k: int(getattr(curve, k)) for k in COUNT_KEYS}
    options = {} if min_prominence is None else {"min_prominence": min_prominence}
    return curve_result(speeds, channels, margin_range(params.operation.speed_range), **count,
                        t_end=stamp_seconds(curve.header) if speeds.size else None, **options)


def node_theory(curve, params, warn: Callable[[str], None] | None = None) -> TheoryCurves | None:
    """The analysis node's theory rebuilt from the TheoryCurve messages of its ``curve`` without
    solving again; None when it sent none, or malformed ones (then ``warn`` is told why)."""
    if not curve.theory:
        return None
    try:
        return theory_from_stations(params, [StationRoots.from_message(t) for t in curve.theory])
    except ValueError as exc:
        if warn is not None:
            warn(f"the analysis node's theory curve is unusable, no theory: {exc}")
        return None


def live_summary(curve, params, w1: float, min_prominence: float | None = None,
                warn: Callable[[str], None] | None = None) -> tuple[RunUpResult, TheoryCurves | None, RunSummary]:
    """(RunUpResult, TheoryCurves or None, RunSummary) of a run: the live analysis node's result
    (:func:`live_result`) against the node's own theory over the run's speed range
    (:func:`node_theory`), summarized by :func:`~ersfd_rig.analysis.run_summary.summarize`;
    ``w1`` [rad/s] the rig's first critical speed."""
    live = live_result(curve, params, min_prominence)
    theory = node_theory(curve, params, warn)
    return live, theory, summarize(live, w1, theory_peaks(theory))


def differs_from_node(curve, result: RunUpResult) -> bool:
    """True unless ``result``'s critical speeds are the ones the node put in ``curve``."""
    node = [(c.channel_name, c.speed) for c in curve.critical_speeds]
    mine = [(c.channel, c.speed) for c in result.critical_speeds]
    return len(node) != len(mine) or any(a != b or not math.isclose(x, y, rel_tol=1e-12)
                                         for (a, x), (b, y) in zip(node, mine))


def ramp_direction(start_speed: float, end_speed: float) -> str:
    """``run_up`` or ``run_down``: the direction of a ramp from ``start_speed`` to ``end_speed`` [rad/s]."""
    return "run_down" if end_speed < start_speed else "run_up"


def run_up_summary_record(summary: RunSummary, params, theory: TheoryCurves | None,
                          faults: Sequence[FaultEventSample] = (), keyphasor_lost_blocks: int = 0,
                          direction: str | None = None) -> dict:
    """The run's :func:`~ersfd_rig.analysis.run_summary.summary_record` (what ``analyze`` and the
    report print): the live node's curve, the rig from the command line, the injected ``faults``
    as the simulator announced them (times s, speeds rad/s), the probe blocks the keyphasor loss
    paused and the ramp's ``direction`` (the node's curve is not split by direction)."""
    return summary_record(summary, source=None, complete_file=True, parameters_from="command line",
                          damper_type=params.damper.type, theory=None if theory is None else theory.to_dict(),
                          contacts=None, faults=[f.to_dict() for f in faults],
                          keyphasor_lost_blocks=keyphasor_lost_blocks, ramp_direction=direction)


def result_json_fields(s: RunSummary, params, theory: TheoryCurves | None) -> dict:
    """result.json's critical speeds, per-channel peaks, measured vs theory (x probe of each station)
    and block counts: the figures ``s`` (the live result against ``theory``) under result.json's names."""
    crit = [dict(channel=c.channel, speed=c.speed, speed_rpm=c.speed_rpm, omega_1=row.omega_1,
                 peak_amplitude=c.peak_amplitude, peak_um_pp=row.peak_pp_um, amplification_factor=c.amplification_factor,
                 half_power_speeds=[c.n1, c.n2], separation=None if c.separation is None else c.separation.to_dict())
            for row in s.critical_speeds_of() for c in [row.critical]]
    peaks = [dict(channel=p.peak.name, peak_amplitude=p.peak.amplitude, peak_um_pp=p.amplitude_pp_um,
                  speed=p.peak.speed, amplification_factor=p.peak.amplification_factor) for p in s.peaks]
    return dict(critical_speeds=crit, peaks=peaks, theory=_theory_rows(s, params, theory), blocks=_blocks(s))


def _theory_rows(s: RunSummary, params, theory: TheoryCurves | None) -> list[dict]:
    """Measured vs theory on the x probe of each station that has a theory peak."""
    by_channel = {p.peak.name: p for p in s.peaks}
    rows = []
    for station in (probe.name for probe in params.probes):
        p = by_channel.get(f"{station}_x")
        if p is None or p.theory is None or p.amplitude_error_percent is None:
            continue
        rows.append(dict(station=station, channel=p.peak.name, method=theory.method,
                         theory_speed=p.theory.speed, theory_amplitude=p.theory.amplitude,
                         theory_um_pp=p.theory_pp_um, measured_speed=p.peak.speed,
                         measured_amplitude=p.peak.amplitude, measured_um_pp=p.amplitude_pp_um,
                         speed_error_percent=p.speed_error_percent,
                         amplitude_error_percent=p.amplitude_error_percent))
    return rows


def _blocks(s: RunSummary) -> dict:
    return dict(blocks_published=s.blocks_published, blocks_received=s.blocks_received, blocks_lost=s.blocks_lost,
                samples_published=s.samples_received + s.samples_lost, samples_received=s.samples_received,
                samples_lost=s.samples_lost)


def curve_dict(curve) -> dict:
    """The node's final AmplitudeFrequencyCurve message as result.json's ``curve`` (speeds rad/s,
    amplitudes m 0-peak, phases rad)."""
    return dict(source=curve.source, speeds=np.asarray(curve.speeds).tolist(),
                channels=[dict(channel=c.channel_name, amplitude_1x=np.asarray(c.amplitude_1x).tolist(),
                               phase_1x=np.asarray(c.phase_1x).tolist(), amplitude_2x=np.asarray(c.amplitude_2x).tolist(),
                               phase_2x=np.asarray(c.phase_2x).tolist()) for c in curve.channels],
                theory=[dict(station=t.station_name, method=t.method, speeds=np.asarray(t.speeds).tolist(),
                             amplitudes=np.asarray(t.amplitudes).tolist(), stable=list(t.stable)) for t in curve.theory])


def pace_record(target: float, achieved: float, simulator: dict) -> dict:
    """What the run asked and got (real-time factors, simulated s per wall s; ``target`` 0: as fast
    as possible), and whom the simulator waited for (its ``/diagnostics`` status: str values)."""
    waited = {key.split(".", 1)[1]: float(value) for key, value in simulator.items() if key.startswith("waited_s.")}
    if target > 0 and achieved >= (1.0 - PACE_TOLERANCE) * target:
        held = ""                               # the asked factor was the limit
    else:
        held = simulator.get("held_back_by", "") or "simulator"   # no consumer waited for: its own CPU
    return dict(target=float(target), achieved=float(achieved), held_back_by=held, waited_s=waited)


@dataclass
class RunUpReport:
    """The outcome of a run-up, as printed and written to result.json (speeds rad/s, times s)."""

    success: bool
    message: str
    damper: str
    w1: float
    goal: dict
    critical_speeds: list
    peaks: list
    theory: list
    blocks: dict
    real_time_factor: float          # achieved over the ramp: simulated s / wall s
    wall_time: float
    pace: dict                       # target, achieved, held_back_by, waited_s per required consumer
    output_dir: str
    recording_paths: list
    views_path: str | None
    report_path: str | None
    exit_codes: dict
    failed_node: str | None = None   # the node that died during the run (the result is then partial)
    curve: dict = field(repr=False, default_factory=dict)
    summary: dict = field(repr=False, default_factory=dict)   # run_up_summary_record: what the text prints

    @property
    def exit_code(self) -> int:
        """The command's exit code: 1 when a node died (the partial result is still printed)."""
        return 0 if self.failed_node is None else 1

    def to_dict(self, with_curve: bool = False) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k not in ("curve", "summary")}
        if with_curve:
            out["curve"] = self.curve
        return out
