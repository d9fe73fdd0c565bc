"""Polar plots of a balancing job (matplotlib, Agg): per balance speed, one polar axis per probe
channel with the 1X vectors [um] as arrows from the origin: the original (reference run), each
trial run, and, for the last correction, the predicted and the measured residual. Angles as
the rig measures them (rotor-fixed, with rotation from the keyphasor mark)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLES = {"original": ("black", "-"), "predicted": ("tab:blue", "--"), "measured": ("tab:red", "-")}
TRIAL_COLOURS = ("tab:green", "tab:orange", "tab:purple", "tab:brown")


def polar_figures(out: Path, speeds, channels, vectors: dict) -> list[Path]:
    """Write ``balance_<speed>.png`` per speed; ``vectors``: label -> (M,) complex [um], points
    ordered speed-major (for each speed, each channel). Returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths, n = [], len(channels)
    for i, w in enumerate(speeds):
        cols = min(n, 3)
        rows = int(np.ceil(n / cols))
        fig, axes = plt.subplots(rows, cols, subplot_kw=dict(projection="polar"), figsize=(4 * cols, 4 * rows),
                                 squeeze=False)
        for c, name in enumerate(channels):
            ax = axes[c // cols][c % cols]
            for k, (label, v) in enumerate(vectors.items()):
                z = v[i * n + c]
                colour, style = STYLES.get(label, (TRIAL_COLOURS[k % len(TRIAL_COLOURS)], ":"))
                ax.annotate("", xy=(np.angle(z), abs(z)), xytext=(0, 0),
                            arrowprops=dict(arrowstyle="->", color=colour, linestyle=style, lw=1.5))
                ax.plot([np.angle(z)], [abs(z)], "o", color=colour, ms=3, label=label if c == 0 else None)
            top = max(abs(v[i * n + c]) for v in vectors.values())
            ax.set_rlim(0, top * 1.1 if top > 0 else 1.0)
            ax.set_title(f"{name}", fontsize=9)
        for c in range(n, rows * cols):
            axes[c // cols][c % cols].set_visible(False)
        fig.suptitle(f"1X vectors [um] at {w:g} rad/s")
        fig.tight_layout(rect=(0, 0.06, 1, 0.95))
        fig.legend(loc="lower center", ncol=len(vectors), fontsize=8)
        path = out / f"balance_{w:g}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
