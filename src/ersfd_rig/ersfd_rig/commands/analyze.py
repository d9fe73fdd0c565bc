"""``ersfd-rig analyze FILE``: a recorded run's amplitude-frequency curve and run-up summary, offline.

No ROS graph: the recording is decoded and fed to the same RunUpAnalyzer the analysis node
uses (:mod:`ersfd_rig.analysis.offline`), so the curve equals the live one. Writes the Rerun views to a
``.rrd`` beside the recording unless ``--rrd``/``--no-rrd`` say otherwise.
"""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag, add_rig_options, load_rig


def add_analysis_options(parser) -> None:
    """Options shared by ``analyze`` and ``report``."""
    parser.add_argument("path", metavar="FILE", help=".mcap recording or rosbag2 bag directory")
    add_rig_options(parser)
    parser.add_argument("--theory-points", type=int, default=None, metavar="N",
                        help="speeds of the theory curve, >= 2 (default 121)")
    parser.add_argument("--no-theory", action="store_true", help="skip the harmonic-balance theory curve")
    add_json_flag(parser)


def analyze(args, rrd, live: bool = False):
    """Run the offline analysis for ``args``; RecordingError becomes a CommandError."""
    from ersfd_rig.analysis.offline import DEFAULT_THEORY_POINTS, analyze_recording
    from ersfd_rig.recording.errors import RecordingError

    try:
        return analyze_recording(
            args.path, load_rig(args), rrd=rrd, theory=not args.no_theory,
            theory_points=DEFAULT_THEORY_POINTS if args.theory_points is None else args.theory_points,
            quiet=args.json, spawn=live and args.spawn, serve=live and args.serve, port=getattr(args, "port", 9876))
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "analyze", help="recompute a recorded run's Bode curve, critical speeds and summary (offline)",
        description="Analyze a recorded run without a ROS graph: order-tracked 1X/2X Bode curves, API 684 "
                    "critical speeds, amplification factors and separation margins, measured vs theory, "
                    "contact events. Writes the Rerun views (.rrd) beside the recording.")
    add_analysis_options(parser)
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--rrd", metavar="OUT", default=None, help="write the Rerun recording here "
                     "(default: FILE with .rrd)")
    out.add_argument("--no-rrd", action="store_true", help="write no .rrd")
    live = parser.add_mutually_exclusive_group()
    live.add_argument("--spawn", action="store_true", help="also show the views in a native Rerun viewer")
    live.add_argument("--serve", action="store_true",
                      help="also serve the views over gRPC on 127.0.0.1 (prints the address)")
    parser.add_argument("--port", type=int, default=9876, help="viewer / server port (default 9876)")
    parser.set_defaults(func=run)


def run(args):
    import sys
    import time

    rrd = False if args.no_rrd else (args.rrd or True)
    result = analyze(args, rrd, live=True)
    if result.views is not None:  # --serve: keep the loopback server up until Ctrl-C
        print(result.format_text() if not args.json else "", file=sys.stderr)
        print(f"serving the views: rerun {result.views.address}  (Ctrl-C to stop)", file=sys.stderr, flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            result.views.close()
    elif args.spawn and not args.json:
        print("views sent to the spawned Rerun viewer", file=sys.stderr)
    return result
