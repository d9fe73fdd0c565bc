"""docs/paper-reproduction.md from the studies' JSON: the paper's claim, the rig's peaks, a verdict.

Every verdict is computed here from the numbers in the JSON (trends of the refined
harmonic-balance journal peaks over the varied value, the fig. 4 peak ratios and zeta1
searches), never typed: regenerate with ``ersfd-rig study report --output DIR --doc FILE``
(``study all`` writes it too). The same text functions print a study on the terminal.
"""
from __future__ import annotations

import json
from pathlib import Path

from ersfd_rig.campaign.studies import FIG5D_DYNAMIC

DOC_NAME = "paper-reproduction.md"
ORDER = ("fig4", "fig5a", "fig5b", "fig5c", "fig5d", "fig5e", "fig6a", "fig6b")
ABOUT_10 = (0.88, 0.92)   # an ERSFD/SFD peak ratio counted as "about 10 % lower" (10 +- 2 %)


def load_documents(directory) -> tuple[list, list]:
    """The study JSONs ``DIR/<study>/<study>.json`` present, in the paper's order."""
    directory = Path(directory)
    docs, paths = [], []
    for name in ORDER + ("custom",):
        path = directory / name / f"{name}.json"
        if path.exists():
            docs.append(json.loads(path.read_text()))
            paths.append(path)
    if not docs:
        raise ValueError(f"no study JSON under {directory} (expected {directory}/<study>/<study>.json); "
                         f"run ersfd-rig study all --output {directory}")
    return docs, paths


def _ok(doc) -> list:
    return [v for v in doc["variants"] if v.get("status") == "ok"]


def _peak(v) -> float:
    return v["hb"]["peak"]["journal"]["um_0pk"]


def trend(pairs) -> str:
    """'increasing', 'decreasing' or 'not monotonic' of y over x for (x, y) pairs (sorted by x)."""
    ys = [y for _, y in sorted(pairs)]
    d = [b - a for a, b in zip(ys, ys[1:])]
    if d and all(v > 0 for v in d):
        return "increasing"
    if d and all(v < 0 for v in d):
        return "decreasing"
    return "not monotonic"


def _monotone_span(pairs, sense: str, from_end: bool):
    """The x values of the longest run, from the low (or high) end, where y follows ``sense``."""
    pts = sorted(pairs, reverse=from_end)
    run = [pts[0]]
    for p in pts[1:]:
        ok = (p[1] > run[-1][1]) if (sense == "increasing") != from_end else (p[1] < run[-1][1])
        if not ok:
            break
        run.append(p)
    return [p[0] for p in run]


def _fmt(x) -> str:
    return f"{x:.4g}"


# --- verdicts --------------------------------------------------------------------------------

def _verdict_fig4(doc) -> str:
    by = {}
    for v in _ok(doc):
        by.setdefault(v["group"], {})["sfd" if v["label"].endswith("SFD") and "ERSFD" not in v["label"] else "ersfd"] = _peak(v)
    ratios = {g: p["ersfd"] / p["sfd"] for g, p in by.items() if {"sfd", "ersfd"} <= set(p)}
    parts = [f"mapping {g}: ERSFD/SFD peak {r:.3f}" for g, r in sorted(ratios.items())]
    found = {s["mapping"]: s for s in doc.get("searches", []) if s.get("status") == "ok"}
    zs = []
    for g, s in sorted(found.items()):
        if s.get("found"):
            zs.append(f"mapping {g} gives a 10 % lower peak at zeta1 = {s['zeta1']:.4g}")
        else:
            ev = s["evaluations"]
            zs.append(f"mapping {g} never reaches 10 % lower for zeta1 in [{ev[0]['zeta1']:g}, {ev[-1]['zeta1']:g}] "
                      f"(ratio {ev[0]['ratio']:.3f} .. {ev[-1]['ratio']:.3f})")
    lo, hi = ABOUT_10
    near = [g for g, r in ratios.items() if lo <= r <= hi]
    if near:
        head = f"**holds** at the base rig's support damping for mapping {', '.join(sorted(near))}"
    elif any(s.get("found") for s in found.values()):
        head = "**holds only for some damping**: no mapping gives about 10 % at the base rig's zeta1"
    else:
        head = "**does not hold** for any mapping or support damping searched"
    return f"{head} ({'; '.join(parts)}); " + "; ".join(zs) + "."


def _verdict_trend(doc, expect: str, what: str) -> str:
    pairs = [(v["value"], _peak(v)) for v in _ok(doc) if v.get("value") is not None]
    t = trend(pairs)
    if t == expect:
        return f"**holds**: the peak is {t} in {what} over the whole range."
    span = _monotone_span(pairs, expect, from_end=False)
    span_hi = _monotone_span(pairs, expect, from_end=True)
    best = span if len(span) >= len(span_hi) else span_hi
    if len(best) >= 2:
        return (f"**holds only for some range**: the peak is {expect} in {what} only for "
                f"{what} in [{_fmt(min(best))}, {_fmt(max(best))}]; over the whole range it is {t}.")
    return f"**does not hold**: the peak is {t} in {what} (the paper: {expect})."


def _verdict_fig5d(doc) -> str:
    """The paper's claim on its clearance-change model (group ""), then the dynamic ring's trend."""
    paper = dict(doc, variants=[v for v in doc["variants"] if v["group"] != FIG5D_DYNAMIC])
    text = _verdict_trend(paper, "increasing", "c")
    ring = [(v["value"], _peak(v)) for v in _ok(doc) if v["group"] == FIG5D_DYNAMIC]
    if ring:
        text += (f" With the dynamic ring (c > h00) the peak is {trend(ring)} in c: "
                 + ", ".join(f"{_fmt(p)} um at c = {_fmt(c)}" for c, p in sorted(ring)) + ".")
    return text


def _verdict_fig5a(doc) -> str:
    text = _verdict_trend(doc, "decreasing", "B")
    pk = {round(v["value"], 6): _peak(v) for v in _ok(doc)}
    if 0.0963 in pk and 0.08 in pk:
        rises = pk[0.0963] > pk[0.08]
        text += (f" The rise at B = 0.0963 {'is' if rises else 'is not'} reproduced "
                 f"({pk[0.08]:.4g} um at 0.08, {pk[0.0963]:.4g} um at 0.0963).")
    multi = [v for v in _ok(doc) if v["hb"]["max_roots"] > 1]
    text += (" Multiple steady amplitudes (jump region) appear for "
             + (", ".join(f"B = {_fmt(v['value'])}" for v in multi) if multi else "no B") + ".")
    return text


def _verdict_fig5c(doc) -> str:
    ok = _ok(doc)
    amp = trend([(v["value"], _peak(v)) for v in ok])
    spd = trend([(v["value"], v["hb"]["peak"]["journal"]["omega_1"]) for v in ok])
    if amp == "increasing" and spd == "increasing":
        return "**holds**: a larger unbalance gives a larger and later peak (amplitude and Omega_1 of the peak increasing)."
    return f"**does not hold** fully: the peak amplitude is {amp} and its speed {spd} in delta."


def _verdict_fig5e(doc) -> str:
    pairs = [(v["value"], _peak(v)) for v in _ok(doc)]
    t = trend(pairs)
    if t == "decreasing":
        return "**holds** with positive v_d = outflow: the peak falls as v_d grows."
    if t == "increasing":
        return ("**does not hold** with the sign convention of the corrected eq. 10-11 (positive v_d = outflow, "
                "lowering the film pressure): the peak grows with v_d. It holds for inflow, i.e. with the "
                "opposite of the printed sign of v_d (v_d < 0 lowers the peak).")
    return f"**holds only for some range**: the peak is {t} in v_d."


def _verdict_fig6a(doc) -> str:
    ok = _ok(doc)
    pairs = [v for v in ok if v["value"] is not None and v["value"] >= 1e7]   # the paper's magnitude
    if not pairs:
        return "**not computed**: no stiffness pair of the paper's magnitude finished."
    best = min(pairs, key=_peak)
    k = best["overrides"]["supports.stiffness"]
    smallest = abs(k[1] - 3e7) < 1 and abs(k[2] - 7e7) < 1
    head = ("**holds**" if smallest else "**does not hold**") + \
        f": among the pairs with k2 + k3 = 1e8 N/m the smallest peak is at {best['label']} ({_peak(best):.4g} um)"
    complexity = {v["label"]: v["hb"]["multi_root_speeds"] + len(v["hb"]["jumps"]) for v in ok}
    if not any(complexity.values()):
        tail = "no pair has multiple steady amplitudes or jumps, so the 'more complex forms' at (2e7, 8e7) are not reproduced"
    else:
        most = max(complexity, key=complexity.get)
        tail = f"the most complex response (speeds with several roots + jumps) is {most} ({complexity[most]})"
    table1 = [v for v in ok if v["value"] is not None and v["value"] < 1e7]
    t1 = f"; Table 1's (3e6, 6e6) gives {_peak(table1[0]):.4g} um" if table1 else ""
    return f"{head}{t1}; {tail}."


def _verdict_fig6b(doc) -> str:
    fixed = [(v["value"], _peak(v)) for v in _ok(doc) if v["group"] == "span fixed"]
    t = trend(fixed)
    head = "**holds**" if t == "decreasing" else ("**does not hold**" if t == "increasing" else "**holds only for some range**")
    free = {}
    for v in _ok(doc):
        if v["group"].startswith("span free"):
            free.setdefault(v["group"], []).append((v["value"], _peak(v)))
    extra = "; ".join(f"{g} (with Table 1): peak {trend(p + _table1(doc, g))}" for g, p in sorted(free.items()))
    return f"{head} with the span fixed: the peak is {t} as l1 grows (l3 = span - l1 shrinks); {extra}."


def _table1(doc, group) -> list:
    for v in _ok(doc):
        if v["group"] == "span fixed" and abs(v["value"] - 0.28) < 1e-9:
            return [(0.28 if group.endswith("l1") else 0.62, _peak(v))]
    return []


VERDICTS = {
    "fig4": _verdict_fig4,
    "fig5a": _verdict_fig5a,
    "fig5b": lambda d: _verdict_trend(d, "increasing", "U"),
    "fig5c": _verdict_fig5c,
    "fig5d": _verdict_fig5d,
    "fig5e": _verdict_fig5e,
    "fig6a": _verdict_fig6a,
    "fig6b": _verdict_fig6b,
}


def verdict(doc) -> str:
    name = doc["study"]["name"]
    if not _ok(doc):
        return "**not computed**: every variant failed."
    fn = VERDICTS.get(name)
    return fn(doc) if fn else ""


# --- text ----------------------------------------------------------------------------------

def _ratio_text(v) -> str:
    ru = v.get("runup")
    if not ru or not ru.get("ratio"):
        return "-"
    return f"{ru['ratio']['journal']:.4f}"


def table_rows(doc) -> list:
    rows = []
    for v in doc["variants"]:
        if v.get("status") != "ok":
            rows.append([v["label"], "failed: " + str(v.get("reason")), "", "", "", "", ""])
            continue
        j, d = v["hb"]["peak"]["journal"], v["hb"]["peak"]["disk"]
        rows.append([v["label"], f"{j['um_0pk']:.2f}", f"{j['um_pp']:.2f}", f"{j['omega_1']:.4f}",
                     f"{d['um_0pk']:.2f}", str(len(v["hb"]["jumps"])), _ratio_text(v)])
    return rows


HEADER = ("variant", "journal peak [um 0-pk]", "[um pk-pk]", "at Omega_1", "disk peak [um 0-pk]", "jumps",
          "run-up / HB peak")


def _runup_check(doc) -> str:
    ratios = [v["runup"]["ratio"]["journal"] for v in _ok(doc) if v.get("runup") and v["runup"].get("ratio")]
    if not ratios:
        return "no time-domain run-ups in this study's JSON"
    worst = max(ratios, key=lambda r: abs(r - 1.0))
    return (f"time-domain run-up against harmonic balance: journal peak ratio {min(ratios):.4f} .. "
            f"{max(ratios):.4f} (worst {100 * (worst - 1):+.2f} %)")


def study_text(doc) -> str:
    """The terminal summary of one study."""
    st = doc["study"]
    lines = [f"study {st['name']}: {st['figure'] + ': ' if st['figure'] else ''}{st['title']}"]
    if st["claim"]:
        lines.append(f"paper: {st['claim']}")
    lines.append(f"varied: {st['varied']}; speeds Omega_1 {st['omega_1_range'][0]:g}..{st['omega_1_range'][1]:g} "
                 f"of each variant's w1, {doc['options']['points']} points")
    lines += [f"choice: {c}" for c in st["choices"]]
    widths = [max(len(str(r[i])) for r in [HEADER] + table_rows(doc)) for i in range(len(HEADER))]
    for row in [HEADER] + table_rows(doc):
        lines.append("  ".join(str(c).ljust(w) for c, w in zip(row, widths)).rstrip())
    for s in doc.get("searches", []):
        if s.get("status") != "ok":
            lines.append(f"zeta1 search, mapping {s['mapping']}: failed: {s.get('reason')}")
        elif s.get("found"):
            lines.append(f"zeta1 search, mapping {s['mapping']}: ERSFD peak {s['target']:.2f} x SFD at "
                         f"zeta1 = {s['zeta1']:.4g} (SFD {s['at']['sfd_um_0pk']:.2f} um, ERSFD {s['at']['ersfd_um_0pk']:.2f} um)")
        else:
            ev = s["evaluations"]
            lines.append(f"zeta1 search, mapping {s['mapping']}: ratio {ev[0]['ratio']:.3f} at zeta1 = {ev[0]['zeta1']:g}, "
                         f"{ev[-1]['ratio']:.3f} at {ev[-1]['zeta1']:g}: {s['target']:.2f} not reached")
    lines.append(_runup_check(doc))
    v = verdict(doc)
    if v:
        lines.append("verdict: " + v.replace("**", ""))
    for f in doc.get("failed", []):
        lines.append(f"FAILED {f['label']} {f.get('overrides')}: {f['reason']}")
    lines.append(f"variants: {len(doc['variants'])} ({len(_ok(doc))} ok), computed {doc['computed']}, "
                 f"cached {doc['cached']}, {doc['seconds']:.1f} s on {doc['workers']} workers")
    return "\n".join(lines)


def markdown(docs) -> str:
    """The paper-reproduction document of the given study JSONs."""
    out = ["# Paper reproduction: the studies of section 4 (Figures 4-6)", "",
           "Generated by `ersfd-rig study all --output DIR` (or `ersfd-rig study report --output DIR --doc FILE`) "
           "from the studies' JSON; do not edit by hand. Verdicts are computed from the numbers "
           "(`ersfd_rig/campaign/reproduction.py`). Peaks are the refined harmonic-balance peaks of the run-up "
           "branch at the damper journal (and the disk); Omega_1 = w / w1 of each variant.", ""]
    for doc in docs:
        st = doc["study"]
        if st["name"] == "custom":
            continue
        o = doc["options"]
        out += [f"## {st['figure']}: {st['title']} (`ersfd-rig study {st['name']}`)", "",
                f"Paper: \"{st['claim']}\"", "",
                f"Varied: {st['varied']}; Omega_1 {st['omega_1_range'][0]:g} to {st['omega_1_range'][1]:g}, "
                f"{o['points']} speeds; run-ups {'on' if o['time_domain'] else 'off'}.", ""]
        out += [f"- {c}" for c in st["choices"]] + [""]
        out.append("| " + " | ".join(HEADER) + " |")
        out.append("|" + "---|" * len(HEADER))
        out += ["| " + " | ".join(r) + " |" for r in table_rows(doc)]
        out.append("")
        for s in doc.get("searches", []):
            if s.get("status") == "ok" and s.get("found"):
                out.append(f"- zeta1 for a {100 * (1 - s['target']):.0f} % lower ERSFD peak, mapping {s['mapping']}: "
                           f"**{s['zeta1']:.4g}** (SFD {s['at']['sfd_um_0pk']:.2f} um, ERSFD {s['at']['ersfd_um_0pk']:.2f} um)")
            elif s.get("status") == "ok":
                ev = s["evaluations"]
                out.append(f"- mapping {s['mapping']}: ratio {ev[0]['ratio']:.3f} (zeta1 {ev[0]['zeta1']:g}) to "
                           f"{ev[-1]['ratio']:.3f} (zeta1 {ev[-1]['zeta1']:g}): a 10 % lower peak is not reached")
        out += [f"- {_runup_check(doc)}", "", f"Verdict: {verdict(doc)}", "",
                f"![{st['name']}](studies/{st['name']}/{st['name']}.png)", ""]
    return "\n".join(out)


def write_markdown(path, docs) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(markdown(docs))
    return path
