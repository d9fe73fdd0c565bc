"""Offline analysis of a recorded run: MCAP -> RunUpSession (RunUpAnalyzer) -> summary, .rrd.

The engine of ``ersfd-rig analyze`` and ``ersfd-rig report``. No ROS graph is needed: the
recording is read with :class:`~ersfd_rig.recording.BagReader` and its messages are decoded
(installed rclpy types, else the schema stored in the file). Probe blocks go, in log-time order,
through the same :class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` the analysis node uses
(inside :class:`~ersfd_rig.analysis.session.RunUpSession`), so the curve and critical speeds equal
the live ones. Topics are found by type: ``ersfd_msgs/msg/ProbeBlock`` (required),
``ersfd_msgs/msg/BearingForces`` and ``ersfd_msgs/msg/SpeedSetpoint`` (optional; the set-points'
RAMP phase marks where the run's curve starts, as in the node). ``until`` stops at a simulated
time, so a curve the node published mid-run can be reproduced. When the recording holds the
analysis node's own ``AmplitudeFrequencyCurve``, the last one is compared with the offline curve
at the same simulated time (:class:`LiveCheck`): equal unless the live node lost blocks.

Rig parameters (theory curve, w1, operating range): a recording made by the rig may carry
them as YAML in the bag's ``custom_data`` under :data:`PARAMETERS_KEY`; otherwise the caller's
(``--config``/``--set``, default the paper's Table 1 rig) are used, and the summary says which.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ersfd_rig.analysis.run_summary import TheoryPeak, margin_range, summarize
from ersfd_rig.progress import Progress
from ersfd_rig.recording import BagReader, RecordingError
from ersfd_rig.analysis.samples import ForceSample, ProbeBlockData, SetpointSample, stamp_seconds
from ersfd_rig.analysis.session import RunUpSession

PROBE_TYPE = "ersfd_msgs/msg/ProbeBlock"
FORCES_TYPE = "ersfd_msgs/msg/BearingForces"
SETPOINT_TYPE = "ersfd_msgs/msg/SpeedSetpoint"
CURVE_TYPE = "ersfd_msgs/msg/AmplitudeFrequencyCurve"
PARAMETERS_KEY = "ersfd_rig.parameters"
DEFAULT_THEORY_POINTS = 121
THEORY_MIN_FRACTION = 0.05  # the theory grid starts at >= 5 % of the top speed (omega > 0 needed)


def default_rrd(recording: Path) -> Path:
    """``run.mcap`` -> ``run.rrd`` beside it; a bag directory ``bag/`` -> ``bag/bag.rrd``."""
    recording = Path(recording)
    if recording.is_dir():
        return recording / f"{recording.name}.rrd"
    return recording.with_suffix(".rrd")


def _topic_of_type(reader: BagReader, type_name: str, required: bool) -> str | None:
    found = sorted(t.name for t in reader.topics.values() if t.type == type_name)
    if not found:
        if required:
            have = ", ".join(f"{t.name} ({t.type})" for t in reader.topics.values()) or "none"
            raise RecordingError(f"{reader.path}: no {type_name} topic to analyze; topics: {have}")
        return None
    if len(found) > 1:
        raise RecordingError(f"{reader.path}: several {type_name} topics ({', '.join(found)}); "
                             f"the analysis needs exactly one")
    return found[0]


def recorded_parameters(reader: BagReader):
    """The rig parameters stored in the recording (``custom_data[PARAMETERS_KEY]``), else None."""
    import yaml

    from ersfd_rig.physics.parameters import load_parameters

    for file in reader.files:
        text = (file.rosbag2_metadata.custom_data.get(PARAMETERS_KEY) if file.rosbag2_metadata else None)
        if text:
            return load_parameters(yaml.safe_load(text))
    return None


@dataclass(frozen=True)
class LiveCheck:
    """The offline curve against the last curve the live analysis node published in the recording."""

    stamp: float                  # s, simulated time of the newest sample of the live curve
    points: int                   # speed points of the live curve
    max_difference_m: float       # largest |offline - live| 1X amplitude (m) over channels and speeds
    equal: bool                   # same speed grid and amplitudes equal to 1e-9 relative

    def to_dict(self) -> dict:
        return dict(stamp_s=self.stamp, points=self.points, max_difference_m=self.max_difference_m,
                    equal=self.equal)


def _last_live_curve(reader: BagReader):
    """The last non-empty AmplitudeFrequencyCurve the analysis node published, else None."""
    topic = _topic_of_type(reader, CURVE_TYPE, required=False)
    last = None
    if topic is not None:
        for _, msg in reader.decoded([topic]):
            if len(msg.speeds) and len(msg.channels):
                last = msg
    return last


def compare_with_live(result, live) -> LiveCheck:
    """How the offline ``result`` (RunUpResult) at the live curve's time compares with ``live``."""
    speeds = np.asarray(live.speeds, dtype=float)
    same_grid = result.speeds.shape == speeds.shape and np.allclose(result.speeds, speeds, rtol=0, atol=1e-12)
    worst = np.inf
    if same_grid:
        mine = {c.name: c.amplitude_1x for c in result.channels}
        diffs = [np.max(np.abs(mine[c.channel_name] - np.asarray(c.amplitude_1x, dtype=float)), initial=0.0)
                 for c in live.channels if c.channel_name in mine]
        worst = float(max(diffs)) if len(diffs) == len(live.channels) else np.inf
    top = max((float(np.max(np.asarray(c.amplitude_1x, dtype=float), initial=0.0)) for c in live.channels),
              default=0.0)
    return LiveCheck(stamp=stamp_seconds(live.header), points=int(speeds.size), max_difference_m=worst,
                     equal=bool(np.isfinite(worst) and worst <= 1e-9 * max(top, 1e-300)))


def measured_range_theory(params, measured_speeds, channel_names, axial_positions, orientations,
                          points: int = DEFAULT_THEORY_POINTS):
    """Harmonic-balance theory curves (``analysis.theory.TheoryCurves``) of the probes on ``points``
    speeds spanning the measured curve's ``measured_speeds`` (rad/s), from at least
    THEORY_MIN_FRACTION of the top speed; None when the curve has fewer than 2 points or no speed > 0.

    Probes at ``axial_positions`` (m) measuring along ``orientations`` (rad), as in ProbeBlock.
    """
    from ersfd_rig.analysis.theory import theory_curves

    speeds = np.asarray(measured_speeds, dtype=float)
    if speeds.size < 2 or speeds.max() <= 0:
        return None
    lo, hi = max(float(speeds.min()), THEORY_MIN_FRACTION * float(speeds.max())), float(speeds.max())
    return theory_curves(params, np.linspace(lo, hi, int(points)), channel_names, axial_positions, orientations)


def theory_peaks(theory) -> dict[str, TheoryPeak]:
    """channel -> the peak of its slow run-up theory curve (``ChannelTheory.peak``); {} without theory."""
    if theory is None:
        return {}
    return {c.name: TheoryPeak(*c.peak(theory.speeds, "run_up")) for c in theory.channels}


@dataclass
class OfflineAnalysis:
    """What ``analyze`` found in one recording (``to_dict`` is ``analyze --json``)."""

    source: Path
    session: RunUpSession
    params: object
    parameters_from: str          # "recording" or "command line"
    w1: float                     # rad/s, first forward synchronous critical (no film, eq. 24)
    theory: object | None         # TheoryCurves
    rrd: Path | None
    complete_file: bool
    views: object | None = None   # RunUpViews still open (serve=True: the server lives until views.close())
    live_check: LiveCheck | None = None

    @property
    def result(self):
        return self.session.result()

    def summary(self) -> dict:
        """The run's figures (:func:`~ersfd_rig.analysis.run_summary.summarize`): the numbers both the
        text output and the report print."""
        s = summarize(self.result, self.w1, theory_peaks(self.theory), self.session.direction_results())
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
        return {
            "source": str(self.source), "complete_file": self.complete_file,
            "parameters_from": self.parameters_from, "damper_type": self.params.damper.type,
            "w1_rad_s": s.w1, "w1_rpm": s.w1_rpm,
            "operating_range_rad_s": None if s.operating_range is None else list(s.operating_range),
            "speed_range_rad_s": None if s.speed_range is None else list(s.speed_range),
            "directions": list(s.directions),
            "critical_speeds": criticals, "peaks": peaks,
            "theory": None if self.theory is None else self.theory.to_dict(),
            "contacts": self.session.contacts().to_dict(),
            "revolutions": s.revolutions, "blocks_received": s.blocks_received,
            "blocks_lost": s.blocks_lost, "rrd": None if self.rrd is None else str(self.rrd),
            "live_curve": None if self.live_check is None else self.live_check.to_dict(),
        }

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "curve": self.result.to_dict()}

    def format_text(self) -> str:
        from ersfd_rig.views.report import summary_text

        return summary_text(self.summary())


def analyze_recording(path, params=None, *, rrd: Path | None | bool = True, theory: bool = True,
                      theory_points: int = DEFAULT_THEORY_POINTS, quiet: bool = False,
                      spawn: bool = False, serve: bool = False, port: int = 9876,
                      until: float | None = None) -> OfflineAnalysis:
    """Analyze the recording at ``path`` (``.mcap`` file or bag directory).

    Args:
        params: RigParameters used when the recording carries none (None: the Table 1 rig).
        rrd: output ``.rrd`` (True: beside the recording, False/None: no file).
        theory: compute the harmonic-balance theory curve over the recorded speed range.
        theory_points: speeds of the theory curve (>= 2).
        quiet: no progress bar. spawn / serve / port: live viewing (see ``RunUpViews.open``); with
            ``serve`` the server stays up in ``result.views`` until the caller closes it.
        until: simulated time (s): probe blocks ending after it and set-points stamped after it are
            not analysed (None: all).
    """
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.parameters import load_parameters
    from ersfd_rig.physics.rotor import RotorModel
    from ersfd_rig.views.rerun_views import RunUpViews

    if int(theory_points) != theory_points or theory_points < 2:
        raise ValueError(f"theory_points: must be an integer >= 2, got {theory_points!r}")
    source = Path(path)
    reader = BagReader(source)
    probe_topic = _topic_of_type(reader, PROBE_TYPE, required=True)
    force_topic = _topic_of_type(reader, FORCES_TYPE, required=False)
    setpoint_topic = _topic_of_type(reader, SETPOINT_TYPE, required=False)
    stored = recorded_parameters(reader)
    parameters_from = "recording" if stored is not None else "command line"
    params = stored if stored is not None else (params if params is not None else load_parameters())
    rotor = RotorModel.from_parameters(params)
    w1 = float(linear.first_critical_speed(rotor))
    topics = [t for t in (probe_topic, force_topic, setpoint_topic) if t]
    total = sum(reader.topics[t].message_count for t in topics)
    if reader.topics[probe_topic].message_count == 0:
        raise RecordingError(f"{source}: topic {probe_topic} has no messages")

    live = _last_live_curve(reader)   # before the views open: an error here must not leave a half .rrd
    out = default_rrd(source) if rrd is True else (Path(rrd) if rrd else None)
    views = None
    if out is not None or spawn or serve:
        views = RunUpViews.open(out, spawn=spawn, serve=serve, port=port)
    live_check = None
    session = None
    pending: list[SetpointSample] = []   # set-points logged before the first probe block
    theory_result = None
    try:
        with Progress("analyze", total, quiet=quiet) as bar:
            for raw, msg in reader.decoded(topics):
                bar.update()
                if raw.topic == probe_topic:
                    block = ProbeBlockData.from_message(msg)
                    if until is not None and block.t0 + (block.n - 1) / block.sample_rate > until + 1e-9:
                        continue
                    if session is None:
                        session = RunUpSession(block.channel_names, views=views,
                                               operating_range=margin_range(params.operation.speed_range))
                        for setpoint in pending:
                            session.feed_setpoint(setpoint)
                    session.feed_block(block)
                    if live is not None and live_check is None and \
                            block.t0 + (block.n - 1) / block.sample_rate >= stamp_seconds(live.header) - 1e-6:
                        live_check = compare_with_live(session.result(), live)
                elif raw.topic == setpoint_topic:
                    setpoint = SetpointSample.from_message(msg)
                    if until is not None and setpoint.t > until + 1e-9:
                        continue   # the node had not seen it yet: a later RAMP would restart the curve
                    if session is None:
                        pending.append(setpoint)
                    else:
                        session.feed_setpoint(setpoint)
                elif session is not None:
                    for sample in ForceSample.from_message(msg):
                        session.feed_forces(sample)
        if session is None:
            raise RecordingError(f"{source}: topic {probe_topic} has no readable messages")
        if theory:
            first = session.first_block
            theory_result = measured_range_theory(params, session.result().speeds, first.channel_names,
                                                  first.axial_positions, first.orientations, theory_points)
            if views is not None and theory_result is not None:
                views.log_theory(theory_result, session.channel_names)
        session.finish()
    except BaseException:
        if views is not None:
            views.close()
        raise
    if views is not None and not serve:
        views.close()
    return OfflineAnalysis(source=source, session=session, params=params, parameters_from=parameters_from,
                           w1=w1, theory=theory_result, rrd=out, complete_file=reader.complete,
                           views=views if serve else None, live_check=live_check)
