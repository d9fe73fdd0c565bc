"""``ersfd-rig curve``: the steady-state amplitude-frequency curve and the rig's linear summary.

Prints, for each speed, every steady circular orbit of the harmonic balance (with its stability)
beside the paper's single-mode averaging curve, and the linear summary (omega_0, natural
frequencies at rest, w1, U, B) of :mod:`ersfd_rig.physics.linear`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


from ersfd_rig.commands.common import CommandError, add_json_flag, add_rig_options, load_rig

MAX_POINTS = 5000


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "curve", help="steady-state amplitude-frequency curve (harmonic balance and averaging)",
        description="Steady-state unbalance response of the rig: every circular synchronous orbit at "
                    "the damper (harmonic balance, with stability and jumps) beside the paper's "
                    "single-mode averaging curve, and the linear figures omega_0, w1, U, B.")
    add_rig_options(parser)
    parser.add_argument("--from", dest="w_from", type=float, default=None, metavar="W",
                        help="lowest speed [rad/s] (default 0.5 w1)")
    parser.add_argument("--to", dest="w_to", type=float, default=None, metavar="W",
                        help="highest speed [rad/s] (default 1.5 w1)")
    parser.add_argument("--points", type=int, default=201, metavar="N",
                        help=f"number of speeds, 2 to {MAX_POINTS} (default 201)")
    parser.add_argument("--damper", choices=("ersfd", "sfd"), default=None,
                        help="damper model (default: damper.type of the rig file)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


@dataclass(frozen=True)
class CurveReport:
    """What ``curve`` prints: the linear summary, both curves and their peaks."""

    damper: str
    linear: object                 # physics.linear.LinearSummary
    harmonic_balance: object
    averaging: object

    def to_dict(self) -> dict:
        hb, av = self.harmonic_balance.peak(), self.averaging.peak()
        return dict(damper=self.damper, linear=self.linear.to_dict(),
                    peaks=dict(harmonic_balance=hb, averaging=av,
                               averaging_minus_harmonic_balance_eps=av["eps"] - hb["eps"]),
                    harmonic_balance=self.harmonic_balance.to_dict(), averaging=self.averaging.to_dict())

    def format_text(self) -> str:
        f = self.linear
        hb, av = self.harmonic_balance, self.averaging
        lines = [
            f"damper: {self.damper}",
            f"omega_0 = {f.omega_0:.3f} rad/s   natural frequencies at rest: "
            + ", ".join(f"{v:.3f}" for v in f.rest_frequencies) + " rad/s",
            f"w1 = {f.w1:.3f} rad/s = {f.w1_rpm:.0f} rpm (first forward synchronous critical, no film)",
            f"U = delta/(m c) = {f.U:.5f}   B = mu R L^3/(m c^3 omega_0) = {f.B:.5f}   eta = Jp/Jd = {f.eta:g}",
            "",
            "eps = e/c_s at the damper (c_s: the clearance the film squeezes); S stable, U unstable (rotating-frame eigenvalues); R rub (e > c)",
            f"{'omega':>9} {'Omega_1':>8} {'rpm':>7}  {'harmonic balance':<34} {'averaging':<34}",
            f"{'[rad/s]':>9} {'[-]':>8} {'':>7}",
        ]
        for s_hb, s_av in zip(hb.solutions, av.solutions):
            lines.append(f"{s_hb.omega:9.3f} {s_hb.omega_1:8.4f} {s_hb.rpm:7.0f}  "
                         f"{_roots(s_hb):<34} {_roots(s_av):<34}")
        lines.append("")
        for name, curve in (("harmonic balance", hb), ("averaging", av)):
            p = curve.peak()
            lines.append(f"{name} run-up peak: eps = {p['eps']:.4f} at {p['omega']:.3f} rad/s "
                         f"(Omega_1 = {p['omega_1']:.4f})")
            for j in curve.jumps:
                d = j.to_dict()
                lines.append(f"  {j.direction} jump: Omega_1 {d['omega_1_from']:.4f} -> {d['omega_1_to']:.4f}, "
                             f"eps {j.e_from / curve.squeezed_clearance:.4f} -> {j.e_to / curve.squeezed_clearance:.4f}")
        return "\n".join(lines)


def _roots(solution) -> str:
    return "  ".join(f"{o.eps:.4f}{'S' if o.stable else 'U'}{'R' if o.contact else ''}"
                     for o in solution.orbits) or "-"


def _speeds(args, w1: float) -> "np.ndarray":
    import numpy as np   # lazy: numpy costs a quarter second of every command's --help

    w_from = 0.5 * w1 if args.w_from is None else args.w_from
    w_to = 1.5 * w1 if args.w_to is None else args.w_to
    for name, value in (("--from", w_from), ("--to", w_to)):
        if not math.isfinite(value) or value <= 0:
            raise CommandError(f"{name} = {value:g} rad/s must be a positive finite speed", exit_code=2)
    if w_to <= w_from:
        raise CommandError(f"--to = {w_to:g} rad/s must exceed --from = {w_from:g} rad/s", exit_code=2)
    if not 2 <= args.points <= MAX_POINTS:
        raise CommandError(f"--points = {args.points} must be in [2, {MAX_POINTS}]", exit_code=2)
    return np.linspace(w_from, w_to, args.points)


def run(args) -> CurveReport:
    # lazy: physics loads numba and scipy (commands' --help stays fast)
    from ersfd_rig.physics import linear, steady_state
    from ersfd_rig.physics.rotor import RotorModel

    params = load_rig(args)
    if args.damper is not None:
        params = params.replace(**{"damper.type": args.damper})
    rotor = RotorModel.from_parameters(params)
    summary = linear.linear_summary(rotor)
    speeds = _speeds(args, summary.w1)
    return CurveReport(damper=params.damper.type, linear=summary,   # the rig's own damper, dynamic ring too
                       harmonic_balance=steady_state.harmonic_balance_curve(rotor, speeds),
                       averaging=steady_state.single_mode_curve(rotor, speeds))
