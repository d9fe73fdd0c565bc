"""``ersfd-rig study NAME``: the paper's parameter studies (Figures 4-6) as campaigns, on Dask.

``NAME`` is fig4, fig5a..fig5e, fig6a, fig6b, custom (``--vary KEY=VALUES``), ``all`` (every
paper study, then ``DIR/paper-reproduction.md``) or ``report`` (only regenerate the markdown from
the studies' JSON in ``--output DIR``, to ``--doc FILE``). Each study writes
``DIR/<study>/<study>.json``, one CSV per curve and ``DIR/<study>/<study>.png``; finished variants
are cached in ``DIR/cache`` so a rerun computes only what is missing.
"""
from __future__ import annotations

import argparse
import contextlib
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ersfd_rig.commands.common import CommandError, add_json_flag, add_rig_options, load_rig
from ersfd_rig.commands.progress import Progress

MAX_POINTS = 5000
DEFAULT_OUTPUT = "studies"


STUDY_HELP = "fig4, fig5a..fig5e, fig6a, fig6b, custom, all or report"   # campaign.studies.STUDY_NAMES + all, report


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "study", help="the paper's parameter studies (Fig. 4-6) and custom sweeps, local or on Dask",
        description="Families of amplitude-frequency curves: harmonic balance (every root, stability, "
                    "jumps, refined peaks) and a batched time-domain run-up per variant, computed on a "
                    "Dask LocalCluster (or --scheduler ADDRESS), cached by parameter hash in --output.")
    parser.add_argument("name", metavar="NAME", help=STUDY_HELP)
    parser.add_argument("--output", "-o", default=DEFAULT_OUTPUT, metavar="DIR",
                        help=f"output directory (default {DEFAULT_OUTPUT}/)")
    add_rig_options(parser)
    parser.add_argument("--points", type=int, default=201, metavar="N",
                        help=f"speeds per harmonic-balance curve, 3 to {MAX_POINTS} (default 201)")
    parser.add_argument("--time-domain", action=argparse.BooleanOptionalAction, default=True,
                        help="also integrate a run-up per variant and order-track it (default: on)")
    parser.add_argument("--ramp-rate", type=float, default=None, metavar="R",
                        help="run-up rate alpha / w1^2 [-] (default 6.62e-5: 1 rad/s^2 at Table 1's w1)")
    parser.add_argument("--range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="speed range in Omega_1 = w/w1 (default: the study's own)")
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=VALUES",
                        help="custom: a key over START:STOP:COUNT or v1,v2,... (repeatable)")
    parser.add_argument("--zip", action="store_true", help="custom: zip the --vary lists instead of a grid")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on an existing Dask cluster, e.g. tcp://HOST:8786 (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="LocalCluster worker processes (default: one per core)")
    parser.add_argument("--doc", default=None, metavar="FILE",
                        help="report/all: where to write the paper-reproduction markdown "
                             "(default DIR/paper-reproduction.md)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


@dataclass
class StudyReport:
    """What ``study`` prints: one document per study (and the markdown path, if written)."""

    documents: list
    paths: list
    doc_path: str | None = None

    def to_dict(self) -> dict:
        return dict(studies=[dict(d, json=str(p)) for d, p in zip(self.documents, self.paths)],
                    paper_reproduction=self.doc_path)

    def format_text(self) -> str:
        from ersfd_rig.campaign.reproduction import study_text   # lazy: campaign loads numba, scipy, dask

        parts = [study_text(d) + f"\nfiles: {p} (+ curves/*.csv, {Path(p).with_suffix('.png').name})"
                 for d, p in zip(self.documents, self.paths)]
        if self.doc_path:
            parts.append(f"paper reproduction: {self.doc_path}")
        return "\n\n".join(parts)


def _options(args):
    # lazy: campaign loads numba, scipy and dask (commands' --help stays fast)
    from ersfd_rig.campaign.cluster import Options
    from ersfd_rig.campaign.variant import DEFAULT_RAMP_RATE_PER_W1_SQ

    if not 3 <= args.points <= MAX_POINTS:
        raise CommandError(f"--points = {args.points} must be in [3, {MAX_POINTS}]", exit_code=2)
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise CommandError(f"--workers = {args.workers} must be in [1, 256]", exit_code=2)
    rate = DEFAULT_RAMP_RATE_PER_W1_SQ if args.ramp_rate is None else args.ramp_rate
    if not 1e-8 <= rate <= 1e-2:
        raise CommandError(f"--ramp-rate = {rate:g} must be in [1e-08, 0.01] (alpha / w1^2)", exit_code=2)
    rng = None
    if args.range is not None:
        lo, hi = args.range
        if not 0.0 < lo < hi <= 10.0:
            raise CommandError(f"--range = {lo:g} {hi:g} must satisfy 0 < LO < HI <= 10 (Omega_1)", exit_code=2)
        rng = (lo, hi)
    return Options(points=args.points, time_domain=args.time_domain, ramp_rate=rate, omega_1_range=rng)


def _studies(args, base) -> list:
    from ersfd_rig.campaign import studies   # lazy: campaign loads numba and scipy

    if args.name == "all":
        return [studies.paper_study(n, base) for n in studies.PAPER_STUDIES]
    if args.name == "custom":
        return [studies.custom_study(base, args.vary, zipped=args.zip)]
    if args.vary:
        raise CommandError(f"--vary is for the custom study, not {args.name}", exit_code=2)
    return [studies.paper_study(args.name, base)]


def _figure_curves(campaign) -> list:
    from ersfd_rig.campaign.variant import HB_COLUMNS, RUNUP_COLUMNS   # lazy: campaign loads numba and scipy

    curves = []
    for r in campaign.variants:
        if r.get("status") != "ok":
            continue
        hb = {c: [row[i] for row in r["hb_rows"]] for i, c in enumerate(HB_COLUMNS)}
        entry = dict(label=r["label"], hb=dict(omega_1=hb["omega_1"], journal=hb["journal_um_0pk"],
                                               stable=hb["stable"], on_run_up=hb["on_run_up"],
                                               on_run_down=hb["on_run_down"]))
        if r.get("runup_rows"):
            ru = {c: [row[i] for row in r["runup_rows"]] for i, c in enumerate(RUNUP_COLUMNS)}
            entry["runup"] = dict(omega_1=ru["omega_1"], journal=ru["journal_um_0pk"])
        curves.append(entry)
    return curves


def run(args) -> StudyReport:
    # lazy: campaign loads numba, scipy and dask, the study figure matplotlib (--help stays fast)
    from ersfd_rig.campaign import cluster, output, reproduction
    from ersfd_rig.views.study_figure import study_figure

    out_dir = Path(args.output)
    if args.name == "report":
        doc_path = Path(args.doc) if args.doc else out_dir / reproduction.DOC_NAME
        docs, paths = reproduction.load_documents(out_dir)
        reproduction.write_markdown(doc_path, docs)
        return StudyReport(docs, paths, str(doc_path))
    base = load_rig(args)
    options = _options(args)
    studies = _studies(args, base)
    documents, paths = [], []
    total = sum(len(s.variants) + len(s.searches) for s in studies)
    try:
        with Progress(f"study {args.name}", total, quiet=args.json) as bar, _LazyClient(args) as client:
            progress = _Locked(bar)

            def study_of(st):
                campaign = cluster.run_campaign(st, base, options, out_dir, get_client=client.get, progress=progress)
                path, doc = output.write_study(out_dir, st, options, campaign)
                study_figure(path.with_suffix(".png"), f"{st.figure or st.name}: {st.title}",
                             _figure_curves(campaign))
                return doc, path

            # all studies' batches at once on the one cluster, so no worker idles at a study's tail,
            # and each study's files written as soon as it is done, while the others compute
            # (study_figure draws one figure at a time)
            with ThreadPoolExecutor(max_workers=len(studies)) as pool:
                for doc, path in pool.map(study_of, studies):
                    documents.append(doc)
                    paths.append(path)
    except cluster.ClusterError as exc:
        raise CommandError(str(exc)) from None
    doc_path = None
    if args.name == "all":
        doc_path = Path(args.doc) if args.doc else out_dir / reproduction.DOC_NAME
        reproduction.write_markdown(doc_path, documents)
        doc_path = str(doc_path)
    return StudyReport(documents, paths, doc_path)


class _Locked:
    """A progress bar updated from several threads."""

    def __init__(self, bar):
        self._bar, self._lock = bar, threading.Lock()

    def set(self, done):
        with self._lock:
            self._bar.set(done)

    def update(self, amount=1.0):
        with self._lock:
            self._bar.update(amount)


class _LazyClient:
    """One Dask client for the whole command, made on the first :meth:`get` (so a fully cached
    campaign starts no cluster; ``--scheduler`` is still checked by the first study)."""

    def __init__(self, args):
        self.args, self._stack, self._client = args, contextlib.ExitStack(), None
        self._lock = threading.Lock()

    def get(self):
        from ersfd_rig.campaign import cluster   # lazy: dask.distributed (commands' --help stays fast)

        with self._lock:
            if self._client is None:
                self._client = self._stack.enter_context(cluster.dask_client(self.args.scheduler, self.args.workers))
            return self._client

    def __enter__(self):
        if self.args.scheduler:   # an address that does not answer fails before any work
            self.get()
        return self

    def __exit__(self, *exc):
        self._stack.close()
