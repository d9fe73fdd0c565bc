"""Offline analysis of a recorded run: MCAP -> RunUpSession (RunUpAnalyzer) -> summary, .rrd.

The engine of ``ersfd-rig analyze`` and ``ersfd-rig report``. No ROS graph is needed: the
recording is read with :class:`~ersfd_rig.recording.BagReader` and its messages are decoded
(installed rclpy types, else the schema stored in the file). Probe blocks go, in log-time order,
through the same :class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` the analysis node uses
(inside :class:`~ersfd_rig.analysis.session.RunUpSession`), so the curve and critical speeds equal
the live ones. Topics are found by type: ``ersfd_msgs/msg/ProbeBlock`` (required),
``ersfd_msgs/msg/BearingForces`` and ``ersfd_msgs/msg/SpeedSetpoint`` (optional; the set-points'
RAMP phase marks where the run's curve starts, as in the node). ``until`` stops at a simulated
time, so a curve the node published mid-run can be reproduced. Corrupt chunks (CRC) are skipped by the reader,
named in the summary with the messages they held; their probe blocks count as lost (sequence
gaps). When the recording holds the
analysis node's own ``AmplitudeFrequencyCurve``, the newest one its probe blocks reach (the last
block's newest sample, or ``until``) is compared with the offline curve at the same simulated
time (:class:`LiveCheck`): equal unless the live node lost blocks. Curves stamped after that are
counted, not compared: a recording stopped while the rig ran on holds curves of blocks it never
got (the recorder lags the analysis node by up to the back-pressure window).

Views are the caller's: ``views`` is a callable that opens them (a
:class:`~ersfd_rig.views.rerun_views.RunUpViews`), called once the recording is known readable, so
a bad file leaves no half-written ``.rrd``; the pipeline tells them what it computes and never
imports them (``commands/analyze.py`` wires the two together).

Rig parameters (theory curve, w1, operating range): a recording made by the rig may carry
them as YAML in the bag's ``custom_data`` under :data:`PARAMETERS_KEY`; otherwise the caller's
(``--config``/``--set``) are used, and the summary says which. With neither, the Table 1 rig
stands in only for a recording of the rig itself: one that does not say it was measured (no
:data:`IMPORT_KEY` or :data:`OPERATING_RANGE_KEY` in its ``custom_data``) and whose probes all
sit at the Table 1 rig's stations. Anything else is a machine the rig does not model (a physical
rig's DAQ file imported without a rig file): no w1, no Omega_1, no theory curve; critical
speeds and AF still come from the measured curve, and the summary says what is missing
(:data:`~ersfd_rig.analysis.channel_set.NO_RIG_MODEL`; :mod:`~ersfd_rig.analysis.channel_set`).

Operating range of the separation margins: ``custom_data[OPERATING_RANGE_KEY]`` (a YAML list
``[N_min, N_max]`` in rad/s, the import map's ``operating_range``) when the recording has it,
else the import provenance's ``operating_range_rad_s`` (``custom_data[IMPORT_KEY]``), else the
rig parameters' ``operation.speed_range``, else none.
"""
from __future__ import annotations

import copy
import functools
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ersfd_rig.analysis.channel_set import NO_RIG_MODEL, is_rig_channel_set
from ersfd_rig.analysis.contact_states import history_state_sequence, sample_speeds
from ersfd_rig.analysis.run_summary import TheoryPeak, margin_range, summarize, summary_record
from ersfd_rig.analysis.run_up import RunUpResult
from ersfd_rig.analysis.samples import FaultEventSample, ForceSample, ProbeBlockData, SetpointSample, stamp_seconds
from ersfd_rig.analysis.session import RunUpSession
from ersfd_rig.analysis.theory import theory_curves
from ersfd_rig.physics import linear
from ersfd_rig.physics.oil_film import FilmModel
from ersfd_rig.physics.parameters import load_parameters, with_default_sections
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.recording import BagReader, RecordingError
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.custom_data import IMPORT_KEY, OPERATING_RANGE_KEY, PARAMETERS_KEY
from ersfd_rig.recording.message_types import CURVE_TYPE, FAULT_TYPE, FORCES_TYPE, PROBE_TYPE, SETPOINT_TYPE

ReplayProgress = Callable[[int, int], None]
"""``progress(done, total)``: messages replayed so far and in all (a terminal bar in the commands)."""

IMPORT_RANGE_FIELD = "operating_range_rad_s"        # the map's operating range in that provenance
DEFAULT_THEORY_POINTS = 121
STAMP_TOLERANCE = 1e-6      # s: a curve's stamp against its last block's newest sample time (headers round to ns)
THEORY_MIN_FRACTION = 0.05  # the theory grid starts at >= 5 % of the top speed (omega > 0 needed)


def default_rrd(recording: Path) -> Path:
    """``run.mcap`` -> ``run.rrd`` beside it; a bag directory ``bag/`` -> ``bag/bag.rrd``."""
    recording = Path(recording)
    if recording.is_dir():
        return recording / f"{recording.name}.rrd"
    return recording.with_suffix(".rrd")


def _topic_of_type(reader: BagReader, type_name: str, required: bool, rig: str = "") -> str | None:
    """The one topic of ``type_name`` directly in the rig namespace ``rig`` ("": the root)."""
    found = sorted(t.name for t in reader.topics.values()
                   if t.type == type_name and rig_namespace.rig_of(t.name) == rig)
    if not found:
        if required:
            have = ", ".join(f"{t.name} ({t.type})" for t in reader.topics.values()) or "none"
            raise RecordingError(f"{reader.path}: no {type_name} topic to analyze; topics: {have}")
        return None
    if len(found) > 1:
        raise RecordingError(f"{reader.path}: several {type_name} topics ({', '.join(found)}); "
                             f"the analysis needs exactly one")
    return found[0]


def _custom_data(reader: BagReader, key: str) -> str | None:
    """``custom_data[key]`` of the first file of the recording that has it, else None."""
    for file in reader.files:
        text = (file.rosbag2_metadata.custom_data.get(key) if file.rosbag2_metadata else None)
        if text:
            return text
    return None


def recorded_parameters(reader: BagReader):
    """The rig parameters stored in the recording (``custom_data[PARAMETERS_KEY]``), else None."""
    text = _custom_data(reader, PARAMETERS_KEY)
    return None if text is None else load_parameters(with_default_sections(yaml.safe_load(text)))


def _yaml(text: str):
    """``text`` parsed as YAML; itself when it is not YAML (so an error can show it)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _speed_range(reader: BagReader, where: str, value) -> tuple[float, float]:
    """``value`` as (N_min, N_max) rad/s with 0 < N_min < N_max, else a RecordingError naming ``where``."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
        raise RecordingError(f"{reader.path}: {where} = {value!r}: expected [N_min, N_max] in rad/s with "
                             "0 < N_min < N_max")
    return lo, hi


def recorded_operating_range(reader: BagReader) -> tuple[float, float] | None:
    """The recording's operating range (N_min, N_max), rad/s: ``custom_data[OPERATING_RANGE_KEY]``,
    else the ``operating_range_rad_s`` of an import's provenance (``custom_data[IMPORT_KEY]``);
    None when it has neither. A malformed one is a RecordingError naming the key and the value."""
    text = _custom_data(reader, OPERATING_RANGE_KEY)
    if text is not None:
        return _speed_range(reader, f"custom_data {OPERATING_RANGE_KEY}", _yaml(text))
    provenance = _custom_data(reader, IMPORT_KEY)
    record = None if provenance is None else _yaml(provenance)
    value = record.get(IMPORT_RANGE_FIELD) if isinstance(record, dict) else None
    return None if value is None else _speed_range(reader, f"custom_data {IMPORT_KEY} {IMPORT_RANGE_FIELD}", value)


@dataclass(frozen=True)
class LiveCheck:
    """The offline curve against the newest curve of the live analysis node in the recording that
    the recording's probe blocks reach."""

    stamp: float                  # s, simulated time of the newest sample of the live curve
    points: int                   # speed points of the live curve
    max_difference_m: float       # largest |offline - live| 1X amplitude (m) over channels and speeds
    equal: bool                   # same speed grid and amplitudes equal to 1e-9 relative
    newer_curves: int = 0         # live curves in the recording stamped after the blocks it holds

    def to_dict(self) -> dict:
        return dict(stamp_s=self.stamp, points=self.points, max_difference_m=self.max_difference_m,
                    equal=self.equal, newer_curves=self.newer_curves)


def _last_block(reader: BagReader, probes: str) -> ProbeBlockData | None:
    """The recording's last probe block (None: none readable)."""
    raw = reader.last_message(probes)
    return None if raw is None else ProbeBlockData.from_message(reader.decoder(probes)(raw.data))


def _live_curve(reader: BagReader, covered: float | None, rig: str = ""):
    """(the newest non-empty AmplitudeFrequencyCurve of the rig's analysis node stamped by
    ``covered`` s, else None; how many non-empty ones are stamped after it)."""
    topic = _topic_of_type(reader, CURVE_TYPE, required=False, rig=rig)
    last, newer = None, 0
    if topic is not None and covered is not None:
        for _, msg in reader.decoded([topic]):
            if len(msg.speeds) and len(msg.channels):
                if stamp_seconds(msg.header) <= covered + STAMP_TOLERANCE:
                    last = msg
                else:
                    newer += 1
    return last, newer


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


def theory_grid(measured_speeds, points: int = DEFAULT_THEORY_POINTS) -> np.ndarray | None:
    """``points`` speeds (rad/s) spanning the measured curve's ``measured_speeds``, from at least
    THEORY_MIN_FRACTION of the top speed: the grid of a recording's theory curve; None when the
    curve has fewer than 2 points or no speed > 0."""
    speeds = np.asarray(measured_speeds, dtype=float)
    if speeds.size < 2 or speeds.max() <= 0:
        return None
    lo, hi = max(float(speeds.min()), THEORY_MIN_FRACTION * float(speeds.max())), float(speeds.max())
    return np.linspace(lo, hi, int(points))


def theory_peaks(theory) -> dict[str, TheoryPeak]:
    """channel -> the peak of its slow run-up theory curve (``TheoryCurves.peaks``); {} without theory."""
    return {} if theory is None else theory.peaks


@dataclass
class OfflineAnalysis:
    """What ``analyze`` found in one recording (``to_dict`` is ``analyze --json``)."""

    source: Path
    session: RunUpSession
    params: object | None         # RigParameters; None: no rig model (module docstring)
    parameters_from: str          # "recording", "command line" or "none"
    w1: float | None              # rad/s, first forward synchronous critical (no film, eq. 24); None: no model
    theory: object | None         # TheoryCurves
    rrd: Path | None
    complete_file: bool
    result: RunUpResult           # the run's curve (both directions: the analysis node's result)
    direction_results: dict       # direction -> its own RunUpResult (RunUpSession.finish)
    corrupt_chunks: tuple[dict, ...] = ()   # CorruptChunk.to_dict() of each chunk the reader skipped
    views: object | None = None   # the views the analysis fed, still open (the caller closes them)
    live_check: LiveCheck | None = None

    @functools.cached_property
    def run_summary(self):
        """The run's :class:`~ersfd_rig.analysis.run_summary.RunSummary`, computed once."""
        return summarize(self.result, self.w1, theory_peaks(self.theory), self.direction_results)

    @functools.cached_property
    def _summary(self) -> dict:
        return summary_record(
            self.run_summary, source=str(self.source), complete_file=self.complete_file,
            parameters_from=self.parameters_from,
            damper_type=None if self.params is None else self.params.damper.type,
            theory=None if self.theory is None else self.theory.to_dict(),
            contacts=self._contacts(), rrd=None if self.rrd is None else str(self.rrd),
            live_curve=None if self.live_check is None else self.live_check.to_dict(),
            faults=[e.to_dict() for e in self.session.faults],
            keyphasor_lost_blocks=self.session.keyphasor_lost_blocks,
            corrupt_chunks=list(self.corrupt_chunks),
            rig_model=None if self.params is not None else NO_RIG_MODEL)

    def _contacts(self) -> dict | None:
        """The contact summary; None for a machine without a rig model that recorded no forces
        (nothing there was followed, so no "0 rub events")."""
        contacts = self.session.contacts()
        return None if self.params is None and contacts.samples == 0 else contacts.to_dict()

    def force_speeds(self) -> np.ndarray:
        """Shaft speed [rad/s] at each BearingForces sample (from the probe blocks' speeds)."""
        t, w, _ = self.session.history.waveforms()
        times = np.array([f.t for f in self.session.history.forces])
        return sample_speeds(times, t, w) if t.size else np.zeros(times.size)

    def state_sequence(self):
        """The ring's contact-state fractions against speed (:mod:`contact_states`)."""
        return history_state_sequence(self.session.history)

    @property
    def squeezed_clearance(self) -> float | None:
        """c_s [m]: the clearance the journal's film squeezes in the rig's ring state (eps = e / c_s);
        None without a rig model."""
        return None if self.params is None else FilmModel.from_parameters(self.params.damper).squeezed_clearance

    def summary(self) -> dict:
        """The run's summary record as the text output, the report and ``analyze --json`` print it
        (from :attr:`run_summary`; built once, a fresh copy each call)."""
        return copy.deepcopy(self._summary)

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "curve": self.result.to_dict()}


@dataclass(frozen=True)
class _Topics:
    """The recording's topics the analysis reads, found by type."""

    probes: str
    forces: str | None
    setpoints: str | None
    faults: str | None

    @classmethod
    def of(cls, reader: BagReader, rig: str = "") -> "_Topics":
        """The topics of the rig in namespace ``rig`` (:func:`~ersfd_rig.recording.rig_namespace.recorded_rig`)."""
        topics = cls(_topic_of_type(reader, PROBE_TYPE, required=True, rig=rig),
                     _topic_of_type(reader, FORCES_TYPE, required=False, rig=rig),
                     _topic_of_type(reader, SETPOINT_TYPE, required=False, rig=rig),
                     _topic_of_type(reader, FAULT_TYPE, required=False, rig=rig))
        if reader.topics[topics.probes].message_count == 0:
            raise RecordingError(f"{reader.path}: topic {topics.probes} has no messages")
        return topics

    @property
    def names(self) -> list[str]:
        return [t for t in (self.probes, self.forces, self.setpoints, self.faults) if t]


class _Replay:
    """Feeds a recording's messages, in log-time order, to one RunUpSession (made at the first block)."""

    def __init__(self, topics: _Topics, operating_range, views, live, until: float | None):
        self.topics, self.operating_range, self.views, self.live, self.until = topics, operating_range, views, live, until
        self.session: RunUpSession | None = None
        self.live_check: LiveCheck | None = None
        self._pending: list[SetpointSample] = []   # set-points logged before the first probe block
        self._pending_faults: list[FaultEventSample] = []

    def _after_until(self, t: float) -> bool:
        return self.until is not None and t > self.until + 1e-9

    def feed(self, topic: str, msg) -> None:
        if topic == self.topics.probes:
            self._feed_block(ProbeBlockData.from_message(msg))
        elif topic == self.topics.setpoints:
            setpoint = SetpointSample.from_message(msg)
            if self._after_until(setpoint.t):
                return   # the node had not seen it yet: a later RAMP would restart the curve
            if self.session is None:
                self._pending.append(setpoint)
            else:
                self.session.feed_setpoint(setpoint)
        elif topic == self.topics.faults:
            event = FaultEventSample.from_message(msg)
            if self._after_until(event.t):
                return
            if self.session is None:
                self._pending_faults.append(event)
            else:
                self.session.feed_fault(event)
        elif self.session is not None:
            self.session.feed_force_block(ForceSample.from_message(msg))

    def _feed_block(self, block: ProbeBlockData) -> None:
        t_last = block.t_last
        if self._after_until(t_last):
            return
        if self.session is None:
            self.session = RunUpSession(block.channel_names, views=self.views, operating_range=self.operating_range)
            for setpoint in self._pending:
                self.session.feed_setpoint(setpoint)
            for event in self._pending_faults:
                self.session.feed_fault(event)
        self.session.feed_block(block)
        if (self.live is not None and self.live_check is None
                and t_last >= stamp_seconds(self.live.header) - STAMP_TOLERANCE):
            self.live_check = compare_with_live(self.session.result(), self.live)


def _rig_parameters(reader: BagReader, params, last: ProbeBlockData | None):
    """(parameters, where from): the recording's own, else ``params``, else the Table 1 rig for a
    recording of the rig itself, else (None, "none"): no rig model (module docstring)."""
    stored = recorded_parameters(reader)
    if stored is not None:
        return stored, "recording"
    if params is not None:
        return params, "command line"
    table1 = load_parameters()
    measured = any(_custom_data(reader, key) is not None for key in (IMPORT_KEY, OPERATING_RANGE_KEY))
    if measured or last is None or not is_rig_channel_set(last.station_names, last.axial_positions, table1):
        return None, "none"
    return table1, "command line"


def _operating_range(reader: BagReader, params) -> tuple[float, float] | None:
    """The separation margins' range, rad/s: the recording's own, else the rig's (module docstring)."""
    recorded = recorded_operating_range(reader)
    if recorded is not None:
        return recorded
    return None if params is None else margin_range(params.operation.speed_range)


def analyze_recording(path, params=None, *, views=None, rrd: Path | None = None, theory: bool = True,
                      theory_points: int = DEFAULT_THEORY_POINTS, theory_result=None,
                      progress: ReplayProgress | None = None, until: float | None = None,
                      namespace: str | None = None) -> OfflineAnalysis:
    """Analyze the recording at ``path`` (``.mcap`` file or bag directory).

    Args:
        params: RigParameters used when the recording carries none (None: the Table 1 rig for a
            recording of the rig itself, else no rig model; see the module docstring).
        views: a callable opening the views to feed (see the module docstring), or None. They are
            closed here if the analysis fails, else left open in the result for the caller.
        rrd: the ``.rrd`` those views write, for the summary (None or False: none).
        theory: compute the harmonic-balance theory curve over the recorded speed range (never
            without a rig model).
        theory_points: speeds of the theory curve (>= 2).
        theory_result: the run's theory curve already solved (a TheoryCurves of this rig, e.g.
            the analysis node's, ``theory.theory_from_stations``): used as it is, on its own grid,
            instead of solving one, when it has this run's channels.
        progress: told ``(done, total)`` messages as the replay goes (the command's progress bar;
            None: nobody is told).
        until: simulated time (s): probe blocks ending after it and set-points stamped after it are
            not analysed (None: all).
        namespace: the rig to analyze in a recording of several (``rig_a``); None: the only one
            (:func:`~ersfd_rig.recording.rig_namespace.recorded_rig`).
    """
    if int(theory_points) != theory_points or theory_points < 2:
        raise ValueError(f"theory_points: must be an integer >= 2, got {theory_points!r}")
    source = Path(path)
    reader = BagReader(source)
    rig = rig_namespace.recorded_rig(reader, namespace)
    topics = _Topics.of(reader, rig)
    last = _last_block(reader, topics.probes)
    params, parameters_from = _rig_parameters(reader, params, last)
    operating_range = _operating_range(reader, params)
    w1 = None if params is None else float(linear.first_critical_speed(RotorModel.from_parameters(params)))
    covered = None if last is None else last.t_last
    if covered is not None and until is not None:
        covered = min(covered, until)
    # before the views open: an error here must not leave a half .rrd
    live, newer_curves = _live_curve(reader, covered, rig)
    opened = views() if views is not None else None
    try:
        replay = _replay(reader, topics, operating_range, opened, live, until, progress)
        session = replay.session
        result = session.result()
        theory_overlay = (_theory(params, session, result, theory_points, theory_result)
                          if theory and params is not None else None)
        if opened is not None and theory_overlay is not None:
            opened.log_theory(theory_overlay, session.channel_names)
        directions = session.finish()
    except BaseException:
        if opened is not None:
            opened.close()
        raise
    return OfflineAnalysis(source=source, session=session, params=params, parameters_from=parameters_from,
                           w1=w1, theory=theory_overlay, rrd=Path(rrd) if rrd else None, complete_file=reader.complete,
                           result=result, direction_results=directions, views=opened,
                           live_check=(None if replay.live_check is None
                                       else replace(replay.live_check, newer_curves=newer_curves)),
                           corrupt_chunks=tuple(c.to_dict() for c in reader.corrupt_chunks))


def _theory(params, session: RunUpSession, result: RunUpResult, points: int, solved):
    """The theory overlay of the run: ``solved`` if it has these channels, else solved here on
    the measured speeds of ``result`` (None: no grid)."""
    first = session.first_block
    if solved is not None and tuple(c.name for c in solved.channels) == tuple(first.channel_names):
        return solved
    grid = theory_grid(result.speeds, points)
    if grid is None:
        return None
    return theory_curves(params, grid, first.channel_names, first.axial_positions, first.orientations)


def _replay(reader: BagReader, topics: _Topics, operating_range, views, live, until,
            progress: ReplayProgress | None) -> _Replay:
    """Every message of ``topics`` through a :class:`_Replay`, telling ``progress`` how far it is."""
    replay = _Replay(topics, operating_range, views, live, until)
    total = sum(reader.topics[t].message_count for t in topics.names)
    for done, (raw, msg) in enumerate(reader.decoded(topics.names), 1):
        if progress is not None:
            progress(done, total)
        replay.feed(raw.topic, msg)
    if replay.session is None:
        raise RecordingError(f"{reader.path}: topic {topics.probes} has no readable messages")
    return replay
