"""``ersfd-rig run-up``: the main job. Start the node set, run one run-up, print what it found.

The simulator, ramp controller, analysis and recorder nodes run as separate processes
(:mod:`ersfd_rig.launcher`) on the environment's ROS_DOMAIN_ID. This command waits until they
are up, sends one ``RunUp`` goal, shows progress on stderr (a terminal only, not with --json),
shuts the nodes down (SIGINT, wait, kill) and prints the summary. Ctrl-C during the ramp cancels
the goal (the rig holds its speed) and reports the partial result. The summary's figures are
:func:`~ersfd_rig.analysis.run_summary.summarize`'s of the analysis node's final curve (rebuilt as
a RunUpResult) against the harmonic-balance theory over the measured speeds: the same rule
``ersfd-rig analyze`` applies to a recording.

Every run writes ``<output>/run_up_<UTC time>/``: ``result.json`` (summary and measured curve),
``recording/`` (the MCAP bag of every topic with the rig parameters in its ``custom_data``,
unless --no-record), ``run_up.rrd`` (the Rerun views the analysis node wrote during the run,
unless --no-views; --serve also shows them live), ``report/`` (figures and report.md/.html made
from the recording by the same code as ``ersfd-rig report``, unless --no-report) and ``logs/``.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from ersfd_rig.commands.common import CommandError, _jsonable, add_json_flag, add_rig_options

DEFAULT_SPAN = (0.5, 1.5)        # x w1: the default run goes through the first critical speed
DEFAULT_RAMP_RATE = 1.0          # rad/s^2: slow enough for the steady-state peak within ~2 %
DEFAULT_REAL_TIME_FACTOR = 10.0  # sustained with zero lost blocks on 2 shared cores (bench_nodes.py)
STARTUP_TIMEOUT = 90.0           # s (wall) for the nodes to come up
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run-up", help="run the rig through a speed ramp over ROS 2 and report its critical speeds",
        description="Start simulator, ramp controller, analysis and recorder as ROS 2 processes, ramp "
                    "the rotor (default 0.5 to 1.5 w1 of the rig), and print the critical speed, peak "
                    "amplitudes, amplification factor, separation margin and measured vs theory.")
    add_rig_options(parser)
    parser.add_argument("--from", dest="start", type=float, metavar="W", help="start speed, rad/s (default 0.5 w1)")
    parser.add_argument("--to", dest="end", type=float, metavar="W", help="end speed, rad/s (default 1.5 w1)")
    parser.add_argument("--rate", type=float, default=DEFAULT_RAMP_RATE, metavar="A",
                        help=f"ramp rate, rad/s^2 (default {DEFAULT_RAMP_RATE:g})")
    parser.add_argument("--dwell", type=float, default=0.0, metavar="S", help="hold at the end speed, s (default 0)")
    parser.add_argument("--damper", choices=("ersfd", "sfd"), default="", help="damper model (default: the rig file's)")
    parser.add_argument("--real-time-factor", type=float, default=DEFAULT_REAL_TIME_FACTOR, metavar="R",
                        help=f"simulated s per wall s, 0 = as fast as possible (default {DEFAULT_REAL_TIME_FACTOR:g})")
    parser.add_argument("--output", default="recordings", metavar="DIR", help="output directory (default recordings/)")
    parser.add_argument("--no-record", action="store_true", help="do not record the run to MCAP")
    parser.add_argument("--no-views", action="store_true", help="do not write the Rerun views (run_up.rrd)")
    parser.add_argument("--serve", action="store_true",
                        help="serve the Rerun views live on 127.0.0.1 (connect a viewer to the printed address)")
    parser.add_argument("--port", type=int, default=9876, help="port of the live Rerun server (default 9876)")
    parser.add_argument("--no-report", action="store_true", help="do not write the report from the recording")
    parser.add_argument("--fault", action="append", default=[], metavar="SPEC", dest="faults",
                        help="inject a fault (repeatable): KIND[:key=value,...][@time=S|@speed=W], e.g. "
                             "blade_loss:delta=2e-3,angle=60@speed=120, rub:clearance=1.5e-4@time=5, "
                             "oil_loss:duration=3@speed=110, probe:channel=damper_x,mode=stuck@time=8, "
                             "keyphasor_loss:duration=2@time=4 (time: s after the ramp begins)")
    parser.add_argument("--foxglove", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                        help="also serve the live topics to Foxglove on ws://127.0.0.1:PORT (default port 8765)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


@dataclass
class RunUpOptions:
    """What one run-up does. Speeds rad/s, rate rad/s^2, times s."""

    config: str | None = None
    overrides: list = field(default_factory=list)
    damper: str = ""
    start: float | None = None
    end: float | None = None
    rate: float = DEFAULT_RAMP_RATE
    dwell: float = 0.0
    real_time_factor: float = DEFAULT_REAL_TIME_FACTOR
    output: str = "recordings"
    record: bool = True
    views: bool = True
    serve: bool = False
    port: int = 9876
    report: bool = True
    foxglove: int | None = None          # port of a live Foxglove server (None: none)
    faults: list = field(default_factory=list)   # physics.faults specs for the simulator
    progress: bool = False
    node_parameters: dict = field(default_factory=dict)   # node name -> extra ROS parameters


def run(args):
    if args.foxglove is not None and not 0 < args.foxglove <= 65535:
        raise CommandError(f"--foxglove = {args.foxglove}; the port must be in [1, 65535]", exit_code=2)
    options = RunUpOptions(config=args.config, overrides=list(args.overrides), damper=args.damper,
                           start=args.start, end=args.end, rate=args.rate, dwell=args.dwell,
                           real_time_factor=args.real_time_factor, output=args.output,
                           record=not args.no_record, views=not args.no_views, serve=args.serve, port=args.port,
                           report=not args.no_report, foxglove=args.foxglove, faults=list(args.faults), progress=sys.stderr.isatty() and not args.json)
    return execute(options)


# --- the report --------------------------------------------------------------------------------

@dataclass
class RunUpReport:
    """The outcome of a run-up, as printed and written to result.json."""

    success: bool
    message: str
    damper: str
    w1: float
    goal: dict
    critical_speeds: list
    peaks: list
    theory: list
    blocks: dict
    real_time_factor: float
    wall_time: float
    output_dir: str
    recording_paths: list
    views_path: str | None
    report_path: str | None
    exit_codes: dict
    curve: dict = field(repr=False, default_factory=dict)
    summary: dict = field(repr=False, default_factory=dict)   # summary_record: what the text prints

    def to_dict(self, with_curve: bool = False) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k not in ("curve", "summary")}
        if with_curve:
            out["curve"] = self.curve
        return out

    def format_text(self) -> str:
        """The run, then its figures as ``analyze`` prints them (one formatter), then the outputs."""
        from ersfd_rig.views.report import summary_text

        g = self.goal
        status = f"run-up {'completed' if self.success else 'NOT completed'}"
        lines = [status if self.message == status else f"{status}: {self.message}",
                 f"ramp {g['start_speed']:.2f} -> {g['end_speed']:.2f} rad/s at {g['ramp_rate']:g} rad/s^2, "
                 f"real-time factor {self.real_time_factor:.1f} ({self.wall_time:.1f} s wall)"]
        lines.append(summary_text(self.summary))
        b = self.blocks
        lines.append(f"samples per channel: published {b['samples_published']}, received {b['samples_received']}, "
                     f"lost {b['samples_lost']} ({b['blocks_lost']} of {b['blocks_published']} blocks)")
        lines.append(f"output: {self.output_dir}" + "".join(f"\nrecording: {p}" for p in self.recording_paths))
        if self.views_path:
            lines.append(f"rerun views: {self.views_path}  (open with: rerun {self.views_path})")
        if self.report_path:
            lines.append(f"report: {self.report_path}")
        return "\n".join(lines)


def live_result(curve, diagnostics: dict, params, min_prominence: float | None = None):
    """The live analysis node's RunUpResult, rebuilt from its AmplitudeFrequencyCurve message and
    its last ``/diagnostics`` counts (str values), with ``min_prominence`` the node's (None: default)."""
    import numpy as np

    from ersfd_rig.analysis.run_summary import margin_range
    from ersfd_rig.analysis.run_up import ChannelCurve, curve_result
    from ersfd_rig.analysis.samples import stamp_seconds

    speeds = np.asarray(curve.speeds, dtype=float)
    channels = [ChannelCurve(c.channel_name, *(np.asarray(v, dtype=float) for v in
                                               (c.amplitude_1x, c.phase_1x, c.amplitude_2x, c.phase_2x)))
                for c in curve.channels]
    if not channels:   # no curve came (the ramp never started): the rig's channels, empty
        empty = np.zeros(0)
        channels = [ChannelCurve(name, empty, empty, empty, empty) for name in params.probe_channels()[0]]
    count = {k: int(diagnostics.get(k, 0)) for k in ("revolutions", "blocks_received", "blocks_lost",
                                                     "samples_received")}
    options = {} if min_prominence is None else {"min_prominence": min_prominence}
    return curve_result(speeds, channels, margin_range(params.operation.speed_range), **count,
                        t_end=stamp_seconds(curve.header) if speeds.size else None, **options)


def _differs_from_node(curve, result) -> bool:
    """True unless ``result``'s critical speeds are the ones the node put in ``curve``."""
    node = [(c.channel_name, c.speed) for c in curve.critical_speeds]
    mine = [(c.channel, c.speed) for c in result.critical_speeds]
    return len(node) != len(mine) or any(a != b or not math.isclose(x, y, rel_tol=1e-12)
                                         for (a, x), (b, y) in zip(node, mine))


def _summary(s, params, theory) -> dict:
    """result.json's critical speeds, per-channel peaks, measured vs theory (x probe of each station)
    and block counts: the figures ``s`` (:class:`~ersfd_rig.analysis.run_summary.RunSummary` of the
    live result against ``theory``, TheoryCurves or None) named as result.json always named them."""
    crit = [dict(channel=c.channel, speed=c.speed, speed_rpm=c.speed_rpm, omega_1=row.omega_1,
                 peak_amplitude=c.peak_amplitude, peak_um_pp=row.peak_pp_um, amplification_factor=c.amplification_factor,
                 half_power_speeds=[c.n1, c.n2], separation=None if c.separation is None else c.separation.to_dict())
            for row in s.critical_speeds_of() for c in [row.critical]]
    peaks = [dict(channel=p.peak.name, peak_amplitude=p.peak.amplitude, peak_um_pp=p.amplitude_pp_um,
                  speed=p.peak.speed, amplification_factor=p.peak.amplification_factor) for p in s.peaks]
    by_channel = {p.peak.name: p for p in s.peaks}
    theory_rows = []
    for station in (probe.name for probe in params.probes):
        p = by_channel.get(f"{station}_x")
        if p is None or p.theory is None or p.amplitude_error_percent is None:
            continue
        theory_rows.append(dict(station=station, channel=p.peak.name, method=theory.method,
                                theory_speed=p.theory.speed, theory_amplitude=p.theory.amplitude,
                                theory_um_pp=p.theory_pp_um, measured_speed=p.peak.speed,
                                measured_amplitude=p.peak.amplitude, measured_um_pp=p.amplitude_pp_um,
                                speed_error_percent=p.speed_error_percent,
                                amplitude_error_percent=p.amplitude_error_percent))
    blocks = dict(blocks_published=s.blocks_published, blocks_received=s.blocks_received, blocks_lost=s.blocks_lost,
                  samples_published=s.samples_received + s.samples_lost, samples_received=s.samples_received,
                  samples_lost=s.samples_lost)
    return dict(critical_speeds=crit, peaks=peaks, theory=theory_rows, blocks=blocks)


def _curve_dict(curve) -> dict:
    import numpy as np

    return dict(source=curve.source, speeds=np.asarray(curve.speeds).tolist(),
                channels=[dict(channel=c.channel_name, amplitude_1x=np.asarray(c.amplitude_1x).tolist(),
                               phase_1x=np.asarray(c.phase_1x).tolist(), amplitude_2x=np.asarray(c.amplitude_2x).tolist(),
                               phase_2x=np.asarray(c.phase_2x).tolist()) for c in curve.channels],
                theory=[dict(station=t.station_name, method=t.method, speeds=np.asarray(t.speeds).tolist(),
                             amplitudes=np.asarray(t.amplitudes).tolist(), stable=list(t.stable)) for t in curve.theory])


# --- the run -----------------------------------------------------------------------------------

def goal_for(options: RunUpOptions, w1: float):
    """The RunUp goal of the options (defaults from w1), or CommandError naming the bad value."""
    from ersfd_msgs.action import RunUp
    from ersfd_rig.nodes.ramp_controller import DEFAULT_MAX_RAMP_RATE, DEFAULT_MAX_SPEED, goal_error

    goal = RunUp.Goal(start_speed=float(DEFAULT_SPAN[0] * w1 if options.start is None else options.start),
                      end_speed=float(DEFAULT_SPAN[1] * w1 if options.end is None else options.end),
                      ramp_rate=float(options.rate), dwell=float(options.dwell), record=options.record)
    why = goal_error(goal, DEFAULT_MAX_SPEED, DEFAULT_MAX_RAMP_RATE)
    if why is not None:
        raise CommandError(why.replace("start_speed", "--from").replace("end_speed", "--to")
                           .replace("ramp_rate", "--rate").replace("dwell", "--dwell"), exit_code=2)
    if not (math.isfinite(options.real_time_factor) and 0.0 <= options.real_time_factor <= 10_000.0):
        raise CommandError(f"--real-time-factor = {options.real_time_factor:g}; allowed: [0, 10000]", exit_code=2)
    return goal


def _progress_line(fb) -> str:
    return (f"\r  {fb.speed:8.2f} rad/s ({fb.speed * RPM_PER_RAD_S:6.0f} rpm)  {100 * fb.progress:5.1f} %  "
            f"1X {fb.channel_name} {2e6 * fb.amplitude_1x:7.1f} um pk-pk   ")


def execute(options: RunUpOptions) -> RunUpReport:
    """Run one run-up through the node set; write result.json; return the report."""
    params = _rig_parameters(options)
    w1 = _first_critical(params)
    goal = goal_for(options, w1)
    run_dir = Path(options.output) / f"run_up_{datetime.now(timezone.utc):%Y_%m_%d-%H_%M_%S_%f}"
    views_path = run_dir / "run_up.rrd" if options.views else None
    nodes = _node_set(options, params, goal, run_dir, views_path)
    result, wall, rtf, diagnostics, exit_codes = _drive(nodes, goal, options)
    report = _report(options, params, w1, goal, result, diagnostics, run_dir, views_path,
                     wall=wall, rtf=rtf, exit_codes=exit_codes)
    (run_dir / "result.json").write_text(json.dumps(_jsonable(report.to_dict(with_curve=True)), indent=1,
                                                    allow_nan=False))
    if any(code != 0 for code in exit_codes.values()):
        print(f"ersfd-rig run-up: warning: node exit codes {exit_codes}; logs in {run_dir / 'logs'}",
              file=sys.stderr)
    return report


def _rig_parameters(options: RunUpOptions):
    """The run's rig (file, --set, --damper), with every --fault spec checked against it."""
    from ersfd_rig.physics.faults import parse_fault
    from ersfd_rig.physics.parameters import load_parameters, parse_overrides

    overrides = parse_overrides(options.overrides)
    if options.damper:
        overrides["damper.type"] = options.damper
    params = load_parameters(options.config, overrides)
    for spec in options.faults:   # refused here with the reason rather than by the simulator's log
        parse_fault(spec, params.probe_channels()[0])
    return params


def _first_critical(params) -> float:
    """w1, rad/s: the first forward synchronous critical speed without film (eq. 24)."""
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.rotor import RotorModel

    return linear.first_critical_speed(RotorModel.from_parameters(params))


def _node_set(options: RunUpOptions, params, goal, run_dir: Path, views_path: Path | None):
    """The launcher's NodeSet of the run (not started): the nodes with this run's parameters."""
    import yaml

    from ersfd_rig.analysis.offline import PARAMETERS_KEY
    from ersfd_rig.launcher import NodeSet, rig_nodes

    lo, hi = sorted((goal.start_speed, goal.end_speed))
    extra = options.node_parameters
    specs = rig_nodes(
        options.config, options.overrides, options.damper,
        simulator={"real_time_factor": float(options.real_time_factor), "faults": list(options.faults) or [""],
                   **extra.get("simulator", {})},
        ramp_controller=extra.get("ramp_controller", {}),
        analysis={"theory_speed_min": max(lo, 1e-3), "theory_speed_max": max(hi, lo + 1e-3),
                  "rrd_path": str(views_path) if views_path else "", "rerun_serve": bool(options.serve),
                  "rerun_port": int(options.port), **extra.get("analysis", {})},
        recorder={"output": str(run_dir / "recording"),
                  "custom_data": [f"{PARAMETERS_KEY}={yaml.safe_dump(params.to_dict(), sort_keys=False)}"],
                  **extra.get("recorder", {})} if options.record else None,
        bridge=None if options.foxglove is None else {"port": int(options.foxglove), **extra.get("foxglove_bridge", {})})
    return NodeSet(specs, run_dir / "logs")


def _drive(nodes, goal, options: RunUpOptions):
    """Start the nodes, run the goal through a RunUpClient, stop them: (RunUp.Result, ramp wall s,
    achieved real-time factor, the analysis node's last diagnostics, node exit codes)."""
    from ersfd_rig.launcher import NodeFailed
    from ersfd_rig.nodes.run_up_client import RunUpClient

    client = None
    try:
        nodes.start()
        client = RunUpClient()
        client.wait_until_ready(STARTUP_TIMEOUT, recorder=options.record, check=nodes.check)
        if options.foxglove is not None:
            print(f"foxglove live at ws://127.0.0.1:{options.foxglove} (Foxglove: Open connection, Foxglove WebSocket; "
                  f"layout docs/foxglove_layout.json)", file=sys.stderr)
        if options.serve:
            print(f"rerun views live at rerun+http://127.0.0.1:{options.port}/proxy "
                  f"(connect with: rerun --connect rerun+http://127.0.0.1:{options.port}/proxy)", file=sys.stderr)
        result, wall = _run_goal(client, goal, nodes, options.progress)
        rtf = client.state.real_time_factor if client.state is not None else 0.0
        diagnostics = dict(client.diagnostics)
    except (NodeFailed, TimeoutError) as exc:
        raise CommandError(str(exc)) from None
    finally:
        try:
            if client is not None:
                client.close()
        finally:   # the nodes run in their own sessions: stop them even if closing the client fails
            exit_codes = nodes.stop()
    return result, wall, rtf, diagnostics, exit_codes


def _report(options: RunUpOptions, params, w1: float, goal, result, diagnostics: dict, run_dir: Path,
            views_path: Path | None, *, wall: float, rtf: float, exit_codes: dict) -> RunUpReport:
    """The run's figures from the node's final curve (theory solved once, also for the report
    written from the recording) as a RunUpReport."""
    from ersfd_rig.analysis.offline import measured_range_theory, theory_peaks
    from ersfd_rig.analysis.run_summary import summarize, summary_record

    min_prominence = options.node_parameters.get("analysis", {}).get("min_prominence")
    live = live_result(result.curve, diagnostics, params, min_prominence)
    if _differs_from_node(result.curve, live):
        print("ersfd-rig run-up: warning: the critical speeds recomputed from the node's curve differ from "
              "the node's own; the summary uses the recomputed ones", file=sys.stderr)
    theory = measured_range_theory(params, live.speeds, *params.probe_channels())
    figures = summarize(live, w1, theory_peaks(theory))
    report_dir = None
    if options.report and result.recording_paths:
        report_dir = _write_report(result.recording_paths[0], run_dir / "report", theory, options.progress)
    record = summary_record(figures, source=None, complete_file=True, parameters_from="command line",
                            damper_type=params.damper.type, theory=None if theory is None else theory.to_dict(),
                            contacts=None)
    return RunUpReport(success=result.success, message=result.message, damper=params.damper.type, w1=w1,
                       goal=dict(start_speed=goal.start_speed, end_speed=goal.end_speed,
                                 ramp_rate=goal.ramp_rate, dwell=goal.dwell, record=goal.record,
                                 real_time_factor=options.real_time_factor),
                       real_time_factor=rtf, wall_time=wall, output_dir=str(run_dir),
                       recording_paths=list(result.recording_paths), exit_codes=exit_codes,
                       views_path=str(views_path) if views_path and views_path.exists() else None,
                       report_path=str(report_dir / "report.md") if report_dir else None,
                       curve=_curve_dict(result.curve), summary=record, **_summary(figures, params, theory))


def _write_report(recording: str, out: Path, theory, progress: bool) -> Path | None:
    """The run's report (figures, report.md/.html) from its recording, as ``ersfd-rig report`` makes
    it, with the ``theory`` (TheoryCurves or None) the run-up already solved where its grid fits."""
    from ersfd_rig.analysis.offline import analyze_recording
    from ersfd_rig.commands.report import write_report

    try:
        write_report(analyze_recording(recording, theory_result=theory, quiet=not progress), out,
                     quiet=not progress)
    except (OSError, ValueError) as exc:   # the run itself is done: say why there is no report
        print(f"ersfd-rig run-up: warning: no report: {exc}", file=sys.stderr)
        return None
    return out


def _run_goal(client, goal, nodes, progress: bool):
    """Send the goal, show feedback, return (result, wall seconds of the ramp). Ctrl-C cancels."""
    if progress:
        print(f"run-up {goal.start_speed:.2f} -> {goal.end_speed:.2f} rad/s at {goal.ramp_rate:g} rad/s^2",
              file=sys.stderr)
    on_feedback = (lambda fb: print(_progress_line(fb), end="", file=sys.stderr, flush=True)) if progress else None
    if not client.run_up(goal.start_speed, goal.end_speed, goal.ramp_rate, goal.dwell, goal.record,
                         feedback_callback=on_feedback, check=nodes.check):
        raise CommandError("the ramp controller rejected the goal (see its log in the output directory)")
    started = time.monotonic()
    try:
        client.wait_for(client.is_task_complete, math.inf, "the run-up result", nodes.check)
    except KeyboardInterrupt:
        print("\ncancelling the run-up (speed held) ...", file=sys.stderr)
        client.cancel()
        client.wait_for(client.is_task_complete, 60.0, "the cancelled run-up's partial result", nodes.check)
    if progress:
        print(file=sys.stderr)
    return client.get_result(), time.monotonic() - started
