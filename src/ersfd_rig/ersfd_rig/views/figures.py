"""PNG figures of a run (matplotlib, Agg backend): the report's version of the Rerun views.

``write_figures(analysis, out_dir)`` draws, from an :class:`~ersfd_rig.analysis.offline.OfflineAnalysis`:
Bode (1X amplitude um pk-pk and phase lag deg vs rpm, run-up / run-down / theory, critical
speeds marked) and polar plots per probe pair, orbits (unfiltered, 1X, keyphasor dot; the
damper clearance circle where the pair looks at the damper), the cascade (full spectrum vs
speed), waveforms, bearing forces, eccentricity ratio with ring contact and rub events, and the
ring's state sequence (fraction of time per contact state against speed) with the ring's orbit
beside the journal's (damper station, from the BearingForces samples; only when the ring left
suspension or moved: a run in suspension throughout has nothing to show there).
Returns {title: path}.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ersfd_rig.analysis.curve_features import rad_s_to_rpm  # noqa: E402
from ersfd_rig.analysis.samples import CONTACT_STATE_LABELS  # noqa: E402
from ersfd_rig.analysis.run_summary import DIRECTIONS, PP_UM_PER_M, UM_PER_M  # noqa: E402

DPI = 110
# measured: thick translucent lines; theory: thin black dashes drawn on top, so both stay visible
STYLE = {"run_up": dict(color="tab:blue", lw=3.0, alpha=0.55, label="measured run-up"),
         "run_down": dict(color="tab:red", lw=3.0, alpha=0.55, label="measured run-down")}
THEORY_STYLE = dict(color="black", lw=1.0, ls="--", zorder=5, label="theory (harmonic balance, slow run-up)")
MAX_ORBITS = 6


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _omega1_axis(ax, w1: float | None) -> None:
    """A top axis in Omega_1 = w / w1 over an rpm bottom axis (none without a rig model's w1)."""
    if w1 is None:
        return
    rpm_w1 = float(rad_s_to_rpm(w1))
    top = ax.secondary_xaxis("top", functions=(lambda r: r / rpm_w1, lambda o: o * rpm_w1))
    top.set_xlabel("Omega_1 = w / w1 [-]")


def bode_figure(analysis, pair, path: Path) -> Path:
    results = analysis.direction_results
    theory = analysis.theory
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True, constrained_layout=True)
    for col, name in enumerate((pair.x_name, pair.y_name)):
        amp_ax, ph_ax = axes[0, col], axes[1, col]
        curve = None if theory is None else theory.channel(name)
        if curve is not None:
            rpm = rad_s_to_rpm(theory.speeds)
            amp_ax.plot(rpm, PP_UM_PER_M * curve.amplitude["run_up"], **THEORY_STYLE)
            ph_ax.plot(rpm, np.degrees(curve.phase["run_up"]), **THEORY_STYLE)
        for d, res in results.items():
            ch = res.channel(name)
            rpm = rad_s_to_rpm(res.speeds)
            amp_ax.plot(rpm, PP_UM_PER_M * ch.amplitude_1x, **STYLE[d])
            ph_ax.plot(rpm, np.degrees(ch.phase_1x), ".", ms=2.5, color=STYLE[d]["color"], label=STYLE[d]["label"])
            for c in res.critical_speeds_of(name):
                amp_ax.plot(c.speed_rpm, PP_UM_PER_M * c.peak_amplitude, "D", color=STYLE[d]["color"], ms=7, mfc="none")
                af = "" if c.amplification_factor is None else f", AF {c.amplification_factor:.1f}"
                amp_ax.annotate(f"{c.speed_rpm:.0f} rpm{af}", (c.speed_rpm, PP_UM_PER_M * c.peak_amplitude),
                                textcoords="offset points", xytext=(8, -4 - 12 * DIRECTIONS.index(d)),
                                color=STYLE[d]["color"], fontsize=9)
        amp_ax.set_title(f"{name}: 1X Bode")
        amp_ax.set_ylabel("1X amplitude [um pk-pk]")
        ph_ax.set_ylabel("1X phase lag [deg]")
        ph_ax.set_xlabel("shaft speed [rpm]")
        ph_ax.set_ylim(0, 360)
        ph_ax.set_yticks(range(0, 361, 90))
        for ax in (amp_ax, ph_ax):
            ax.grid(alpha=0.3)
        amp_ax.legend(fontsize=8, loc="upper left")
        _omega1_axis(amp_ax, analysis.w1)
    return _save(fig, path)


def polar_figure(analysis, pair, path: Path) -> Path:
    results = analysis.direction_results
    theory = analysis.theory
    fig, axes = plt.subplots(1, 2, figsize=(11, 6), subplot_kw={"projection": "polar"})
    fig.subplots_adjust(bottom=0.12, top=0.85, wspace=0.35)
    for ax, name in zip(axes, (pair.x_name, pair.y_name)):
        curve = None if theory is None else theory.channel(name)
        if curve is not None:
            ax.plot(curve.phase["run_up"], PP_UM_PER_M * curve.amplitude["run_up"], **THEORY_STYLE)
        for d, res in results.items():
            ch = res.channel(name)
            ax.plot(ch.phase_1x, PP_UM_PER_M * ch.amplitude_1x, **STYLE[d])
        ax.set_theta_zero_location("E")
        ax.set_theta_direction(-1)   # phase lag grows clockwise, against the (counter-clockwise) rotation
        ax.set_title(f"{name}: 1X polar, radius um pk-pk\nangle = phase lag [deg], against rotation", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    return _save(fig, path)


def _pick_orbits(analysis, pair_name: str) -> list:
    snaps = [s for s in analysis.session.orbits if s.pair == pair_name]
    if len(snaps) <= MAX_ORBITS:
        return snaps
    criticals = [c.speed for c in analysis.result.critical_speeds] or [analysis.w1 or snaps[len(snaps) // 2].speed]
    chosen = {min(range(len(snaps)), key=lambda i: abs(snaps[i].speed - criticals[0]) + (snaps[i].direction != "run_up"))}
    for i in np.linspace(0, len(snaps) - 1, MAX_ORBITS).astype(int):
        if len(chosen) >= MAX_ORBITS:
            break
        chosen.add(int(i))
    return [snaps[i] for i in sorted(chosen)][:MAX_ORBITS]


def orbits_figure(analysis, pair, path: Path) -> Path:
    snaps = _pick_orbits(analysis, pair.name)
    cols = 3
    rows = max(1, int(np.ceil(len(snaps) / cols)))
    fig, axes = plt.subplots(rows, cols, figsize=(12, 4.8 * rows), constrained_layout=True, squeeze=False)
    clearance = analysis.squeezed_clearance if pair.station == "damper" else None   # None: no rig model
    for ax, snap in zip(axes.ravel(), snaps):
        ax.plot(UM_PER_M * snap.x, UM_PER_M * snap.y, color="tab:gray", lw=3.0, alpha=0.5, label="unfiltered")
        ax.plot(UM_PER_M * snap.x_1x, UM_PER_M * snap.y_1x, color="tab:green", lw=1.2, label="1X filtered")
        ax.plot(UM_PER_M * snap.kp[0], UM_PER_M * snap.kp[1], "o", color="black", ms=7, label="keyphasor (unfiltered)")
        ax.plot(UM_PER_M * snap.kp_1x[0], UM_PER_M * snap.kp_1x[1], "o", color="black", ms=5, mfc="white",
                label="keyphasor (1X)")
        reach = 1.3 * UM_PER_M * max(np.abs(np.concatenate((snap.x, snap.y, snap.x_1x, snap.y_1x))).max(), 1e-12)
        if clearance is not None:
            a = np.linspace(0, 2 * np.pi, 200)
            ax.plot(UM_PER_M * clearance * np.cos(a), UM_PER_M * clearance * np.sin(a), color="tab:red", lw=0.8, ls=":",
                    label="squeezed clearance c_s")
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ratio = "" if clearance is None else f", eps = e/c_s up to {np.hypot(snap.x, snap.y).max() / clearance:.2f}"
        omega_1 = "" if analysis.w1 is None else f"Omega_1 {snap.speed / analysis.w1:.2f}"
        ax.set_title(f"{pair.name} {snap.direction.replace('_', '-')} {rad_s_to_rpm(snap.speed):.0f} rpm\n"
                     f"({omega_1}{ratio})" if omega_1 or ratio else
                     f"{pair.name} {snap.direction.replace('_', '-')} {rad_s_to_rpm(snap.speed):.0f} rpm", fontsize=10)
        ax.set_xlabel("x [um]")
        ax.set_ylabel("y [um]")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(snaps):]:
        ax.axis("off")
    if snaps:
        fig.legend(*axes.ravel()[0].get_legend_handles_labels(), loc="outside lower center", ncol=5, fontsize=8)
    return _save(fig, path)


def _cascade_records(analysis, pair) -> dict[str, list]:
    """direction -> its spectra of ``pair`` by speed, for the directions with at least two."""
    out = {}
    for d in DIRECTIONS:
        recs = sorted((r for r in analysis.session.spectra if r.pair == pair.name and r.direction == d),
                      key=lambda r: r.speed)
        if len(recs) >= 2:
            out[d] = recs
    return out


def cascade_figure(analysis, pair, path: Path) -> Path:
    """One panel per ramp direction that has spectra (one saying so when none has)."""
    by_direction = _cascade_records(analysis, pair) or {"run_up": []}
    fig, axes = plt.subplots(1, len(by_direction), figsize=(6.5 * len(by_direction), 5.5),
                             constrained_layout=True, squeeze=False)
    for ax, (d, recs) in zip(axes.ravel(), by_direction.items()):
        ax.set_title(f"{pair.name} full-spectrum cascade, {d.replace('_', '-')}", fontsize=10)
        ax.set_xlabel("frequency [Hz]  (< 0: backward whirl)")
        ax.set_ylabel("shaft speed [rpm]")
        if not recs:
            ax.text(0.5, 0.5, "no spectra", ha="center", transform=ax.transAxes)
            continue
        top = max(r.speed for r in recs) / (2 * np.pi)
        freq = recs[0].frequency_hz
        band = np.abs(freq) <= 3.0 * top
        rpm = rad_s_to_rpm([r.speed for r in recs])
        amp = np.stack([r.amplitude[band] for r in recs]) * UM_PER_M
        mesh = ax.pcolormesh(freq[band], rpm, amp, shading="nearest", cmap="viridis",
                             norm=matplotlib.colors.PowerNorm(0.5, vmin=0, vmax=max(amp.max(), 1e-12)))
        fig.colorbar(mesh, ax=ax, label="amplitude [um 0-pk]")
        label_rpm = rpm[0] + 0.9 * (rpm[-1] - rpm[0])   # inside the axes, clear of the top edge
        for order, style in ((1, "-"), (-1, "--"), (2, ":")):
            ax.plot(order * rpm / 60.0, rpm, style, color="white", lw=0.8, alpha=0.8)
            ax.annotate(f"{order}X", (order * label_rpm / 60.0, label_rpm), textcoords="offset points",
                        xytext=(4, 0), color="white", fontsize=8, ha="left", va="center",
                        bbox=dict(boxstyle="round,pad=0.15", fc="black", ec="none", alpha=0.5))
    return _save(fig, path)


def waveforms_figure(analysis, path: Path) -> Path:
    t, w, x = analysis.session.history.waveforms()
    names = analysis.session.channel_names
    fig, axes = plt.subplots(2, 1, figsize=(12, 7), constrained_layout=True)
    ax = axes[0]
    for name, row in zip(names, x):
        ax.plot(t, UM_PER_M * row, lw=0.4, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("displacement [um]")
    ax.set_title("probe waveforms, whole run (shaft speed on the right axis)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=len(names), loc="upper left")
    sp = ax.twinx()
    sp.plot(t, rad_s_to_rpm(w), color="black", lw=1.0)
    sp.set_ylabel("shaft speed [rpm]")
    zoom = axes[1]
    if t.size:
        peak = analysis.result.peaks[0].speed if analysis.result.peaks else float(w.max())
        i = int(np.argmin(np.abs(w - peak)))
        span = 3 * 2 * np.pi / max(float(w[i]), 1e-9)
        sel = (t >= t[i] - span / 2) & (t <= t[i] + span / 2)
        for name, row in zip(names, x):
            zoom.plot(t[sel], UM_PER_M * row[sel], lw=1.0, label=name)
        zoom.set_title(f"three revolutions at {rad_s_to_rpm(w[i]):.0f} rpm (largest 1X)")
    zoom.set_xlabel("time [s]")
    zoom.set_ylabel("displacement [um]")
    zoom.grid(alpha=0.3)
    return _save(fig, path)


def forces_figure(analysis, path: Path) -> Path:
    forces = analysis.session.history.forces
    fig, axes = plt.subplots(2, 1, figsize=(12, 7), sharex=True, constrained_layout=True)
    t = np.array([f.t for f in forces])
    for i in range(3):
        mag = np.array([np.hypot(f.support_force_x[i], f.support_force_y[i]) for f in forces])
        axes[0].plot(t, mag, lw=0.8, label=f"support {i + 1}")
    axes[0].set_ylabel("support force |F| [N]")
    axes[0].set_title("bearing forces on the shaft")
    axes[1].plot(t, [f.damper_force_radial for f in forces], lw=0.8, label="F_r radial (+ restoring)")
    axes[1].plot(t, [f.damper_force_tangential for f in forces], lw=0.8, label="F_t tangential (+ opposes whirl)")
    axes[1].set_ylabel("film force [N]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    if not forces:
        axes[0].text(0.5, 0.5, "no BearingForces recorded", ha="center", transform=axes[0].transAxes)
    return _save(fig, path)


def contact_figure(analysis, path: Path) -> Path:
    forces = analysis.session.history.forces
    fig, axes = plt.subplots(2, 1, figsize=(12, 6.5), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [3, 1]})
    t = np.array([f.t for f in forces])
    eps = np.array([f.eccentricity_ratio for f in forces])
    rub = np.array([f.rub for f in forces], dtype=bool)
    axes[0].plot(t, eps, color="tab:blue", lw=1.0, label="eps = e / c_s")
    if rub.any():
        axes[0].fill_between(t, 0, 1, where=rub, color="tab:red", alpha=0.2, transform=axes[0].get_xaxis_transform(),
                             label="rub (journal on housing)")
        counts = np.array([f.contact_event_count for f in forces])
        start = np.flatnonzero(np.diff(np.concatenate(([0], counts))) > 0)
        axes[0].plot(t[start], eps[start], "x", color="tab:red", ms=9, mew=2, label="rub event")
    axes[0].axhline(1.0, color="black", lw=0.8, ls=":")
    axes[0].set_ylabel("eccentricity ratio e/c_s [-]")
    axes[0].set_title(f"damper eccentricity and contact ({analysis.session.contacts().events} rub events)")
    axes[0].legend(fontsize=8, loc="upper left")
    axes[1].step(t, [f.contact_state for f in forces], where="post", color="tab:purple")
    axes[1].set_yticks(range(len(CONTACT_STATE_LABELS)), CONTACT_STATE_LABELS, fontsize=8)
    axes[1].set_ylim(-0.5, len(CONTACT_STATE_LABELS) - 0.5)
    axes[1].set_ylabel("ring state")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, path)


STATE_COLORS = ("tab:green", "tab:orange", "tab:blue", "tab:red")


def _ring_matters(forces) -> bool:
    """The ring figure has something to show: a contact state other than suspension, or a ring
    centre that moved (damper.ring_state dynamic); a run in suspension throughout gets none."""
    return any(f.contact_state != 0 or f.ring_x != 0.0 or f.ring_y != 0.0 for f in forces)


def ring_figure(analysis, path: Path) -> Path:
    """Contact-state fractions against speed; journal and ring centre positions (colour = speed)."""
    forces = analysis.session.history.forces
    seq = analysis.state_sequence()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True,
                             gridspec_kw={"width_ratios": [2.2, 1, 1]})
    ax = axes[0]
    rpm = rad_s_to_rpm(seq.centres)
    width = np.diff(rad_s_to_rpm(seq.edges)) if seq.edges.size > 1 else np.ones(0)
    bottom = np.zeros(seq.counts.size)
    for code, label in enumerate(seq.labels):
        ax.bar(rpm, seq.fractions[code], width=width, bottom=bottom, color=STATE_COLORS[code], label=label,
               align="center")
        bottom += seq.fractions[code]
    ax.set_ylim(0, 1)
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("fraction of time [-]")
    ax.set_title("ring contact state against speed")
    ax.legend(fontsize=8, loc="lower left")
    speeds = analysis.force_speeds()
    reach = 1e-12
    for ax, (name, xy) in zip(axes[1:], (("journal (damper station)", [(f.damper_x, f.damper_y) for f in forces]),
                                         ("ring centre", [(f.ring_x, f.ring_y) for f in forces]))):
        xy = np.array(xy).reshape(-1, 2)
        if not xy.any():
            ax.text(0.5, 0.5, "not modelled here\n(damper.ring_state = dynamic models it)", ha="center",
                    va="center", transform=ax.transAxes, fontsize=9)
        reach = max(reach, np.abs(xy).max(initial=0.0))
        ax.scatter(UM_PER_M * xy[:, 0], UM_PER_M * xy[:, 1], c=rad_s_to_rpm(speeds), s=4, cmap="viridis")
        ax.set_title(name)
        ax.set_xlabel("x [um]")
        ax.set_ylabel("y [um]")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    for ax in axes[1:]:
        ax.set_xlim(-1.1 * UM_PER_M * reach, 1.1 * UM_PER_M * reach)
        ax.set_ylim(-1.1 * UM_PER_M * reach, 1.1 * UM_PER_M * reach)
    if not forces:
        axes[0].text(0.5, 0.5, "no BearingForces recorded", ha="center", transform=axes[0].transAxes)
    return _save(fig, path)


def write_figures(analysis, out_dir: Path, progress=None) -> dict[str, Path]:
    """Draw every figure into ``out_dir``; return {title: path}. ``progress``: a Progress to advance."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = []
    for pair in analysis.session.pairs:
        jobs += [(f"Bode {pair.name}", bode_figure, (analysis, pair, out_dir / f"bode_{pair.name}.png")),
                 (f"Polar {pair.name}", polar_figure, (analysis, pair, out_dir / f"polar_{pair.name}.png")),
                 (f"Orbits {pair.name}", orbits_figure, (analysis, pair, out_dir / f"orbits_{pair.name}.png")),
                 (f"Cascade {pair.name}", cascade_figure, (analysis, pair, out_dir / f"cascade_{pair.name}.png"))]
    jobs.append(("Waveforms", waveforms_figure, (analysis, out_dir / "waveforms.png")))
    if analysis.params is not None or analysis.session.history.forces:   # a measured machine may have none
        jobs += [("Bearing forces", forces_figure, (analysis, out_dir / "forces.png")),
                 ("Eccentricity and contact", contact_figure, (analysis, out_dir / "contact.png"))]
    if _ring_matters(analysis.session.history.forces):
        jobs.append(("Ring state and orbit", ring_figure, (analysis, out_dir / "ring.png")))
    if progress is not None:
        progress.total = float(len(jobs))
    out = {}
    for title, draw, args in jobs:
        out[title] = draw(*args)
        if progress is not None:
            progress.update()
    return out
