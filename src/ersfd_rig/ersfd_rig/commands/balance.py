"""``ersfd-rig balance``: influence-coefficient balancing.

``balance solve FILE.yaml`` solves field data (a physical rig's reference and trial runs, or
its influence coefficients): see :mod:`ersfd_rig.analysis.balancing.field_data` for the schema.
``balance run`` balances the virtual rig: the procedure of
:mod:`ersfd_rig.analysis.balancing.procedure` over the node set
(:mod:`ersfd_rig.nodes.balancing_client`), or with ``--engine integrator`` on the batched
integrator without ROS. It writes ``<output>/balance_<UTC time>/``: ``result.json``,
``report.txt``, the polar plots ``balance_<speed>.png``, and (over ROS) ``recording/`` (every
run, its plane masses as fault events) and ``logs/``.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
from pathlib import Path


import yaml

from ersfd_rig.commands.common import CommandError, _jsonable, add_json_flag, add_namespace_option, add_rig_options

STARTUP_TIMEOUT = 90.0   # s (wall) for the nodes to come up
DEFAULT_REAL_TIME_FACTOR = 0.0   # as fast as the consumers allow: a balancing job is many dwells
RUN_UP_SETTLE = 2.0   # s (simulated) at a run-up's start speed: 5 time constants of Table 1's first mode

SOLVE_EPILOG = """\
The file (YAML; 1X vectors and masses as amplitude@phase_deg, e.g. "170@112"):
  method: least_squares | min_max
  keep_trial: false            # true: each trial mass stayed on for the later trial runs
  initial: ["170@112", "53@78"]           # 1X per measurement point (probe x speed)
  trials: [{mass: "1.15@0", response: ["235@94", "58@68"]}, ...]   # one per plane, in order
  influence: [["78.26@58", "18.26@140"], ...]  # instead of trials: rows points, columns planes
  max_mass: [3.4, 3.4]         # per-plane mass limits (both methods)
  weights: [1, 1]              # per-point weights (both methods)
  slow_roll: ["2@30", ...]     # slow-roll 1X per point, subtracted from every run
  split: [{plane: 1, hole_angles_deg: [0, 30, ...], weights: [0.5, 1.0]}]
  iso: {grade: 2.5, rotor_mass: 643, speed_rpm: 1767, unbalance_per_mass: 250}

The solver is convention-free: it uses consistent complex arithmetic, so with the phases and
the mass angles counted in one sense (both against rotation, as with the usual phase lag from
the keyphasor, or both with rotation) the corrections come out in that sense. Corrections are
relative to the initial rotor with the trial masses removed, in the trial masses' unit, angles
in [0, 360). The rig's own vectors (balance run) use one sense for both: phases and mass angles
in the rotor-fixed frame of unbalance.phase, counted in the direction of rotation from the
keyphasor mark.
"""


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "balance", help="influence-coefficient balancing: solve field data, or balance the rig",
        description="Influence-coefficient balancing: least squares or min-max corrections from a "
                    "reference run and trial runs.")
    sub = parser.add_subparsers(dest="balance_command", metavar="SUBCOMMAND")
    solve = sub.add_parser(
        "solve", help="corrections from field data (a YAML file of 1X vectors)",
        description="Corrections from a physical rig's 1X vectors: reference run, one trial run per "
                    "correction plane (or the influence coefficients), least squares or min-max.",
        epilog=SOLVE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    solve.add_argument("file", metavar="FILE.yaml", help="the balancing problem (schema below)")
    add_json_flag(solve)
    solve.set_defaults(func=run_solve)
    _register_run(sub)
    parser.set_defaults(func=lambda args: _missing(parser))


RUN_EPILOG = """\
Procedure: a reference run, one trial run per plane (trial removed before the next), the
influence coefficients per balance speed and probe channel from the 1X vectors (slow-roll
vector subtracted with --slow-roll), the correction, a verification run with it, the measured
residual beside the predicted one, and, for the nonlinear damper, more corrections with the
coefficients updated from the runs made (Broyden's secant update), until the largest 1X at the
balance speeds has fallen by --target-reduction, the residual unbalance meets --grade, a
correction does not lower the largest 1X, or --max-corrections were made.

Run-up (--run-up): every run (reference, trials, verifications) is a run-up over --from..--to
at --ramp-rate, the same for all, so the ramp lag is common to them; the balance speeds are the
critical speeds the run-up analysis finds on the MEASURED reference curve (peaks of different
channels within 5 % are one) and the top of operation.speed_range; each run's complex 1X is
interpolated at them on its own measured (order-tracked) 1X curve.
Dwell (--speeds): at each balance speed the 1X is read over windows of 10 revolutions after 1 s at speed,
until two successive windows agree within 0.5 % of the largest 1X (at most 30 s).
Trial mass without --trial: the one the rig's linear model says changes the largest reference
1X by 30 % (the field's 30 % rule), at 0 deg.
Angles (trial, corrections) are in the rotor-fixed frame of unbalance.phase, in the direction of
rotation from the keyphasor mark; masses as m r in kg m (the report adds g mm).
ISO 21940-11: U_per = 9549 G m / n [g mm] with the rotor mass and n the top of
operation.speed_range; two planes share it by the lever rule about the disk (0.3..0.7 each).
"""


def _register_run(sub) -> None:
    from ersfd_rig.commands.run_up import real_time_factor_arg

    run = sub.add_parser(
        "run", help="balance the virtual rig: reference, trial and verification runs over ROS 2",
        description="Influence-coefficient balancing of the virtual rig at fixed balance speeds, the "
                    "field procedure, aware of the squeeze film's nonlinearity.",
        epilog=RUN_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("--planes", required=True, metavar="P[,P...]",
                     help="correction planes: station names (disk, damper, support1..3) or axial positions z [m]")
    run.add_argument("--trial", metavar="MASS_RADIUS@ANGLE_DEG[,...]", default=None,
                     help="trial m r [kg m] @ angle [deg]: one for all planes or one per plane "
                          "(default: the 30 %% rule)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--speeds", metavar="W,...", default=None, help="balance speeds [rad/s]")
    where.add_argument("--run-up", action="store_true",
                       help="balance from run-ups: every run (reference, trials, verifications) is a run-up "
                            "over --from..--to at --ramp-rate; the balance speeds are the measured critical "
                            "speeds of the reference run-up and the top of operation.speed_range, each run's "
                            "1X interpolated there on its own measured curve")
    run.add_argument("--from", dest="start", type=float, default=None, metavar="W",
                     help="run-up start speed [rad/s] (--run-up; default 0.5 w1)")
    run.add_argument("--to", dest="end", type=float, default=None, metavar="W",
                     help="run-up end speed [rad/s] (--run-up; default the larger of 1.5 w1 and 1.05 x the top "
                          "of operation.speed_range)")
    run.add_argument("--grade", type=float, default=None, metavar="G",
                     help="ISO 21940-11 balance quality grade [mm/s] to reach (stops when met)")
    run.add_argument("--target-reduction", type=float, default=95.0, metavar="PCT",
                     help="stop when the largest 1X has fallen by this much [%%] (default 95)")
    run.add_argument("--max-corrections", type=int, default=3, metavar="N", help="at most N corrections (default 3)")
    run.add_argument("--method", choices=("least_squares", "min_max"), default="least_squares",
                     help="correction solver (default least_squares)")
    run.add_argument("--slow-roll", type=float, default=None, metavar="W",
                     help="slow-roll speed [rad/s]: its 1X is subtracted from every vector")
    add_rig_options(run)
    run.add_argument("--real-time-factor", type=real_time_factor_arg, default=DEFAULT_REAL_TIME_FACTOR,
                     metavar="R", help="pace bound of the simulator (default max: as fast as it can)")
    run.add_argument("--ramp-rate", type=float, default=5.0, metavar="A",
                     help="approach and ramp rate between speeds, and the run-ups' ramp rate (the same for "
                          "every run, so the ramp lag is common to all) [rad/s^2] (default 5)")
    run.add_argument("--engine", choices=("ros", "integrator"), default="ros",
                     help="ros: the node set over ROS 2 (default); integrator: the batched integrator, no ROS")
    run.add_argument("--no-record", action="store_true", help="do not record the runs (ros engine)")
    run.add_argument("--output", required=True, metavar="DIR", help="output directory")
    add_namespace_option(run, "run the rig under this ROS namespace (ros engine; default: none)")
    add_json_flag(run)
    run.set_defaults(func=run_balance)


def _missing(parser) -> int:
    parser.print_help(sys.stderr)
    return 2


def run_solve(args):
    from ersfd_rig.analysis.balancing.field_data import problem_from_mapping

    path = Path(args.file)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CommandError(f"cannot read {path}: {exc.strerror}", exit_code=2) from None
    except yaml.YAMLError as exc:
        raise CommandError(f"{path} is not valid YAML: {exc}", exit_code=2) from None
    try:
        return problem_from_mapping(data).solve()
    except ValueError as exc:
        raise CommandError(f"{path}: {exc}", exit_code=2) from None


def _plane(text: str):
    from ersfd_rig.physics.parameters import STATIONS

    t = text.strip()
    if t in STATIONS:
        return t
    try:
        z = float(t)
    except ValueError:
        raise CommandError(f"--planes: {t!r} is not a station ({', '.join(STATIONS)}) or an axial position z [m]",
                           exit_code=2) from None
    if not (math.isfinite(z) and -100.0 <= z <= 100.0):
        raise CommandError(f"--planes: z = {t} m is outside [-100, 100] m", exit_code=2)
    return z


def _speeds(text: str) -> list[float]:
    out = []
    for item in text.split(","):
        try:
            w = float(item)
        except ValueError:
            raise CommandError(f"--speeds: {item!r} is not a speed in rad/s", exit_code=2) from None
        if not (math.isfinite(w) and 0.0 < w <= 1e4):
            raise CommandError(f"--speeds: {item} rad/s is outside (0, 10000] rad/s", exit_code=2)
        out.append(w)
    return out


def _trials(text: str | None, n_planes: int):
    from ersfd_rig.analysis.balancing.notation import parse_vector

    if text is None:
        return None
    trials = [parse_vector(t, f"--trial[{i}]") for i, t in enumerate(text.split(","))]
    if len(trials) not in (1, n_planes):
        raise CommandError(f"--trial: give one trial for all planes or one per plane ({n_planes}), got {len(trials)}",
                           exit_code=2)
    if any(abs(t) == 0 or abs(t) > 10.0 for t in trials):
        raise CommandError("--trial: each trial m r must be in (0, 10] kg m", exit_code=2)
    return trials


def _run_up_span(args, params) -> tuple[float, float] | None:
    """(start, end) [rad/s] of every run-up of a --run-up session (None: dwell at --speeds)."""
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.rotor import RotorModel

    if not args.run_up:
        if args.start is not None or args.end is not None:
            raise CommandError("--from/--to need --run-up", exit_code=2)
        return None
    top = float(params.operation.speed_range[1])
    w1 = linear.first_critical_speed(RotorModel.from_parameters(params))
    start = 0.5 * w1 if args.start is None else args.start
    end = max(1.5 * w1, 1.05 * top) if args.end is None else args.end
    if not (math.isfinite(start) and math.isfinite(end) and 0.0 < start < end <= 1e4):
        raise CommandError(f"--from/--to = {start:g}..{end:g} rad/s must satisfy 0 < from < to <= 10000 rad/s",
                           exit_code=2)
    if not start < top <= end:
        raise CommandError(f"--from/--to = {start:g}..{end:g} rad/s must contain the top of operation.speed_range "
                           f"({top:g} rad/s), a balance speed of a run-up session", exit_code=2)
    return start, end


def _check_points(speeds, params, planes) -> None:
    if len(speeds) * len(params.probe_channels()[0]) < len(planes):
        raise CommandError(f"{len(planes)} planes need at least as many measurement points (speeds x channels)",
                           exit_code=2)


def _options(args, params):
    planes = [_plane(p) for p in args.planes.split(",")]
    if len({params.station_z(p) for p in planes}) != len(planes):
        raise CommandError(f"--planes: {args.planes} names one plane twice", exit_code=2)
    if not args.speeds and not args.run_up:
        raise CommandError("give the balance speeds: --speeds W,... or --run-up", exit_code=2)
    span = _run_up_span(args, params)
    speeds = _speeds(args.speeds) if args.speeds else None
    if speeds is not None:
        _check_points(speeds, params, planes)
    if not (0.0 < args.target_reduction <= 100.0):
        raise CommandError(f"--target-reduction = {args.target_reduction:g} % is outside (0, 100] %", exit_code=2)
    if args.grade is not None and not (math.isfinite(args.grade) and args.grade > 0):
        raise CommandError(f"--grade = {args.grade:g} mm/s must be > 0", exit_code=2)
    if not 1 <= args.max_corrections <= 10:
        raise CommandError(f"--max-corrections = {args.max_corrections} is outside [1, 10]", exit_code=2)
    low, high = (0.0, min(speeds)) if span is None else span
    if args.slow_roll is not None and not (math.isfinite(args.slow_roll) and low < args.slow_roll < high):
        where = "below the balance speeds" if span is None else "within the run-up"
        raise CommandError(f"--slow-roll = {args.slow_roll:g} rad/s must lie in ({low:g}, {high:g}) rad/s "
                           f"({where})", exit_code=2)
    if not (math.isfinite(args.ramp_rate) and 0 < args.ramp_rate <= 100):
        raise CommandError(f"--ramp-rate = {args.ramp_rate:g} rad/s^2 is outside (0, 100] rad/s^2", exit_code=2)
    return planes, speeds, span, dict(trials=_trials(args.trial, len(planes)), method=args.method,
                                slow_roll_speed=args.slow_roll, target_reduction=args.target_reduction,
                                grade=args.grade, max_corrections=args.max_corrections)


def run_balance(args):
    from datetime import datetime, timezone

    from ersfd_rig.commands.common import load_rig

    params = load_rig(args)
    planes, speeds, span, session = _options(args, params)
    if sys.stderr.isatty() and not args.json:
        session["on_run"] = lambda run: print(f"{run.label}: largest 1X {run.largest * 1e6:.3g} um", file=sys.stderr)
    run_dir = Path(args.output) / f"balance_{datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%S_%fZ')}"
    run_dir.mkdir(parents=True, exist_ok=True)
    if args.engine == "integrator":
        result = _simulated(params, planes, speeds, span, args.ramp_rate, session)
    else:
        result = _over_ros(args, params, planes, speeds, span, session, run_dir)
    return _write(result, run_dir)


def run_up_speeds(rig, params, planes) -> list[float]:
    """The balance speeds [rad/s] of a --run-up session, from ``rig``'s measured reference run-up."""
    from ersfd_rig.analysis.balancing.run_up_rig import balance_speeds

    try:
        speeds = balance_speeds(rig.reference(), float(params.operation.speed_range[1]))
    except ValueError as exc:
        raise CommandError(str(exc)) from None
    _check_points(speeds, params, planes)
    return speeds


def _simulated(params, planes, speeds, span, ramp_rate, session):
    from ersfd_rig.analysis.balancing.run_up_rig import RunUpRig, integrator_run_up
    from ersfd_rig.analysis.balancing.simulated_rig import SimulatedRig

    if span is None:
        rig = SimulatedRig(params)
    else:
        rig = RunUpRig(integrator_run_up(params, *span, ramp_rate), params.probe_channels()[0])
        speeds = run_up_speeds(rig, params, planes)
    return _session(rig, params, planes, speeds, session).run()


def _session(rig, params, planes, speeds, session):
    from ersfd_rig.analysis.balancing.procedure import BalancingSession, suggest_trial

    return BalancingSession(rig, planes, speeds, rotor_mass=params.rotor.mass,
                            service_speed=params.operation.speed_range[1],
                            plane_z=[params.station_z(p) for p in planes],
                            suggest=lambda plane, sp, ref: suggest_trial(params, plane, sp, ref,
                                                                         len(rig.channel_names)),
                            **session)


def _over_ros(args, params, planes, speeds, span, session, run_dir: Path):
    import yaml

    from ersfd_rig.recording.custom_data import PARAMETERS_KEY
    from ersfd_rig.ros.launcher import NodeFailed, NodeSet, rig_nodes

    record = not args.no_record
    specs = rig_nodes(args.config, args.overrides, "",
                      simulator={"real_time_factor": float(args.real_time_factor), "block_wall_period": 0.02,
                                 "required_consumers": ["analysis"] + (["recorder"] if record else [])},
                      # the dwell rule waits for the 1X to settle: the controller's own settle would add to it;
                      # a run-up starts from the settled start speed, as the integrator's does from its orbit
                      ramp_controller={"settle_time": 0.0 if span is None else RUN_UP_SETTLE},
                      analysis={"theory_speed_min": max(min(speeds or span) * 0.9, 1e-3),
                                "theory_speed_max": max(speeds or span) * 1.1},
                      recorder={"output": str(run_dir / "recording"),
                                "custom_data": [f"{PARAMETERS_KEY}={yaml.safe_dump(params.to_dict(), sort_keys=False)}"]}
                      if record else None, namespace=args.namespace or "")
    nodes = NodeSet(specs, run_dir / "logs")
    try:
        from ersfd_rig.nodes.balancing_client import BalancingClient

        # unwound in reverse: the client closes before its rig's nodes stop; stop is registered
        # before start so that nodes a failed start left running are stopped too
        with contextlib.ExitStack() as stack:
            stack.callback(nodes.stop)
            nodes.start()
            client = stack.enter_context(BalancingClient(
                params, planes, speeds, ramp_rate=args.ramp_rate, record=record, check=nodes.check,
                namespace=args.namespace or "", run_up=span, **session))
            client.wait_until_ready(STARTUP_TIMEOUT)
            if span is not None:
                _check_points(client.balance_speeds(), params, planes)
            return client.run()
    except (NodeFailed, TimeoutError, RuntimeError, ValueError) as exc:
        raise CommandError(str(exc).splitlines()[0]) from None


def _write(result, run_dir: Path):
    import json

    from ersfd_rig.views.balance_figures import polar_figures

    s = result.session
    um = 1e6
    vectors = {"original": s.runs[0].vectors * um}
    for k in range(len(s.planes)):
        vectors[f"trial {k + 1}"] = s.runs[1 + k].vectors * um
    vectors["predicted"] = s.iterations[-1].predicted * um
    vectors["measured"] = s.iterations[-1].measured * um
    figures = polar_figures(run_dir, s.speeds, list(s.rig.channel_names), vectors)
    data = result.to_dict()
    data["output"] = str(run_dir)
    data["figures"] = [str(p) for p in figures]
    (run_dir / "result.json").write_text(json.dumps(_jsonable(data), indent=2, allow_nan=False))
    (run_dir / "report.txt").write_text(result.format_text() + "\n")
    return _Report(data, result.format_text() + f"\noutput: {run_dir}")


class _Report:
    def __init__(self, data: dict, text: str):
        self.data, self.text = data, text

    def to_dict(self) -> dict:
        return self.data

    def format_text(self) -> str:
        return self.text
