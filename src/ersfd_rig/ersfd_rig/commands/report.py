"""``ersfd-rig report FILE [-o DIR]``: PNG figures and a Markdown/HTML summary of a recorded run.

The numbers come from the same :func:`ersfd_rig.analysis.offline.analyze_recording` summary that
``ersfd-rig analyze --json`` prints, so report and JSON agree.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ersfd_rig.commands.analyze import add_analysis_options, analyze
from ersfd_rig.commands.common import _jsonable
from ersfd_rig.commands.progress import Progress


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "report", help="figures (PNG) and a Markdown/HTML summary of a recorded run",
        description="Write the run-up report of a recording: Bode with theory, polar, orbits, cascade, "
                    "waveforms, forces, eccentricity/contact figures and report.md / report.html.")
    add_analysis_options(parser)
    parser.add_argument("-o", "--output", metavar="DIR", default=None,
                        help="output directory (default: FILE without suffix + '_report')")
    parser.set_defaults(func=run)


@dataclass(frozen=True)
class ReportResult:
    directory: Path
    markdown: Path
    html: Path
    summary_json: Path
    figures: dict

    def to_dict(self) -> dict:
        return {"directory": str(self.directory), "markdown": str(self.markdown), "html": str(self.html),
                "summary_json": str(self.summary_json), "figures": {k: str(v) for k, v in self.figures.items()}}

    def format_text(self) -> str:
        return "\n".join([f"report: {self.markdown}", f"        {self.html}"]
                         + [f"figure: {p}" for p in self.figures.values()])


def default_directory(path: Path) -> Path:
    path = Path(path)
    return path.parent / f"{path.stem if path.suffix == '.mcap' else path.name}_report"


def run(args) -> ReportResult:
    out = Path(args.output) if args.output else default_directory(Path(args.path))
    return write_report(analyze(args, rrd=False).analysis, out, quiet=args.json)


def write_report(analysis, out: Path, quiet: bool = False) -> ReportResult:
    """Figures, report.md, report.html and summary.json of an :class:`~ersfd_rig.analysis.offline.OfflineAnalysis`."""
    # lazy: the figures load matplotlib, the report scipy (commands' --help stays fast)
    from ersfd_rig.views.figures import write_figures
    from ersfd_rig.views.report import summary_html, summary_markdown

    summary = analysis.summary()
    with Progress("figures", quiet=quiet) as bar:
        figures = write_figures(analysis, out, progress=bar)
    md, page, js = out / "report.md", out / "report.html", out / "summary.json"
    md.write_text(summary_markdown(summary, figures))
    page.write_text(summary_html(summary, figures))
    js.write_text(json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n")
    return ReportResult(out, md, page, js, figures)
