"""One PNG per study in the paper's style: journal amplitude against Omega_1, one line per variant.

Theory (harmonic balance) solid: the run-up branch, with the run-down branch where it differs
(jump region) and the unstable roots as dots; the time-domain run-up dashed in the same colour.
Input is plain data (lists), so this module needs nothing from the physics.
"""
from __future__ import annotations

import threading
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

MAX_CURVES = 30   # a 10,000-variant sweep is read from its CSVs, not from one picture
_DRAWING = threading.Lock()   # matplotlib is not thread-safe (its mathtext parser fails when shared)


def study_figure(path, title: str, curves: list, *, ylabel: str = "journal amplitude [um 0-pk]") -> Path:
    """Write the figure. ``curves``: dicts with ``label`` and ``hb`` (columns omega_1, journal,
    stable, on_run_up, on_run_down as lists) and optionally ``runup`` (omega_1, journal).
    Callable from several threads (one figure drawn at a time, on a Figure of its own)."""
    with _DRAWING:
        return _draw(Path(path), title, curves, ylabel)


def _draw(path: Path, title: str, curves: list, ylabel: str) -> Path:
    shown = curves[:MAX_CURVES]
    if len(curves) > MAX_CURVES:
        title = f"{title} ({MAX_CURVES} of {len(curves)} variants shown)"
    fig = Figure(figsize=(7.0, 4.6), dpi=120)
    ax = fig.subplots()
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    if len(shown) > len(colors):   # more curves than the cycle: 20 distinct colours before any repeats
        colors = [matplotlib.colormaps["tab20"](k) for k in range(20)]
    for n, c in enumerate(shown):
        color = colors[n % len(colors)]
        hb = c.get("hb")
        if hb:
            for flag, style in (("on_run_up", "-"), ("on_run_down", "-")):
                pts = sorted((w, a) for w, a, f in zip(hb["omega_1"], hb["journal"], hb[flag]) if f)
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color=color, lw=1.4,
                            label=c["label"] if flag == "on_run_up" else None)
            unstable = [(w, a) for w, a, s in zip(hb["omega_1"], hb["journal"], hb["stable"]) if not s]
            if unstable:
                ax.plot([p[0] for p in unstable], [p[1] for p in unstable], ".", color=color, ms=2.5)
        ru = c.get("runup")
        if ru and ru["omega_1"]:
            ax.plot(ru["omega_1"], ru["journal"], "--", color=color, lw=1.0, alpha=0.9)
    ax.set_xlabel(r"$\Omega_1 = \omega / \omega_1$")
    ax.set_ylabel(ylabel)
    ax.set_title(title + "\n(harmonic balance solid, unstable roots dotted; run-up dashed)", fontsize=9)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=7, ncol=2, frameon=False)
    fig.tight_layout()
    fig.savefig(path)
    return path
