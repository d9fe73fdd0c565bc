"""The run report: a readable summary (terminal text, Markdown, HTML) of a run's summary record.

Every number printed here comes from the summary dict
(:func:`~ersfd_rig.analysis.run_summary.summary_record`) that ``ersfd-rig analyze --json`` prints
under ``summary``, so the report and the JSON agree by construction; ``summary_text`` is the one
text formatter of ``analyze``, ``report`` and ``run-up`` (``run_up_text`` wraps it with the run's
goal, pace and outputs). Units: speeds rpm, rad/s
and Omega_1 = w / w1 (the paper's speed ratio); amplitudes um peak-to-peak; margins percent.
"""
from __future__ import annotations

import html
from pathlib import Path

from ersfd_rig.analysis.curve_features import rad_s_to_rpm


def _num(value, fmt: str, none: str = "n/a") -> str:
    return none if value is None else format(value, fmt)


def _critical_rows(summary: dict) -> list[list[str]]:
    rows = []
    for c in summary["critical_speeds"]:
        margin = c["separation_margin_percent"]
        verdict = {True: "pass", False: "FAIL", None: "n/a"}[c["margin_passes"]]
        rows.append([c["direction"], c["channel"], f"{c['speed_rpm']:.0f}", f"{c['speed_rad_s']:.2f}",
                     _num(c["omega_1"], ".4f"), f"{c['peak_amplitude_pp_um']:.1f}", _num(c["amplification_factor"], ".2f"),
                     "n/a" if margin is None else f"{margin:.1f} ({c['separation_position']})",
                     _num(c["required_margin_percent"], ".1f"), verdict])
    return rows


CRITICAL_HEADER = ["direction", "channel", "rpm", "rad/s", "Omega_1", "1X pk-pk [um]", "AF",
                   "SM [%]", "SM required [%]", "API 684"]
PEAK_HEADER = ["channel", "rpm", "Omega_1", "1X pk-pk [um]", "theory rpm", "theory Omega_1",
               "theory pk-pk [um]", "measured - theory [%]"]


def _peak_rows(summary: dict) -> list[list[str]]:
    rows = []
    for p in summary["peaks"]:
        ts = p["theory_speed_rad_s"]
        rows.append([p["channel"], f"{p['speed_rpm']:.0f}", _num(p["omega_1"], ".4f"), f"{p['amplitude_pp_um']:.1f}",
                     "n/a" if ts is None else f"{float(rad_s_to_rpm(ts)):.0f}", _num(p["theory_omega_1"], ".4f"),
                     _num(p["theory_amplitude_pp_um"], ".1f"), _num(p["amplitude_error_percent"], "+.1f")])
    return rows


def _model_facts(summary: dict) -> list[str]:
    """The rig model's lines: damper, where the parameters came from and w1, or what is missing."""
    if summary.get("rig_model_missing"):
        return [summary["rig_model_missing"] + " (a machine the rig does not model: the recording carries "
                "no rig parameters; --config FILE gives a model)"]
    return [f"damper: {summary['damper_type']}; rig parameters from the {summary['parameters_from']}",
            f"w1 = {summary['w1_rad_s']:.2f} rad/s = {summary['w1_rpm']:.0f} rpm (first forward critical, no film)"]


def _facts(summary: dict) -> list[str]:
    c = summary["contacts"]
    op = summary["operating_range_rad_s"]
    span = summary["speed_range_rad_s"]
    source = summary["source"]
    lines = [
        ("curve: the live analysis node's" if source is None else f"recording: {source}")
        + ("" if summary["complete_file"] else " (cut short, read up to the cut)"),
        *_model_facts(summary),
        "measured speeds: " + ("none" if span is None else f"{span[0]:.1f} .. {span[1]:.1f} rad/s")
        + f"; directions: {_directions(summary)}",
        "operating range: " + ("not set" if op is None else f"{op[0]:.1f} .. {op[1]:.1f} rad/s")
        + ("" if "no_separation_margins" not in summary else f" ({summary['no_separation_margins']}: "
           "no separation margins)"),
        f"revolutions analysed: {summary['revolutions']}; blocks {summary['blocks_received']}, lost {summary['blocks_lost']}",
    ]
    if c is not None:
        lines.append(
            f"contact: {c['events']} rub event(s), {c['rub_samples']} of {c['samples']} force samples in rub"
            + ("" if c["first_event_time_s"] is None else f", first at t = {c['first_event_time_s']:.3f} s")
            + ("" if c["max_eccentricity_ratio"] is None else f"; max e/c = {c['max_eccentricity_ratio']:.3f}"))
    for chunk in summary.get("corrupt_chunks", ()):
        lines.append("corrupt, skipped: " + chunk["description"])
    if c is not None and c["samples"]:
        lines.append("ring state (fraction of samples): "
                     + ", ".join(f"{k} {v:.2f}" for k, v in c["state_fractions"].items()))
    for f in summary.get("faults", []):
        lines.append(f"{'fault' if f['active'] else 'fault ended'} at t = {f['t_s']:.3f} s, "
                     f"{f['speed_rad_s']:.2f} rad/s: {f['description']} ({f['spec']})")
    if summary.get("keyphasor_lost_blocks"):
        lines.append(f"keyphasor lost for {summary['keyphasor_lost_blocks']} probe blocks: the 1X curve "
                     "paused there (no shaft-angle reference)")
    return lines


def _peak_title(summary: dict) -> str:
    """The report's heading of the peak table (no theory to compare with without a rig model)."""
    return "Peak 1X response (no rig model: no theory)" if summary.get("rig_model_missing") else \
        "Peak 1X response, measured vs theory"


def _directions(summary: dict) -> str:
    """The ramp directions with a curve of their own, or what the one curve is."""
    if summary["directions"]:
        return ", ".join(summary["directions"])
    ramp = summary.get("ramp_direction")
    if ramp is not None:
        return f"one ({ramp}), the whole run's curve"
    return "none with a curve of its own"


def _text_table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return [fmt.format(*header)] + [fmt.format(*r) for r in rows]


def summary_text(summary: dict) -> str:
    """The terminal summary of a run (``ersfd-rig analyze``, ``run-up``)."""
    lines = _facts(summary) + ["", "critical speeds (API 684; 'both' = the analysis node's curve):"]
    crit = _critical_rows(summary)
    lines += _text_table(CRITICAL_HEADER, crit) if crit else ["  none found"]
    lines += ["", "peak 1X response per probe, measured vs theory (harmonic balance, slow run-up):"
              if not summary.get("rig_model_missing") else "peak 1X response per probe (no rig model: no theory):"]
    lines += _text_table(PEAK_HEADER, _peak_rows(summary))
    if summary.get("rrd"):
        lines += ["", f"rerun recording: {summary['rrd']}"]
    return "\n".join(lines)


def run_up_text(report) -> str:
    """The terminal text of ``ersfd-rig run-up``: the run (goal, pace), then its figures as
    ``analyze`` prints them (:func:`summary_text` of ``report.summary``), then the block counts and
    the outputs. ``report``: an :class:`~ersfd_rig.analysis.run_up_result.RunUpReport`."""
    g = report.goal
    status = f"run-up {'completed' if report.success else 'NOT completed'}"
    lines = [status if report.message == status else f"{status}: {report.message}",
             f"ramp {g['start_speed']:.2f} -> {g['end_speed']:.2f} rad/s at {g['ramp_rate']:g} rad/s^2, "
             f"real-time factor {report.real_time_factor:.1f} ({report.wall_time:.1f} s wall)",
             _pace_line(report.pace), summary_text(report.summary)]
    b = report.blocks
    lines.append(f"samples per channel: published {b['samples_published']}, received {b['samples_received']}, "
                 f"lost {b['samples_lost']} ({b['blocks_lost']} of {b['blocks_published']} blocks)")
    r = b.get("recording")
    if r is not None:
        corrupt = f", corrupt chunks {r['corrupt_chunks']}" if r["corrupt_chunks"] else ""
        lines.append(f"recording: {r['probe_blocks']} probe blocks (sequences {r['first_sequence']}.."
                     f"{r['last_sequence']}), lost {r['blocks_lost']}{corrupt}")
    lines.append(f"output: {report.output_dir}" + "".join(f"\nrecording: {p}" for p in report.recording_paths))
    if report.views_path:
        lines.append(f"rerun views: {report.views_path}  (open with: rerun {report.views_path})")
    if report.report_path:
        lines.append(f"report: {report.report_path}")
    return "\n".join(lines)


def _pace_line(p: dict) -> str:
    target = "max" if not p["target"] else f"<= {p['target']:g}"
    waits = ", ".join(f"{name} {w:.1f} s" for name, w in p["waited_s"].items()) or "none required"
    held = f"held back by {p['held_back_by']}" if p["held_back_by"] else "held back by nothing"
    return f"pace: real-time factor {target} asked, {p['achieved']:.1f} achieved; {held} (simulator waited: {waits})"


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(r) + " |" for r in rows])


def summary_markdown(summary: dict, figures: dict[str, Path]) -> str:
    """Markdown report: facts, critical speeds, peaks vs theory, then the figures (relative links)."""
    lines = ["# Run report", ""] + [f"- {f}" for f in _facts(summary)] + ["", "## Critical speeds", ""]
    crit = _critical_rows(summary)
    lines += _md_table(CRITICAL_HEADER, crit) if crit else ["None found."]
    lines += ["", f"## {_peak_title(summary)}", ""] + _md_table(PEAK_HEADER, _peak_rows(summary))
    lines += ["", "## Figures", ""]
    for title, path in figures.items():
        lines += [f"### {title}", "", f"![{title}]({path.name})", ""]
    return "\n".join(lines)


def summary_html(summary: dict, figures: dict[str, Path]) -> str:
    """The same report as a standalone HTML page."""
    def table(header, rows):
        head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
        return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"

    crit = _critical_rows(summary)
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>Run report</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}img{max-width:100%}</style></head><body>",
             "<h1>Run report</h1><ul>" + "".join(f"<li>{html.escape(f)}</li>" for f in _facts(summary)) + "</ul>",
             "<h2>Critical speeds</h2>", table(CRITICAL_HEADER, crit) if crit else "<p>None found.</p>",
             f"<h2>{html.escape(_peak_title(summary))}</h2>", table(PEAK_HEADER, _peak_rows(summary)),
             "<h2>Figures</h2>"]
    for title, path in figures.items():
        parts.append(f"<h3>{html.escape(title)}</h3><img src='{html.escape(path.name)}' alt='{html.escape(title)}'>")
    parts.append("</body></html>")
    return "\n".join(parts)
