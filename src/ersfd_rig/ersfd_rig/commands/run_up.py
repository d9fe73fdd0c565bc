"""``ersfd-rig run-up``: the main job. Start the node set, run one run-up, print what it found.

The simulator, ramp controller, analysis and recorder nodes run as separate processes
(:mod:`ersfd_rig.ros.launcher`) on the environment's ROS_DOMAIN_ID. This command waits until they
are up, sends one ``RunUp`` goal, shows progress on stderr (a terminal only, not with --json),
shuts the nodes down (SIGINT, wait, kill) and prints the summary. Ctrl-C during the ramp cancels
the goal (the rig holds its speed) and reports the partial result. The summary is
:func:`~ersfd_rig.analysis.run_up_result.live_summary`'s: the analysis node's final curve
(rebuilt as a RunUpResult) against the harmonic-balance theory the node solved over the goal's
speed range (rebuilt from its TheoryCurve messages, not solved again), with the injected faults
the simulator announced: the same rule and text ``ersfd-rig analyze`` applies to a recording,
where the theory spans the measured speeds. This module drives the nodes; the result and its
schema are :mod:`~ersfd_rig.analysis.run_up_result`'s, the text :func:`~ersfd_rig.views.report.run_up_text`.

Every run writes ``<output>/run_up_<UTC time>/``: ``result.json`` (summary and measured curve),
``recording/`` (the MCAP bag of every topic with the rig parameters in its ``custom_data``,
unless --no-record), ``run_up.rrd`` (the Rerun views the analysis node wrote during the run,
unless --no-views; --serve also shows them live), ``report/`` (figures and report.md/.html made
from the recording by the same code as ``ersfd-rig report``, unless --no-report) and ``logs/``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import yaml

from ersfd_rig.commands.common import (CommandError, _jsonable, add_json_flag, add_namespace_option, add_rig_options,
                                      add_split_options, progress_bar, split_parameters)
from ersfd_rig.pacing.back_pressure import DEFAULT_WINDOW_BLOCKS, probe_sequence, window_bytes
from ersfd_rig.pacing.simulator_pacing import BlockSizer, samples_per_block
from ersfd_rig.recording.custom_data import PARAMETERS_KEY
from ersfd_rig.ros.launcher import NodeFailed, NodeSet, rig_nodes

DEFAULT_SPAN = (0.5, 1.5)        # x w1: the default run goes through the first critical speed
DEFAULT_RAMP_RATE = 1.0          # rad/s^2: slow enough that the peak is close to the steady state's (README)
DEFAULT_REAL_TIME_FACTOR = 10.0  # what 2 shared cores sustain without a lost block (bench_nodes.py, README)
STARTUP_TIMEOUT = 90.0           # s (wall) for the nodes to come up
# s: probe blocks span about this wall time (simulated: 0.02 s blocks up to 1x, 0.4 s at 20x, 2 s from 100x)
BLOCK_WALL_PERIOD = 0.02
SIMULATOR_HEAP_WINDOWS = 1.5
"""The simulator's ``heap_reserve`` (:mod:`ersfd_rig.ros.heap_reserve`), in back-pressure windows
of its longest probe blocks: the window's blocks in its DDS writer's history, and half as many
again published before its readers' acknowledgements come back (bench_long_run.py --nodes, README)."""
RECORDER_HEAP_WINDOWS = 3.0
"""The recorder's, likewise: the window's blocks in its write queue, in a heap they share with
every other message it takes (with 1.5 windows its RSS still rose 11-14 % over the hour, with 3
it stayed within 1.1 %: README)."""
ANALYSIS_HEAP_WINDOWS = 3.0
"""The analysis node's, likewise, on top of the probe blocks it holds for a curve restart (at most
``analysis.session.RECENT_SAMPLES`` samples per channel): the blocks it takes from its reader
(the reader's own history is in the middleware's receive thread's heap, which no reserve covers),
the views' queue and the work on a block; 3 windows, as for the recorder (bench_long_run.py
--nodes, README)."""
RECORDER_CATCH_UP = 30.0         # s (wall) the recorder may take to write the blocks the final curve used


def real_time_factor_arg(text: str) -> float:
    """``--real-time-factor``: a number in [0, 10000] or ``max`` (= 0: as fast as the consumers allow)."""
    if text.strip().lower() == "max":
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number in [0, 10000] or 'max'") from None
    if not (math.isfinite(value) and 0.0 <= value <= 10_000.0):
        raise argparse.ArgumentTypeError(f"{text}: allowed [0, 10000] or 'max'")
    return value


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
    parser.add_argument("--real-time-factor", type=real_time_factor_arg, default=DEFAULT_REAL_TIME_FACTOR,
                        metavar="R", help="at most R simulated s per wall s; max (or 0) = as fast as the analysis "
                                          f"node and the recorder allow (default {DEFAULT_REAL_TIME_FACTOR:g})")
    parser.add_argument("--output", default="recordings", metavar="DIR", help="output directory (default recordings/)")
    parser.add_argument("--no-record", action="store_true", help="do not record the run to MCAP")
    add_split_options(parser)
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
    add_namespace_option(parser, "run the rig under this ROS namespace: its topics, action and services under "
                                 "/NAME/, its simulated clock on /NAME/clock, its /diagnostics statuses named "
                                 "NAME/...; another rig on the same ROS_DOMAIN_ID is never heard (default: none)")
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
    namespace: str = ""                  # the rig's ROS namespace ("" = none; rig_namespace.check_namespace)
    max_bag_size: int = 0                # B per recording file (0: no split by size)
    max_bag_duration: float = 0.0        # s of log time (wall) per recording file (0: no split by duration)


def run(args):
    if args.foxglove is not None and not 0 < args.foxglove <= 65535:
        raise CommandError(f"--foxglove = {args.foxglove}; the port must be in [1, 65535]", exit_code=2)
    options = RunUpOptions(config=args.config, overrides=list(args.overrides), damper=args.damper,
                           start=args.start, end=args.end, rate=args.rate, dwell=args.dwell,
                           real_time_factor=args.real_time_factor, output=args.output,
                           record=not args.no_record, views=not args.no_views, serve=args.serve, port=args.port,
                           report=not args.no_report, foxglove=args.foxglove, faults=list(args.faults),
                           progress=sys.stderr.isatty() and not args.json, namespace=args.namespace or "",
                           max_bag_size=args.max_bag_size, max_bag_duration=args.max_bag_duration)
    return RunUpPrintout(execute(options))


@dataclass(frozen=True)
class RunUpPrintout:
    """What the command prints of a report: :func:`~ersfd_rig.views.report.run_up_text`, or its
    JSON (the report's ``to_dict``), and its exit code."""

    report: "RunUpReport"

    @property
    def exit_code(self) -> int:
        return self.report.exit_code

    def to_dict(self) -> dict:
        return self.report.to_dict()

    def format_text(self) -> str:
        from ersfd_rig.views.report import run_up_text   # lazy: scipy behind it (commands' --help stays fast)

        return run_up_text(self.report)


def _warn(text: str) -> None:
    print(f"ersfd-rig run-up: warning: {text}", file=sys.stderr)


# --- the run -----------------------------------------------------------------------------------

def goal_for(options: RunUpOptions, w1: float):
    """The RunUp goal of the options (defaults from w1), or CommandError naming the bad value."""
    # lazy: the ROS side loads rclpy and the message types (commands' --help stays fast)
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
    # lazy: physics and analysis load numba and scipy (commands' --help stays fast)
    from ersfd_rig.analysis.run_summary import PP_UM_PER_M
    from ersfd_rig.physics.units import RPM_PER_RAD_S

    return (f"\r  {fb.speed:8.2f} rad/s ({fb.speed * RPM_PER_RAD_S:6.0f} rpm)  {100 * fb.progress:5.1f} %  "
            f"1X {fb.channel_name} {PP_UM_PER_M * fb.amplitude_1x:7.1f} um pk-pk   ")


def execute(options: RunUpOptions) -> "RunUpReport":
    """Run one run-up through the node set; write result.json; return the report."""
    split = split_parameters(options.max_bag_size, options.max_bag_duration)
    params = _rig_parameters(options)
    w1 = _first_critical(params)
    goal = goal_for(options, w1)
    run_dir = Path(options.output) / f"run_up_{datetime.now(timezone.utc):%Y_%m_%d-%H_%M_%S_%f}"
    views_path = run_dir / "run_up.rrd" if options.views else None
    nodes = _node_set(options, params, goal, run_dir, views_path, split)
    run = _drive(nodes, goal, options)
    report = _report(options, params, w1, goal, run, run_dir, views_path)
    exit_codes = run.exit_codes
    (run_dir / "result.json").write_text(json.dumps(_jsonable(report.to_dict(with_curve=True)), indent=1,
                                                    allow_nan=False))
    if any(code != 0 for code in exit_codes.values()):
        print(f"ersfd-rig run-up: warning: node exit codes {exit_codes}; logs in {run_dir / 'logs'}",
              file=sys.stderr)
    return report


def _rig_parameters(options: RunUpOptions):
    """The run's rig (file, --set, --damper), with every --fault spec checked against it."""
    # lazy: physics loads numba (commands' --help stays fast)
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
    # lazy: physics loads numba and scipy (commands' --help stays fast)
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.rotor import RotorModel

    return linear.first_critical_speed(RotorModel.from_parameters(params))


def heap_reserves(params, real_time_factor: float, simulator: dict | None = None) -> dict[str, int]:
    """Bytes [B] of heap the simulator, the analysis node and the recorder take at start (their
    ``heap_reserve``): :data:`SIMULATOR_HEAP_WINDOWS`, :data:`ANALYSIS_HEAP_WINDOWS` (with the
    blocks it holds for a curve restart) and :data:`RECORDER_HEAP_WINDOWS` windows of the longest
    probe blocks the simulator makes at ``real_time_factor`` (0: max pace), with the simulator
    parameters in ``simulator`` (``sample_rate``, ``block_duration``, ``max_block_factor``,
    ``window_blocks``, ``block_wall_period``; each absent one the simulator's default, and
    run-up's :data:`BLOCK_WALL_PERIOD`). A factor raised later, while the run goes, outgrows them."""
    from ersfd_rig.analysis.session import RECENT_BLOCKS, RECENT_SAMPLES   # lazy: numpy, numba
    from ersfd_rig.nodes.simulator import BLOCK_DURATION, MAX_BLOCK_FACTOR, SAMPLE_RATE   # lazy: rclpy

    given = simulator or {}
    duration = float(given.get("block_duration", BLOCK_DURATION))
    sizer = BlockSizer(samples_per_block(float(given.get("sample_rate", SAMPLE_RATE)), duration), duration,
                       int(given.get("max_block_factor", MAX_BLOCK_FACTOR)),
                       float(given.get("block_wall_period", BLOCK_WALL_PERIOD)))
    longest = sizer.longest(real_time_factor)   # the simulator's own rule for its block lengths
    channels = len(params.probe_channels()[0])
    window = window_bytes(int(given.get("window_blocks", DEFAULT_WINDOW_BLOCKS)), longest, channels)
    held = window_bytes(1, min(RECENT_BLOCKS * longest, RECENT_SAMPLES), channels)   # session.RecentBlocks' bound
    return {"simulator": int(SIMULATOR_HEAP_WINDOWS * window), "analysis": int(ANALYSIS_HEAP_WINDOWS * window + held),
            "recorder": int(RECORDER_HEAP_WINDOWS * window)}


def _node_set(options: RunUpOptions, params, goal, run_dir: Path, views_path: Path | None, split: dict):
    """The launcher's NodeSet of the run (not started): the nodes with this run's parameters."""
    lo, hi = sorted((goal.start_speed, goal.end_speed))
    extra = options.node_parameters
    heap = heap_reserves(params, float(options.real_time_factor), extra.get("simulator"))
    specs = rig_nodes(
        options.config, options.overrides, options.damper,
        simulator={"real_time_factor": float(options.real_time_factor), "faults": list(options.faults) or [""],
                   "block_wall_period": BLOCK_WALL_PERIOD, "heap_reserve": heap["simulator"],
                   "required_consumers": ["analysis"] + (["recorder"] if options.record else []),
                   **extra.get("simulator", {})},
        ramp_controller=extra.get("ramp_controller", {}),
        analysis={"theory_speed_min": max(lo, 1e-3), "theory_speed_max": max(hi, lo + 1e-3),
                  "rrd_path": str(views_path) if views_path else "", "rerun_serve": bool(options.serve),
                  "rerun_port": int(options.port), "heap_reserve": heap["analysis"], **extra.get("analysis", {})},
        recorder={"output": str(run_dir / "recording"), **split, "heap_reserve": heap["recorder"],
                  "custom_data": [f"{PARAMETERS_KEY}={yaml.safe_dump(params.to_dict(), sort_keys=False)}"],
                  **extra.get("recorder", {})} if options.record else None,
        bridge=None if options.foxglove is None else {"port": int(options.foxglove), **extra.get("foxglove_bridge", {})},
        namespace=_namespace(options))
    return NodeSet(specs, run_dir / "logs")


def _namespace(options: RunUpOptions) -> str:
    """The run's checked namespace; CommandError naming the rule if it is not a ROS namespace."""
    # lazy: the recording core's package loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording.rig_namespace import check_namespace

    try:
        return check_namespace(options.namespace, "--namespace")
    except ValueError as exc:
        raise CommandError(str(exc), exit_code=2) from None


def _drive(nodes, goal, options: RunUpOptions):
    """Start the nodes, run the goal through a RunUpClient, stop them: the :class:`_Run`."""
    # lazy: the ROS side loads rclpy; analysis numba and scipy (commands' --help stays fast)
    from ersfd_rig.analysis.run_up_result import pace_record
    from ersfd_rig.nodes.run_up_client import RunUpClient

    client = None
    try:
        nodes.start()
        client = RunUpClient(namespace=options.namespace)
        client.wait_until_ready(STARTUP_TIMEOUT, recorder=options.record, check=nodes.check)
        if options.foxglove is not None:
            print(f"foxglove live at ws://127.0.0.1:{options.foxglove} (Foxglove: Open connection, Foxglove WebSocket; "
                  f"layout docs/foxglove_layout.json)", file=sys.stderr)
        if options.serve:
            print(f"rerun views live at rerun+http://127.0.0.1:{options.port}/proxy "
                  f"(connect with: rerun --connect rerun+http://127.0.0.1:{options.port}/proxy)", file=sys.stderr)
        result, wall, achieved, failure = _run_goal(client, goal, nodes, options.progress)
        taken = 0   # the probe blocks the analysis node had taken when the goal ended (a complete run)
        if failure is None and options.record:
            failure, taken = _wait_for_recorder(client, nodes)
            result = result if failure is None else None
        curve = result.curve if result is not None else client.curve   # a node died: the last curve heard
        pace = pace_record(options.real_time_factor, achieved, dict(client.simulator_diagnostics))
        faults = list(client.faults)
    except NodeFailed as exc:   # before the run-up started: nothing to report
        raise CommandError(str(exc)) from None
    except TimeoutError as exc:
        raise CommandError(str(exc)) from None
    finally:
        try:
            if client is not None:
                client.close()
        finally:   # the nodes run in their own sessions: stop them even if closing the client fails
            exit_codes = nodes.stop()
    return _Run(result, curve, wall, achieved, failure, pace, exit_codes, taken, faults)


def _wait_for_recorder(client, nodes) -> tuple[NodeFailed | None, int]:
    """Before the nodes stop: wait until the recorder has written every probe block the analysis
    node had taken (it lags by up to the back-pressure window, and stopping the simulator lost the
    blocks still on their way to it). Returns (the NodeFailed if a node died, else None; those
    blocks, their next sequence, 0 after a failure). A warning if it takes too long: then the
    count is read again, never short of the blocks waited for."""
    try:
        return None, client.wait_until_caught_up("recorder", "analysis", RECORDER_CATCH_UP, nodes.check)
    except NodeFailed as exc:
        print(f"ersfd-rig run-up: error: {str(exc).splitlines()[0]} while the recorder caught up", file=sys.stderr)
        return exc, 0
    except TimeoutError as exc:
        print(f"ersfd-rig run-up: warning: {exc}; the recording may end before the curve's last blocks",
              file=sys.stderr)
        return None, client.consumers.get("analysis", 0)


@dataclass
class _Run:
    """What driving the node set gave: the RunUp.Result (None if a node died), the curve to report
    (with its block counts), the ramp's wall s, the achieved factor, the NodeFailed (or None), the
    pace, the nodes' exit codes, for a complete recorded run the probe blocks the analysis node
    had taken when the goal ended (the next sequence; 0 otherwise: a recording cut by a node's
    death ends where it does), and the injected faults' events."""

    result: object
    curve: object
    wall: float
    achieved: float
    failure: NodeFailed | None
    pace: dict
    exit_codes: dict
    analysis_taken: int = 0
    faults: list = field(default_factory=list)   # FaultEventSample the simulator announced, in order


def _report(options: RunUpOptions, params, w1: float, goal, run: _Run, run_dir: Path,
            views_path: Path | None) -> "RunUpReport":
    """The run's figures from the node's final curve and its theory (also for the report written
    from the recording) as a RunUpReport; after a node died, from the last curve heard."""
    # lazy: analysis loads numba and scipy (commands' --help stays fast)
    from ersfd_rig.analysis.run_up_result import (RunUpReport, curve_dict, differs_from_node, live_summary,
                                                 ramp_direction, result_json_fields, run_up_summary_record)

    if run.failure is not None:
        recordings = _partial_recordings(run_dir / "recording") if options.record else []
        success = False
        message = f"node {run.failure.node} died (exit code {run.failure.exit_code}) during the run-up"
    else:
        recordings = list(run.result.recording_paths)
        success, message = run.result.success, run.result.message
    min_prominence = options.node_parameters.get("analysis", {}).get("min_prominence")
    live, theory, run_summary = live_summary(run.curve, params, w1, min_prominence, warn=_warn)
    if differs_from_node(run.curve, live):
        _warn("the critical speeds recomputed from the node's curve differ from the node's own; the summary "
              "uses the recomputed ones")
    report_dir = None
    if options.report and recordings:
        report_dir = _write_report(recordings[0], run_dir / "report", theory, options.progress, options.namespace)
    record = run_up_summary_record(run_summary, params, theory, run.faults,
                                   run.curve.blocks_paused,
                                   ramp_direction(goal.start_speed, goal.end_speed))
    summary = result_json_fields(run_summary, params, theory)
    if recordings:
        summary["blocks"]["recording"] = recorded_blocks(recordings[0], run.analysis_taken)
    return RunUpReport(success=success, message=message, damper=params.damper.type, w1=w1,
                       goal=dict(start_speed=goal.start_speed, end_speed=goal.end_speed,
                                 ramp_rate=goal.ramp_rate, dwell=goal.dwell, record=goal.record,
                                 real_time_factor=options.real_time_factor),
                       real_time_factor=run.achieved, wall_time=run.wall, pace=run.pace, output_dir=str(run_dir),
                       recording_paths=recordings, exit_codes=run.exit_codes,
                       failed_node=None if run.failure is None else run.failure.node,
                       views_path=str(views_path) if views_path and views_path.exists() else None,
                       report_path=str(report_dir / "report.md") if report_dir else None,
                       curve=curve_dict(run.curve), summary=record, **summary)


def _write_report(recording: str, out: Path, theory, progress: bool, namespace: str = "") -> Path | None:
    """The run's report (figures, report.md/.html) from its recording, as ``ersfd-rig report`` makes
    it, with the run's ``theory`` (the node's TheoryCurves; None: the report solves one)."""
    # lazy: analysis loads numba and scipy, the report matplotlib (commands' --help stays fast)
    from ersfd_rig.analysis.offline import analyze_recording
    from ersfd_rig.commands.report import write_report

    try:
        with progress_bar("analyze", quiet=not progress) as bar:
            analysis = analyze_recording(recording, theory_result=theory, progress=bar, namespace=namespace)
        write_report(analysis, out, quiet=not progress)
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
        raise CommandError(f"the ramp controller rejected the goal: {client.rejection or 'no reason given'}")
    started = time.monotonic()
    sim_started = client.sim_time()
    failure = None
    try:
        try:
            client.wait_for(client.is_task_complete, math.inf, "the run-up result", nodes.check)
        except KeyboardInterrupt:
            print("\ncancelling the run-up (speed held) ...", file=sys.stderr)
            client.cancel()
            client.wait_for(client.is_task_complete, 60.0, "the cancelled run-up's partial result", nodes.check)
    except NodeFailed as exc:   # NodeSet.check, every POLL_PERIOD: named at once, before the others stop
        failure = exc
        print(f"\nersfd-rig run-up: error: {str(exc).splitlines()[0]} during the run-up; stopping the other "
              f"nodes; the result will be the partial one", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    wall = time.monotonic() - started
    achieved = (client.sim_time() - sim_started) / wall if wall > 0 else 0.0
    return (client.get_result() if failure is None else None), wall, achieved, failure


def _partial_recordings(bag_dir: Path) -> list[str]:
    """The recording of a run whose node set failed: the bag directory if whole, else each cut
    file rewritten whole beside it (``recover``), so ``info``, ``analyze`` and ``report`` read it."""
    # lazy: the recording core loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording import BagReader, RecordingError
    from ersfd_rig.recording.recover import recover_file

    try:
        reader = BagReader(bag_dir)
    except RecordingError as exc:
        print(f"ersfd-rig run-up: warning: no readable recording: {exc}", file=sys.stderr)
        return []
    if reader.complete and not reader.corrupt_chunks:
        return [str(bag_dir)]
    out = []
    for file in reader.files:
        target = bag_dir.parent / f"{bag_dir.name}_{file.path.stem}.recovered.mcap"
        report = recover_file(file.path, target)
        print(f"ersfd-rig run-up: the recording was cut; recovered {report.messages_kept} messages to {target}",
              file=sys.stderr)
        out.append(str(target))
    return out


def recorded_blocks(recording: str, used: int = 0) -> dict:
    """Probe blocks in the recording: count, first and last sequence, lost, corrupt chunks. Lost:
    the gaps, and at the end the blocks before sequence ``used`` (those the analysis node had
    taken when the goal ended) that the recording does not reach."""
    # lazy: the recording core loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording import BagReader
    from ersfd_rig.recording.message_types import PROBE_TYPE

    reader = BagReader(recording)
    topics = [t.name for t in reader.topics.values() if t.type == PROBE_TYPE]
    sequences = sorted(probe_sequence(m.data) for m in reader.messages(topics))
    gaps = sum(b - a - 1 for a, b in zip(sequences, sequences[1:]) if b > a + 1)
    missing_at_end = max(0, used - (sequences[-1] + 1 if sequences else 0))
    return dict(probe_blocks=len(sequences), first_sequence=sequences[0] if sequences else None,
                last_sequence=sequences[-1] if sequences else None, blocks_lost=gaps + missing_at_end,
                corrupt_chunks=len(reader.corrupt_chunks))
