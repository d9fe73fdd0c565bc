"""``ersfd-rig analyze FILE``: a recorded run's amplitude-frequency curve and run-up summary, offline.

No ROS graph: the recording is decoded and fed to the same RunUpAnalyzer the analysis node
uses (:mod:`ersfd_rig.analysis.offline`), so the curve equals the live one. Writes the Rerun views to a
``.rrd`` beside the recording unless ``--rrd``/``--no-rrd`` say otherwise.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ersfd_rig.commands.common import (CommandError, add_json_flag, add_namespace_option, add_rig_options, load_rig,
                                      progress_bar)


def add_analysis_options(parser) -> None:
    """Options shared by ``analyze`` and ``report``."""
    parser.add_argument("path", metavar="FILE", help=".mcap recording or rosbag2 bag directory")
    add_rig_options(parser)
    parser.add_argument("--theory-points", type=int, default=None, metavar="N",
                        help="speeds of the theory curve, >= 2 (default 121)")
    parser.add_argument("--no-theory", action="store_true", help="skip the harmonic-balance theory curve")
    add_namespace_option(parser, "the rig to analyze in a recording of several (its topics under /NAME/); "
                                 "default: the recording's only rig")
    add_json_flag(parser)


def analyze(args, rrd, live: bool = False) -> "AnalyzeResult":
    """Run the offline analysis for ``args``; RecordingError becomes a CommandError."""
    # lazy: analysis loads numba and scipy, the recording core mcap (commands' --help stays fast)
    from ersfd_rig.analysis.offline import DEFAULT_THEORY_POINTS
    from ersfd_rig.recording.errors import RecordingError

    try:
        with progress_bar("analyze", quiet=args.json) as progress:
            return AnalyzeResult(analyze_with_views(
                args.path, load_rig(args) if (args.config or args.overrides) else None, rrd=rrd,
                theory=not args.no_theory,
                theory_points=DEFAULT_THEORY_POINTS if args.theory_points is None else args.theory_points,
                progress=progress, spawn=live and args.spawn, serve=live and args.serve,
                port=getattr(args, "port", 9876), namespace=args.namespace))
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc


def analyze_with_views(path, params=None, *, rrd=True, spawn: bool = False, serve: bool = False,
                       port: int = 9876, **options):
    """:func:`~ersfd_rig.analysis.offline.analyze_recording` feeding the Rerun views.

    ``rrd``: the ``.rrd`` to write (True: beside the recording, False/None: none); ``spawn`` /
    ``serve`` / ``port``: live viewing (``RunUpViews.open``). With ``serve`` the views stay open
    in the result's ``views`` until the caller closes them; otherwise they are closed here.
    ``options``: the other keywords of ``analyze_recording``.
    """
    # lazy: analysis loads numba and scipy (commands' --help stays fast)
    from ersfd_rig.analysis.offline import analyze_recording, default_rrd

    out = default_rrd(path) if rrd is True else (Path(rrd) if rrd else None)
    opener = None
    if out is not None or spawn or serve:
        def opener():
            # lazy: rerun loads only when views are opened (not with --no-rrd, nor before a bad file fails)
            from ersfd_rig.views.rerun_views import RunUpViews

            return RunUpViews.open(out, spawn=spawn, serve=serve, port=port)
    analysis = analyze_recording(path, params, views=opener, rrd=out, **options)
    if analysis.views is not None and not serve:
        analysis.views.close()
        analysis.views = None
    return analysis


@dataclass
class AnalyzeResult:
    """What ``analyze`` prints: the analysis's ``to_dict`` (``--json``) or its summary as text."""

    analysis: object   # OfflineAnalysis

    def to_dict(self) -> dict:
        return self.analysis.to_dict()

    def format_text(self) -> str:
        from ersfd_rig.views.report import summary_text   # lazy: scipy behind it (--help stays fast)

        return summary_text(self.analysis.summary())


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
    rrd = False if args.no_rrd else (args.rrd or True)
    result = analyze(args, rrd, live=True)
    views = result.analysis.views
    if views is not None:  # --serve: keep the loopback server up until Ctrl-C
        print(result.format_text() if not args.json else "", file=sys.stderr)
        print(f"serving the views: rerun {views.address}  (Ctrl-C to stop)", file=sys.stderr, flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            views.close()
    elif args.spawn and not args.json:
        print("views sent to the spawned Rerun viewer", file=sys.stderr)
    return result
