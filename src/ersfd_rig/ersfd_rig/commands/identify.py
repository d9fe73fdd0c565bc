"""``ersfd-rig identify RECORDING... --fit KEY[,KEY...] --output DIR``: a digital twin from run-ups.

Fits the listed float rig parameters to the recordings' measured complex 1X response
(:mod:`ersfd_rig.identification`): start values and every unfitted parameter from ``--config`` /
``--set`` (Table 1 by default), never from the parameters a rig stored in its recording. Writes
``DIR/twin.yaml`` (a complete rig file), ``DIR/identify.json`` (what ``--json`` prints) and the
measured-vs-fitted Bode and polar PNGs; prints the values with their 95 % intervals, the
correlations, the identifiability and the residual per channel.
"""
from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass, field
from pathlib import Path


from ersfd_rig.commands.common import (CommandError, _jsonable, add_json_flag, add_namespace_option, add_rig_options,
                                      load_rig)
from ersfd_rig.identification.multi_start import DEFAULT_STARTS


def _keys(items: list[str]) -> list[str]:
    return [k.strip() for item in items for k in item.split(",") if k.strip()]


def _measure(args) -> list:
    from ersfd_rig.identification.measured_response import measured_response
    from ersfd_rig.recording.errors import RecordingError

    out = []
    for path in args.recordings:
        if not Path(path).exists():
            raise CommandError(f"recording {path}: no such file or directory")
        try:
            out.append(measured_response(path, args.speed_range, args.channels, args.namespace))
        except RecordingError as exc:
            raise CommandError(str(exc)) from exc
    return out


@contextlib.contextmanager
def _client(args):
    """The Dask client of the starts (None for one start without --scheduler), opened first so
    its workers warm up while the recordings are read."""
    from ersfd_rig.campaign.cluster import ClusterError
    from ersfd_rig.identification.fit import cluster_client

    if args.starts == 1 and not args.scheduler:
        yield None
        return
    try:
        with cluster_client(args.scheduler, args.workers) as client:
            yield client
    except ClusterError as exc:
        raise CommandError(str(exc)) from exc


def _fit(problem, args, client):
    from ersfd_rig.identification.fit import fit
    from ersfd_rig.identification.problem import FitError
    from ersfd_rig.commands.progress import Progress

    try:
        with Progress("identify", args.starts, quiet=args.json) as bar:
            return fit(problem, starts=args.starts, client=client, progress=bar.update)
    except FitError as exc:
        raise CommandError(str(exc)) from exc


def _figures(result, out_dir: Path) -> dict:
    from ersfd_rig.physics.units import RPM_PER_RAD_S, UM_PER_M
    from ersfd_rig.views.identification_figures import bode_figure, polar_figure

    paths = {}
    several = len(result.problem.measured) > 1
    for r, (m, fitted) in enumerate(zip(result.problem.measured, result.response)):
        tag = f"_{r}" if several else ""
        title = f"{m.source.name}: measured vs fitted 1X"
        pp = 2 * UM_PER_M
        paths[f"bode{tag}"] = str(bode_figure(m.speeds * RPM_PER_RAD_S, m.channels, m.response * pp, fitted * pp,
                                              out_dir / f"bode{tag}.png", title))
        paths[f"polar{tag}"] = str(polar_figure(m.channels, m.response * pp, fitted * pp,
                                                out_dir / f"polar{tag}.png", title))
    return paths


@dataclass
class IdentifyResult:
    """What ``identify`` prints: the fit's dict plus the outputs."""

    fit: dict
    outputs: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {**self.fit, "outputs": self.outputs}

    def format_text(self) -> str:
        d = self.fit
        lines = [f"fitted to {', '.join(d['fit']['recordings'])} ({d['fit']['residuals']} residuals, "
                 f"{d['fit']['model_solves']} model solves, {d['fit']['seconds']:.1f} s)",
                 f"{'parameter':<26} {'value':>12} {'95 % interval':>27}  unit     start"]
        for name, p in d["parameters"].items():
            lo, hi = p["ci95"]
            lines.append(f"{name:<26} {p['value']:>12.6g} [{lo:>12.6g}, {hi:>12.6g}]  {p['unit']:<8} {p['start']:.6g}")
        corr = d["correlation"]
        if len(corr["keys"]) > 1:
            lines.append("correlation:")
            for name, row in zip(corr["keys"], corr["matrix"]):
                lines.append(f"  {name:<24} " + " ".join(f"{v:+.3f}" for v in row))
        ident = d["identifiability"]
        lines.append(f"identifiability: condition {ident['condition']:.3g}; poorly determined: "
                     f"{', '.join(ident['poorly_determined']) or 'none'}")
        for c in ident["combinations"]:
            lines.append(f"  the response barely changes along: {c['text']} (95 % half-width "
                         f"{c['ci95_half_width']:.3g})")
        lines.append("residual per channel (NRMSE of the complex 1X / peak amplitude):")
        lines += [f"  {name:<16} {v:.4f}" for name, v in d["residuals"].items()]
        lines += [f"{k}: {v}" for k, v in self.outputs.items()]
        return "\n".join(lines)


def run(args):
    from ersfd_rig.identification.problem import FitProblem
    from ersfd_rig.identification.twin import write_twin

    if args.starts < 1:
        raise CommandError(f"--starts {args.starts}: need >= 1")
    base = load_rig(args).to_dict()
    FitProblem(base, _keys(args.fit), [None] * len(args.recordings)).space   # the keys, before any work
    with _client(args) as client:
        problem = FitProblem(base, _keys(args.fit), _measure(args))
        result = _fit(problem, args, client)
    out_dir = Path(args.output)
    out_dir.mkdir(parents=True, exist_ok=True)
    twins = write_twin(result, out_dir)
    outputs = {"twin": str(twins[0]), **{f"twin_{i}": str(p) for i, p in enumerate(twins[1:], 1)},
               **_figures(result, out_dir), "json": str(out_dir / "identify.json")}
    res = IdentifyResult(result.to_dict(), outputs)
    (out_dir / "identify.json").write_text(json.dumps(_jsonable(res.to_dict()), indent=1, allow_nan=False) + "\n")
    return res


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "identify", help="fit rig parameters to run-up recordings (a digital twin), with 95 %% intervals",
        description="Fit the listed float rig parameters to the recordings' measured complex 1X response "
                    "(amplitude and phase per probe channel per speed) by bounded least squares on the rig's "
                    "time-domain model on each recording's ramp; write DIR/twin.yaml, PNGs and identify.json.")
    parser.add_argument("recordings", metavar="RECORDING", nargs="+", help=".mcap recordings or bag directories")
    parser.add_argument("--fit", metavar="KEY[,KEY...]", action="append", required=True,
                        help="dotted rig keys to fit, e.g. unbalance.delta,unbalance.phase,supports.zeta1 "
                             "(list elements as supports.stiffness.1)")
    add_rig_options(parser)
    parser.add_argument("--speed-range", metavar=("LO", "HI"), nargs=2, type=float, default=None,
                        help="fit only the measured speeds in [LO, HI] rad/s")
    parser.add_argument("--channels", metavar="C", nargs="+", default=None, help="probe channels to fit (default all)")
    add_namespace_option(parser, "the rig to fit in recordings of several (its topics under /NAME/); "
                                 "default: each recording's only rig")
    parser.add_argument("--output", metavar="DIR", required=True, help="directory for twin.yaml, PNGs, identify.json")
    parser.add_argument("--scheduler", metavar="ADDR", default=None,
                        help="Dask scheduler address (tcp://HOST:8786); default: a LocalCluster")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="LocalCluster worker processes (default: one per core)")
    parser.add_argument("--starts", type=int, default=DEFAULT_STARTS, metavar="N",
                        help=f"start points of the multi-start (default {DEFAULT_STARTS}; 1: in process, no cluster)")
    add_json_flag(parser)
    parser.set_defaults(func=run)
