"""``ersfd-rig fleet``: run a fleet of rigs in one ROS graph, each under its namespace, along its
timeline (operating profile, wear, faults), and write the ground-truth log a monitoring system's
alarms are scored against.

``fleet FLEET.yaml`` runs the fleet the file describes (:mod:`ersfd_rig.fleet.schema`);
``fleet --rigs N`` runs N Table 1 rigs spread as built (schema.DEFAULT_SPREADS). The rigs'
processes come from :func:`~ersfd_rig.ros.fleet_launch.fleet_processes`: by default
(``--layout hosts``) one simulator host stepping all the part's rigs as one batch and one
analysis host, whatever the number of rigs (``--layout per-rig``: a simulator and an analysis
process per rig; rigs whose probe stations differ cannot share a simulator host and run so,
with a warning saying why). One
:class:`~ersfd_rig.nodes.fleet_client.FleetClient` plays every rig's
:class:`~ersfd_rig.fleet.driver.RigDriver` against the simulated time the rig reports (set-points
on its ``speed_setpoint``, faults and wear steps through its ``inject_fault``) until every rig
has reached ``--duration`` simulated seconds, then stops the nodes.

``<output>/fleet_<UTC time>[_partK_of_N]/``: ``ground_truth.jsonl`` (:mod:`ersfd_rig.fleet.ground_truth`:
the profile events this command caused when it caused them, each fault and wear step as the
rig's simulator announced it on ``fault_events`` (its time is the simulated time it acted), each change of a /diagnostics
status level of the rig, and a ``stop`` line per rig with its counts), ``rigs/NAME.yaml`` (each
rig's parameters at t = 0), ``recordings/NAME/`` (with --record) and ``logs/``.

``--part K/N`` runs the rigs i (0-based, in FLEET.yaml's order) with i mod N = K - 1: N hosts on
one ROS_DOMAIN_ID, each given the same file and seed, run the whole fleet once between them
(every rig's parameters and events are drawn from (seed, rig index) alone).
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ersfd_rig.commands.common import CommandError, add_json_flag, add_split_options, progress_bar, split_parameters
from ersfd_rig.commands.run_up import STARTUP_TIMEOUT, real_time_factor_arg

DEFAULT_REAL_TIME_FACTOR = 1.0
"""A fleet for monitoring software runs at the pace of the machines it stands for."""
LOOP_PERIOD = 0.02      # s (wall) between two passes over the rigs' timelines
RECORDER_CATCH_UP = 30.0  # s (wall) the recorders may take to write the blocks the analysis took
ANALYSIS_CATCH_UP = 30.0
"""s (wall) the analysis nodes may take, once each rig has run its duration, to take its blocks up to
there: a node started as an interpreter of its own takes its first block up to about a second
after its rig is up (first calls into numba and rclpy), longer than a short fleet's duration."""
DIAGNOSTICS_WAIT = 1.5  # s (wall): one diagnostics period and a margin, for each rig's final counts
RIG_STARTUP = 2.0
"""s (wall) the start may take per rig of the part beyond run-up's STARTUP_TIMEOUT: a host builds its
rigs' nodes one after the other, so the start grows with the number of rigs."""


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "fleet", help="run many rigs under namespaces with profiles, wear and faults, and log the ground truth",
        description="Run the rigs of FLEET.yaml (or --rigs N spread Table 1 rigs) on this ROS_DOMAIN_ID, each "
                    "under /NAME/, along its profile with wear and faults, and write ground_truth.jsonl "
                    "(simulated time, wall time, rig, event, values) for scoring monitoring alarms.")
    parser.add_argument("fleet_file", nargs="?", metavar="FLEET.yaml", help="the fleet (schema: README, Fleets)")
    parser.add_argument("--rigs", type=int, metavar="N", help="N Table 1 rigs with as-built spreads (no file)")
    parser.add_argument("--duration", type=float, metavar="S",
                        help="simulated seconds every rig runs (default: the file's duration, else 600)")
    parser.add_argument("--real-time-factor", type=real_time_factor_arg, default=DEFAULT_REAL_TIME_FACTOR,
                        metavar="R", help="at most R simulated s per wall s per rig; max (or 0) = as fast as "
                                          f"each rig's consumers allow (default {DEFAULT_REAL_TIME_FACTOR:g})")
    parser.add_argument("--record", action="store_true", help="record each rig to MCAP (recordings/NAME/)")
    add_split_options(parser)
    parser.add_argument("--foxglove", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                        help="serve every rig's topics to Foxglove on ws://127.0.0.1:PORT (default 8765)")
    parser.add_argument("--part", default="1/1", metavar="K/N",
                        help="run part K of N of the fleet (one host of N on one ROS domain; default 1/1)")
    parser.add_argument("--seed", type=int, default=None, metavar="S",
                        help="seed of the spreads and random faults (default: the file's, else 0)")
    parser.add_argument("--output", default="recordings", metavar="DIR",
                        help="output directory (default recordings/)")
    parser.add_argument("--layout", default="hosts", metavar="{hosts,per-rig}",
                        help="hosts (default): one simulator and one analysis process for all rigs of the part; "
                             "per-rig: both per rig")
    add_json_flag(parser)
    parser.set_defaults(func=run)


@dataclass
class FleetOptions:
    """What one fleet run does: times s (simulated), the pace 1 (0: max)."""

    fleet_file: str | None = None
    rigs: int | None = None
    duration: float | None = None
    real_time_factor: float = DEFAULT_REAL_TIME_FACTOR
    record: bool = False
    foxglove: int | None = None
    part: str = "1/1"
    seed: int | None = None
    output: str = "recordings"
    progress: bool = False   # a bar of the slowest rig's simulated time on stderr (a terminal only)
    layout: str = "hosts"    # ros.fleet_launch.LAYOUTS
    max_bag_size: int = 0            # B per recording file (0: no split by size)
    max_bag_duration: float = 0.0    # s of log time (wall) per recording file (0: no split by duration)


@dataclass(frozen=True)
class FleetResult:
    """``rigs``: per rig name, blocks_lost, real_time_factor, counts, ``start_time`` (wall s
    from the launch of the processes to the rig up) and ``first_block_time`` (wall s from the launch
    to its analysis node's first probe block taken; None: none taken); where the files are; the ``layout`` run."""

    rigs: list
    part: str
    duration: float
    output: str
    ground_truth: str
    events: int
    layout: str = "hosts"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def format_text(self) -> str:
        lines = [f"fleet part {self.part} ({self.layout}): {len(self.rigs)} rigs, {self.duration:g} s simulated; "
                 f"{self.events} events in {self.ground_truth}"]
        lines += [f"  {r['name']}: {r['sim_time']:.1f} s, real-time factor {r['real_time_factor']:.2f}, "
                  f"blocks lost {r['blocks_lost']}, faults {r['faults']}" for r in self.rigs]
        return "\n".join(lines)


def run(args):
    return execute(FleetOptions(args.fleet_file, args.rigs, args.duration, args.real_time_factor, args.record,
                                args.foxglove, args.part, args.seed, args.output, not args.json, args.layout,
                                args.max_bag_size, args.max_bag_duration))


def fleet_spec(options: FleetOptions):
    """The fleet of the options (FLEET.yaml or --rigs N, --seed), checked; CommandError otherwise."""
    from ersfd_rig.fleet.schema import DEFAULT_DURATION, fleet_of, load_fleet
    from ersfd_rig.ros.fleet_launch import LAYOUTS

    if (options.fleet_file is None) == (options.rigs is None):
        raise CommandError("give FLEET.yaml or --rigs N (one of them)", exit_code=2)
    if options.duration is not None and not (math.isfinite(options.duration) and 0.0 < options.duration <= 1e9):
        raise CommandError(f"--duration = {options.duration:g} s; allowed: (0, 1e9] s simulated", exit_code=2)
    if options.seed is not None and options.seed < 0:
        raise CommandError(f"--seed = {options.seed}; allowed: an integer >= 0", exit_code=2)
    if options.foxglove is not None and not 0 < options.foxglove <= 65535:
        raise CommandError(f"--foxglove = {options.foxglove}; the port must be in [1, 65535]", exit_code=2)
    if options.layout not in LAYOUTS:
        raise CommandError(f"--layout = {options.layout!r}; allowed: {', '.join(LAYOUTS)}", exit_code=2)
    if options.rigs is not None:
        spec = fleet_of(options.rigs, options.seed or 0, DEFAULT_DURATION)
    else:
        spec = load_fleet(options.fleet_file)
        if options.seed is not None:
            spec = dataclasses.replace(spec, seed=options.seed)
    return spec


def execute(options: FleetOptions) -> FleetResult:
    """Run the part of the fleet; write the ground-truth log; return the per-rig result."""
    from ersfd_rig.recording.custom_data import PARAMETERS_KEY
    from ersfd_rig.fleet.ground_truth import GroundTruthLog
    from ersfd_rig.fleet.scenario import fleet_timelines, parse_part

    spec = fleet_spec(options)
    k, n = parse_part(options.part)
    duration = spec.duration if options.duration is None else float(options.duration)
    timelines = fleet_timelines(spec, duration, (k, n))
    if not timelines:
        raise CommandError(f"--part {k}/{n}: no rig of the fleet's {len(spec.rigs)} falls in this part", exit_code=2)
    stamp = f"{datetime.now(timezone.utc):%Y_%m_%d-%H_%M_%S_%f}" + ("" if n == 1 else f"_part{k}_of_{n}")
    run_dir = Path(options.output) / f"fleet_{stamp}"
    nodes, layout = _processes(timelines, run_dir, PARAMETERS_KEY if options.record else None, options)
    log_path = run_dir / "ground_truth.jsonl"
    with GroundTruthLog(log_path) as log:
        rigs = _drive(nodes, timelines, duration, log, options, f"fleet_client_{k}_of_{n}")
        events = _count_lines(log_path)
    return FleetResult(rigs, f"{k}/{n}", duration, str(run_dir), str(log_path), events, layout)


def _processes(timelines, run_dir: Path, record: str | None, options: FleetOptions):
    """The rigs' NodeSet in ``options.layout`` and the layout it has: ``per-rig`` (with a
    warning naming the reason) where the rigs cannot share hosts."""
    from ersfd_rig.ros.fleet_launch import fleet_processes, host_refusal

    layout = options.layout
    refusal = host_refusal(timelines) if layout == "hosts" else None
    if refusal is not None:
        print(f"ersfd-rig fleet: warning: {refusal}: running one simulator and analysis process per rig",
              file=sys.stderr)
        layout = "per-rig"
    split = split_parameters(options.max_bag_size, options.max_bag_duration)
    return fleet_processes(timelines, run_dir, record, options.foxglove, layout, split), layout


def _count_lines(path: Path) -> int:
    with open(path, encoding="utf-8") as f:
        return sum(1 for line in f if line.strip())


def _drive(nodes, timelines, duration: float, log, options: FleetOptions, client_name: str) -> list[dict]:
    """Start the nodes, play every rig's timeline, stop them; the per-rig results."""
    from ersfd_rig.fleet.driver import RigDriver
    from ersfd_rig.nodes.fleet_client import FleetClient
    from ersfd_rig.ros.launcher import NodeFailed

    names = [t.name for t in timelines]
    launched = time.monotonic()
    try:
        with nodes, FleetClient(names, client_name) as client:   # the client closes before the nodes stop
            if options.foxglove is not None:
                print(f"foxglove live at ws://127.0.0.1:{options.foxglove}: every rig on this ROS domain",
                      file=sys.stderr)
            drivers = {t.name: RigDriver(t) for t in timelines}
            wear_values = {}   # (rig, spec) -> the parameters a wear step sets, until the rig says it acted
            with progress_bar("fleet (slowest rig, simulated s)", quiet=not options.progress) as progress:
                pace = _play(client, drivers, duration, log, nodes, options.real_time_factor, wear_values,
                             progress)
            targets = {}   # rig -> blocks its simulator had published by the end of its duration
            _wait(lambda: _analysed(client, {r: pace[r][3] for r in names if not client.stopped(r)}, targets),
                  ANALYSIS_CATCH_UP, "the analysis nodes to take the blocks of the duration", nodes)
            if options.record:
                _wait(lambda: all(client.caught_up(r, "recorder") for r in names), RECORDER_CATCH_UP,
                      "the recorders to write the blocks the analysis took", nodes)
            time.sleep(DIAGNOSTICS_WAIT)   # each analysis node's counts after its last block
            _log_heard(client, log, wear_values)
            return [{**_stop_line(client, log, name, pace[name]), "start_time": pace[name][2] - launched,
                     "first_block_time": _since(client.first_taken.get(name), launched)}
                    for name in names]
    except (NodeFailed, TimeoutError) as exc:
        raise CommandError(_failure(exc, nodes)) from None


def _analysed(client, ends: dict, targets: dict) -> bool:
    """Whether every rig's analysis node has taken each probe block its simulator published up to
    the rig's end (``ends``: rig -> simulated s). The count is the simulator's ``blocks_published``
    in its first status at or after the end (kept in ``targets``); the analysis has taken them
    all once its progress (the next sequence, blocks from 0) reaches it."""
    from ersfd_rig.recording.rig_namespace import status_name

    for rig, end in ends.items():
        if rig not in targets:
            status = client.diagnostics.get(status_name(rig, "simulator"), {})
            if float(status.get("sim_time_s", "-inf")) >= end and "blocks_published" in status:
                targets[rig] = int(status["blocks_published"])
    return all(rig in targets and client.consumers.get((rig, "analysis"), 0) >= targets[rig] for rig in ends)


def _since(when: float | None, launched: float) -> float | None:
    """wall s from the launch to ``when`` (time.monotonic); None: it never happened."""
    return None if when is None else when - launched


def _failure(exc, nodes) -> str:
    """The error's message; a dying host's also names the rigs it took down with it."""
    spec = next((p.spec for p in nodes.processes if p.name == getattr(exc, "node", None)), None)
    rigs = getattr(spec, "rigs", None)
    if not rigs:
        return str(exc)
    return f"{exc}\n(the {spec.kind} host of rigs {', '.join(rigs)}; every other process of the fleet was stopped)"


def _wait(condition, timeout: float, what: str, nodes) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        nodes.check()
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(LOOP_PERIOD)


def _play(client, drivers: dict, duration: float, log, nodes, real_time_factor: float, wear_values: dict,
          progress) -> dict:
    """Every rig along its timeline, from when it is up until it has run ``duration`` simulated
    s; per rig (simulated s, wall s) from its first step to its end, for its real-time factor, the
    wall clock (time.monotonic) of its first step and its own simulated time at its end.

    A rig's timeline is played from its take-over: the simulated time it has reached (at rest,
    at STARTUP_PACE) when the command first hears it is the timeline's origin, so a rig that comes
    up late has every segment, fault and wear step shifted by that much, never a ramp cut short by
    the hold planned after it. The log's times are the rig's own clock (origin + planned), as its
    messages are stamped."""
    from ersfd_rig.fleet.driver import Injection

    first, last = {}, {}
    startup = STARTUP_TIMEOUT + RIG_STARTUP * len(drivers)
    deadline = time.monotonic() + startup
    while len(last) < len(drivers):
        nodes.check()
        if len(first) < len(drivers) and time.monotonic() > deadline:
            late = ", ".join(sorted(set(drivers) - set(first)))
            raise TimeoutError(f"timed out after {startup:g} s waiting for the nodes of {late} to come up")
        for name, driver in drivers.items():
            if name in last or not (name in first or client.is_ready(name)):
                continue   # each rig starts its timeline as soon as it is up, not when the last one is
            t = client.sim_time(name)
            if name not in first:
                first[name] = (t, time.monotonic())
                client.set_pace(name, real_time_factor)   # from here on the rig runs at the fleet's pace
            if client.stopped(name):   # diverged or failed: its /diagnostics ERROR is in the log
                print(f"ersfd-rig fleet: warning: {name} stopped at {t:g} s: {client.states[name].message}",
                      file=sys.stderr)
                last[name] = (t, time.monotonic())
                continue
            origin = first[name][0]
            step = driver.step(min(t - origin, duration))
            for command in step.commands:
                if isinstance(command, Injection):
                    client.inject(name, command.spec)
                else:
                    client.set_speed(name, command.speed, command.acceleration)
            wear_specs = iter([c.spec for c in step.commands if isinstance(c, Injection) and c.event == "wear"])
            for when, event, values in step.events:
                if event == "wear":   # logged when the rig says it acted (its FaultEvent), with these values
                    wear_values[(name, next(wear_specs))] = values   # the driver sends one per wear event, in order
                else:
                    log.write(origin + when, name, event, values)
            if t - origin >= duration:
                last[name] = (t, time.monotonic())
        _log_heard(client, log, wear_values)
        progress(min(min((client.sim_time(r) or 0.0) - first.get(r, (0.0,))[0], duration) for r in drivers), duration)
        time.sleep(LOOP_PERIOD)
    return {name: (last[name][0] - first[name][0], last[name][1] - first[name][1], first[name][1], last[name][0])
            for name in drivers}


def _log_heard(client, log, wear_values: dict) -> None:
    """Writes what the rigs published; a wear step's line carries the parameters it set."""
    for heard in client.take():
        values = heard.values
        if heard.event == "wear":
            values = {**wear_values.pop((heard.rig, heard.values["spec"]), {}), **values}
        log.write(max(heard.time, 0.0), heard.rig, heard.event, values)


def _stop_line(client, log, name: str, pace: tuple) -> dict:
    """The rig's ``stop`` event and result: blocks lost (its analysis node's count), pace."""
    from ersfd_rig.recording.rig_namespace import status_name

    counts = client.diagnostics.get(status_name(name, "analysis"), {})
    sim, wall = pace[:2]
    t = client.sim_time(name) or 0.0
    values = {"sim_time": t, "blocks_received": int(counts.get("blocks_received", 0)),
              "blocks_lost": int(counts.get("blocks_lost", 0)),
              "real_time_factor": sim / wall if wall > 0 and sim > 0 else client.achieved_pace(name),
              "faults": client.fault_count(name)}
    log.write(t, name, "stop", values)
    return {"name": name, **values}
