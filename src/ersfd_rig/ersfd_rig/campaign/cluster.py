"""Run a study's variants on Dask (``dask.distributed``), cached by a hash of their parameters.

- The default cluster is an in-process ``LocalCluster`` of ``workers`` processes (default: one
  per core), one thread each (numba's threads pinned to 1, so workers do not oversubscribe the
  cores); ``scheduler="tcp://HOST:8786"`` runs the same tasks on an existing cluster, whose
  workers must have ersfd_rig importable.
- Tasks are batches of variants (the batched integrator's natural unit): ``ceil(n / (4 workers))``
  variants each, at most :data:`MAX_BATCH`, so a 10,000-variant sweep is ~160 tasks, not 10,000.
  The harmonic-balance batches go first, then the (smaller) run-up batches, so the workers end
  together; a variant's two parts are merged when both are back. Each worker loads the numba
  kernels once when it joins (:class:`WarmUp`), not in its first task.
- Results stream back with ``as_completed`` and each finished variant is written at once to
  ``OUTPUT/cache/<hash>.json``; the hash covers the variant's full resolved rig parameters and
  the computation options, so a rerun (after an interruption, or another study sharing a rig)
  computes only what is missing.
- A failed variant comes back as a result with ``status = "failed"`` and its reason; a task that
  raises (a worker lost, say) marks its variants failed with that reason; failures are not cached.
"""
from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
import logging
import math
import os
import socket
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import dask
from distributed import Client, LocalCluster, as_completed
from distributed.comm.addressing import parse_address, parse_host_port
from distributed.diagnostics.plugin import WorkerPlugin

from ersfd_rig.campaign.studies import Study
from ersfd_rig.campaign.variant import (DEFAULT_RAMP_RATE_PER_W1_SQ, SEARCH_POINTS, SearchSpec, VariantSpec, combine,
                                        compute_runups, compute_search, compute_steady, warm_up)
from ersfd_rig.physics.parameters import ParameterError

CACHE_VERSION = 3          # bump when a change alters results, so old cache files are not reused
MAX_BATCH = 64
CONNECT_TIMEOUT = 3.0      # s to reach a scheduler: an unreachable one is a clear error, not a hang


class ClusterError(RuntimeError):
    """The Dask scheduler cannot be reached or the cluster cannot start."""


@dataclass(frozen=True)
class Options:
    """Computation options of a campaign (they enter every cache key)."""

    points: int = 201
    time_domain: bool = True
    ramp_rate: float = DEFAULT_RAMP_RATE_PER_W1_SQ
    omega_1_range: tuple | None = None     # None: the study's own

    def to_dict(self) -> dict:
        return asdict(self)


def _digest(payload: dict) -> str:
    text = json.dumps(payload, sort_keys=True, default=float, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def variant_specs(study: Study, base, options: Options) -> list:
    """The :class:`VariantSpec` of every variant, keyed by the hash of its resolved parameters."""
    base_dict = base.to_dict()
    rng = tuple(options.omega_1_range or study.omega_1_range)
    specs = []
    for v in study.variants:
        try:
            resolved = base.replace(**v.overrides).to_dict()
        except ParameterError:
            resolved = dict(invalid=dict(base=base_dict, overrides=v.overrides))
        key = _digest(dict(kind="variant", version=CACHE_VERSION, params=resolved, points=options.points,
                           omega_1_range=rng, time_domain=options.time_domain, ramp_rate=options.ramp_rate))
        specs.append(VariantSpec(key=key, study=study.name, label=v.label, group=v.group, value=v.value,
                                 base=base_dict, overrides=dict(v.overrides), points=options.points,
                                 omega_1_range=rng, time_domain=options.time_domain, ramp_rate=options.ramp_rate))
    return specs


def search_specs(study: Study, base, options: Options) -> list:
    base_dict = base.to_dict()
    rng = tuple(options.omega_1_range or study.omega_1_range)
    points = min(options.points, SEARCH_POINTS)
    out = []
    for s in study.searches:
        key = _digest(dict(kind="search", version=CACHE_VERSION, base=base_dict, sfd=s.sfd, ersfd=s.ersfd,
                           target=s.target, bracket=s.bracket, omega_1_range=rng, points=points))
        out.append(SearchSpec(key=key, mapping=s.mapping, base=base_dict, sfd=dict(s.sfd), ersfd=dict(s.ersfd),
                              target=s.target, bracket=tuple(s.bracket), omega_1_range=rng, points=points))
    return out


def batch_size(n: int, workers: int) -> int:
    """Variants per task: enough tasks to balance ``workers``, never more than MAX_BATCH each."""
    return max(1, min(MAX_BATCH, math.ceil(n / (4 * max(1, workers)))))


class Cache:
    """``DIR/cache/<key>.json``: one finished result per file, written atomically."""

    def __init__(self, output_dir: Path):
        self.dir = Path(output_dir) / "cache"

    def get(self, key: str) -> dict | None:
        path = self.dir / f"{key}.json"
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            return None

    def put(self, key: str, result: dict) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        tmp = self.dir / f".{key}.{os.getpid()}.{threading.get_ident()}.tmp"
        tmp.write_text(json.dumps(result, allow_nan=False, default=float))
        tmp.replace(self.dir / f"{key}.json")


def _refuse_closed_port(scheduler: str) -> None:
    """ClusterError at once if nothing listens on a TCP scheduler address: ``Client`` retries a
    refused connection until CONNECT_TIMEOUT, a wait that tells the user nothing more."""
    scheme, location = parse_address(scheduler)
    if scheme != "tcp":
        return
    try:
        with socket.create_connection(parse_host_port(location), timeout=CONNECT_TIMEOUT):
            pass
    except ConnectionRefusedError:
        raise ClusterError(f"the Dask scheduler at {scheduler} does not answer (connection refused)") from None
    except (OSError, ValueError):
        pass   # a timeout or a name that does not resolve: Client reports it, within CONNECT_TIMEOUT


@contextlib.contextmanager
def connected_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client``, closed on exit: on ``scheduler`` if given (ClusterError if it
    does not answer within CONNECT_TIMEOUT s), else on a new :func:`local_cluster` of
    ``workers`` processes (closed after the client). No warm-up: each caller warms its own way.

    Closed with ``close()``, not as the Client's own context manager: that sets the current
    client in a ContextVar, which a command that enters this lazily and leaves it from another
    context (``study``'s exit stack) cannot reset."""
    if scheduler:
        _refuse_closed_port(scheduler)
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"the Dask scheduler at {scheduler} does not answer within "
                               f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__})") from None
        try:
            yield client
        finally:
            client.close()
        return
    with local_cluster(workers) as cluster:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client`` as :func:`connected_client`, its workers warmed up by
    :class:`WarmUp` before it is handed out."""
    with connected_client(scheduler, workers) as client:
        _warm_up(client, scheduler or "the LocalCluster")
        yield client


def _warm_up(client, where: str) -> None:
    """Register :class:`WarmUp` on every worker (ClusterError naming ``where`` if they cannot)."""
    try:
        client.register_plugin(WarmUp(), name=WarmUp.name)
    except Exception as exc:   # a worker without ersfd_rig, or whose kernels fail: say so in one line
        raise ClusterError(f"the workers of {where} cannot load ersfd_rig's kernels "
                           f"({type(exc).__name__}: {exc}); is ersfd_rig installed on them?") from None


class WarmUp(WorkerPlugin):
    """A Dask worker plugin: each worker loads (or compiles, once) the numba kernels a variant
    uses when it joins (:func:`ersfd_rig.campaign.variant.warm_up`, off the worker's event loop),
    so no task pays for them. Idempotent: a cluster that has it keeps it."""

    name = "ersfd-rig-warm-up"
    idempotent = True

    async def setup(self, worker):
        await asyncio.get_running_loop().run_in_executor(None, warm_up)


@contextlib.contextmanager
def local_cluster(workers: int | None = None):
    """A ``distributed.LocalCluster`` of ``workers`` processes (default: one per core), one thread
    each, numba, OpenMP and OpenBLAS pinned to one thread per worker, scheduler on 127.0.0.1 only."""
    n = workers or os.cpu_count() or 1
    # no statistical profiler in the workers: its 100 Hz stack sampling takes the GIL from the tasks
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR,
                               env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    try:
        yield cluster
    finally:
        cluster.close()


@dataclass
class CampaignResult:
    """Every variant's result (in the study's order), the searches, and what was computed now."""

    variants: list
    searches: list
    computed: int
    cached: int
    seconds: float
    workers: int

    @property
    def failed(self) -> list:
        return [r for r in self.variants + self.searches if r.get("status") != "ok"]


def run_campaign(study: Study, base, options: Options, output_dir, *, client=None, get_client=None,
                 scheduler: str | None = None, workers: int | None = None, progress=None) -> CampaignResult:
    """Compute (or take from the cache) every variant and search of ``study``.

    ``client``: an existing ``distributed.Client`` to use; ``get_client``: or a function returning
    one, called only when something is left to compute; else one is made by :func:`dask_client`
    (``scheduler``, ``workers``) when needed; ``progress``: an :class:`ersfd_rig.commands.progress.Progress`-
    like object advanced by one per finished variant or search.
    """
    t0 = time.perf_counter()
    cache = Cache(Path(output_dir))
    specs, searches = variant_specs(study, base, options), search_specs(study, base, options)
    done = {s.key: cache.get(s.key) for s in specs + searches}
    done = {k: v for k, v in done.items() if v is not None}
    # one computation per distinct key: variants sharing a rig (or repeated) are computed once
    pending = list({s.key: s for s in specs if s.key not in done}.values())
    pending_searches = list({s.key: s for s in searches if s.key not in done}.values())
    if progress is not None:
        progress.set(len(specs) + len(searches) - len(pending) - len(pending_searches))
    n_workers = 0
    if pending or pending_searches or scheduler:
        with contextlib.ExitStack() as stack:
            if client is None and get_client is not None:
                client = get_client()
            if client is None:
                client = stack.enter_context(dask_client(scheduler, workers))
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            _compute(client, pending, pending_searches, n_workers, cache, done, progress)
    computed = len(pending) + len(pending_searches)
    return CampaignResult(variants=[_with_key(done[s.key], s) for s in specs],
                          searches=[_with_key(done[s.key], s) for s in searches], computed=computed,
                          cached=len(specs) + len(searches) - computed, seconds=time.perf_counter() - t0,
                          workers=n_workers)


def _with_key(result: dict, spec) -> dict:
    # a cached result may come from another study sharing the rig: label it for this one
    if isinstance(spec, VariantSpec):
        return {**result, **spec.describe()}
    return {**result, "key": spec.key, "mapping": spec.mapping}


def _compute(client, pending, searches, n_workers, cache, done, progress) -> None:
    """Submit the harmonic-balance batches, the searches, then the run-up batches (smaller tasks
    last, so the workers finish together), and merge each variant's parts as they arrive."""
    size = batch_size(len(pending), n_workers)
    timed = [s for s in pending if s.time_domain]
    owner = {}
    for i in range(0, len(pending), size):
        owner[client.submit(compute_steady, pending[i:i + size], pure=False)] = ("steady", pending[i:i + size])
    for s in searches:
        owner[client.submit(compute_search, s, pure=False)] = ("search", [s])
    size = batch_size(len(timed), n_workers)
    for i in range(0, len(timed), size):
        owner[client.submit(compute_runups, timed[i:i + size], pure=False)] = ("runup", timed[i:i + size])
    parts = {s.key: {} for s in pending}
    for future in as_completed(list(owner)):
        kind, items = owner.pop(future)
        try:
            results = future.result()
            results = results if isinstance(results, list) else [results]
        except Exception as exc:  # the task itself failed (worker lost, import error): report, go on
            reason = f"task failed: {type(exc).__name__}: {exc}"
            results = [dict(s.describe() if isinstance(s, VariantSpec) else dict(key=s.key, mapping=s.mapping),
                            status="failed", reason=reason) for s in items]
        for spec, result in zip(items, results):
            if kind != "search":
                parts[spec.key][kind] = result
                got = parts[spec.key]
                if "steady" not in got or (spec.time_domain and "runup" not in got):
                    continue
                result = combine(spec, got["steady"], got.get("runup"))
            _finish(spec, result, cache, done, progress)
        future.release()


def _finish(spec, result, cache, done, progress) -> None:
    done[spec.key] = result
    if result.get("status") == "ok":
        cache.put(spec.key, result)
    if progress is not None:
        progress.update(1)
