"""Fit the rig's parameters to measured 1X responses: bounded least squares, multi-start on Dask,
confidence intervals and identifiability from the Jacobian.

**Residual.** For every recording r, channel j and measured speed k the complex misfit
``(C_model - C_measured) / A_rj`` as its real and imaginary parts, with ``A_rj`` the channel's
largest measured 1X amplitude: each channel counts alike whatever its station's amplitude, and
amplitude and phase are fitted together (a phase error at the peak weighs as much as the same
distance in amplitude). The model is :mod:`model_response` on each recording's own ramp.

**Solver.** ``scipy.optimize.least_squares`` (trust-region reflective, bounded) in the
coordinates of :mod:`parameter_space` (log for scale parameters, radians for the phase). The
Jacobian is a forward difference of step :data:`FD_STEP` in those coordinates while iterating
and a central one at the optimum (for the statistics), all its rigs integrated in one batch
(one model solve per rig and recording is what the counts say).

**Multi-start.** The squeeze film's jumps and the phase's periodicity make the cost multi-modal:
the fit starts from the rig file's values (``--config`` / ``--set``) and from
:data:`DEFAULT_STARTS` - 1 more points (the unbalance phase turned by multiples of 90 deg, the
scale parameters a factor :data:`START_FACTOR` either way), each a Dask task (a LocalCluster by
default, or the ``--scheduler``'s workers); the lowest cost wins. Each start's unbalance is
first set to its linear least-squares value for that start's other parameters
(:func:`linear_unbalance`: the response is linear in the complex unbalance but for the film's
amplitude dependence), so no start spends its evaluations turning the phase round.

**Confidence intervals (95 %).** Linearised at the optimum: the covariance of the coordinates is
the sandwich ``(J^T J)^+ J^T diag(s_j^2) J (J^T J)^+`` with ``s_j^2`` the residual variance of
each channel (their noise may differ; with one variance for all it is ``s^2 (J^T J)^+``); the
half-width is Student's t(0.975, m - n) times its standard error. A log coordinate's interval
``exp(x +- h)`` is asymmetric in the value. The correlation matrix is the covariance's.

**Identifiability.** From the singular values of the weighted Jacobian: ``condition`` is
s_max / s_min in the fit's coordinates. The directions are the right singular vectors of the
Jacobian with unit columns (each key's sensitivity normalised, so the answer does not depend on
units or noise), mapped back to the fit's coordinates; the smallest such singular value's
inverse is Brun, Reichert and Kuensch's (2001) collinearity index. A direction is *poorly
determined* when its singular value is below 1 / :data:`COLLINEARITY_LIMIT` (the response's
change along it is compensated to within 10 % by the other keys: collinear, whatever the
noise). The keys carrying such a direction (a coefficient above
:data:`LOADING` of its largest) and any key whose own half-width exceeds POOR_HALF_WIDTH are
the ``poorly_determined`` keys (a key alone may be too noisy: 10 % in a log coordinate, 0.1 rad
in the phase). ``combinations`` are those directions, the coordinates' changes
along which the response stays (nearly) the same; ``determined`` the others. For example, the film's damping goes as mu / c^3, so with viscosity and clearance
fitted the response barely changes along (3, 1) in (log mu, log c): that direction is poorly
determined and ``log mu - 3 log c`` is what the data fix.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.optimize
import scipy.stats

from ersfd_rig.identification.model_response import MODEL_RTOL, ModelError, model_responses
from ersfd_rig.identification.parameter_space import LOG, PERIODIC, ParameterSpace, wrap_phase
from ersfd_rig.physics.parameters import ParameterError, load_parameters

FD_STEP = 1e-3               # forward-difference step in the fit's coordinates (log: 0.1 %; phase: 1 mrad)
POOR_HALF_WIDTH = 0.1        # a direction with a wider 95 % half-width is poorly determined
COLLINEARITY_LIMIT = 10.0    # Brun et al.'s collinearity index above which a direction is poorly determined
RELATIVE_FLOOR = 1e-9        # s_i / s_max below this: a null direction of the covariance's pseudo-inverse
LOADING = 0.3                # a key whose share of a poorly determined direction exceeds this (of the largest)
DEFAULT_STARTS = 2          # the rig file's start and one off it (the linear unbalance step takes the phase's
                            # periodicity away; more starts for a film with jumps: --starts N)
START_FACTOR = 2.0
PENALTY = 1e3                # residual of a parameter set whose rig is invalid or whose run-up diverges
MAX_EVALUATIONS = 60         # least_squares max_nfev per start


class FitError(RuntimeError):
    """The fit cannot run (no effect of a key, every start failed, ...)."""


def warm_up() -> None:
    """Import the fit's modules and load the integrator's numba kernels (a 0.05 s run of Table 1),
    so a worker's first start does not pay for them."""
    from ersfd_rig.physics.integrator import BatchSimulation

    BatchSimulation([load_parameters()], start="orbit", omega0=100.0).advance(0.05, 101.0, 1.0, 1000.0)


@contextlib.contextmanager
def cluster_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client`` for the starts: on ``scheduler`` (ClusterError if it does not
    answer within ``CONNECT_TIMEOUT`` s), else on a new LocalCluster of ``workers`` processes
    (the campaign's: one thread each, numba pinned to one thread). Every worker runs
    :func:`warm_up` first, not waited for: it overlaps the caller's reading of the recordings
    (the campaign's warm-up plugin, a harmonic-balance curve too, would block)."""
    from distributed import Client

    from ersfd_rig.campaign.cluster import CONNECT_TIMEOUT, ClusterError, local_cluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"the Dask scheduler at {scheduler} does not answer within "
                               f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__})") from None
        with client:
            warming = _warm_workers(client)
            yield client
            del warming
        return
    with local_cluster(workers) as cluster, Client(cluster) as client:
        warming = _warm_workers(client)
        yield client
        del warming


def _warm_workers(client) -> list:
    """One :func:`warm_up` task pinned to each worker, not waited for (the futures are kept, so
    the tasks are not released before they run)."""
    return [client.submit(warm_up, workers=[w], allow_other_workers=False, pure=False)
            for w in client.scheduler_info()["workers"]]


@dataclass
class FitProblem:
    """Everything a start needs (plain data: it pickles to Dask workers).

    ``base``: the start rig as a plain dict (``--config`` / ``--set``); ``keys``: the ``--fit``
    keys; ``measured``: one :class:`~ersfd_rig.identification.measured_response.MeasuredResponse`
    per recording; ``rtol``: the model's integrator tolerance.
    """

    base: dict
    keys: list
    measured: list
    rtol: float = MODEL_RTOL
    solves: int = field(default=0, compare=False)

    @property
    def space(self) -> ParameterSpace:
        return ParameterSpace(self.base, self.keys, len(self.measured))

    def weights(self) -> list[np.ndarray]:
        return [1.0 / m.peak_amplitudes for m in self.measured]

    def channel_index(self) -> np.ndarray:
        """Channel label (recording, channel) index of every residual entry."""
        labels, k = [], 0
        for m in self.measured:
            for _ in m.channels:
                labels.append(np.full(2 * m.speeds.size, k))
                k += 1
        return np.concatenate(labels)

    def responses(self, xs: Sequence[np.ndarray]) -> list[list[np.ndarray] | None]:
        """The model's 1X of every recording at each point of ``xs`` (None: invalid rig or
        diverged run-up), all in one batch where possible."""
        space = self.space
        cases, owners, out = [], [], [None] * len(xs)
        for i, x in enumerate(xs):
            try:
                rigs = [load_parameters(self.base, space.overrides(x, r)) for r in range(len(self.measured))]
            except ParameterError:
                continue
            owners.append(i)
            cases.extend(zip(rigs, self.measured))
        if not owners:
            return out
        self.solves += len(cases)
        try:
            flat = model_responses(cases, rtol=self.rtol)
        except ModelError:
            if len(owners) == 1:
                return out
            for i in owners:   # find the point that diverged: one at a time
                out[i] = self.responses([xs[i]])[0]
            return out
        n = len(self.measured)
        for k, i in enumerate(owners):
            out[i] = flat[k * n:(k + 1) * n]
        return out

    def residual_of(self, response: list[np.ndarray] | None) -> np.ndarray:
        size = sum(2 * m.response.size for m in self.measured)
        if response is None:
            return np.full(size, PENALTY)
        parts = []
        for m, c, w in zip(self.measured, response, self.weights()):
            d = (c - m.response) * w[:, None]
            parts.append(np.concatenate([d.real, d.imag], axis=1).ravel())
        return np.concatenate(parts)

    def residual_and_jacobian(self, x: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual at ``x`` and its forward-difference Jacobian; a step onto an invalid rig (e.g.
        J_p > 2 J_d past a thin disk's J_p = 2 J_d) is taken backwards instead."""
        steps = np.array(steps, float)
        eye = np.eye(x.size)
        responses = self.responses([x] + [x + steps[i] * eye[i] for i in range(x.size)])
        if responses[0] is not None:
            invalid = [i for i in range(x.size) if responses[i + 1] is None]
            if invalid:
                steps[invalid] *= -1.0
                for i, r in zip(invalid, self.responses([x + steps[i] * eye[i] for i in invalid])):
                    responses[i + 1] = r
        res = [self.residual_of(r) for r in responses]
        jac = np.column_stack([(res[i + 1] - res[0]) / steps[i] for i in range(x.size)])
        return res[0], jac

    def central_jacobian(self, x: np.ndarray, step: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
        """Residual at ``x`` and its central-difference Jacobian (second order: the forward
        difference's first-order error, ~1 % of a column near a sharp resonance, would hide an
        exact degeneracy), one-sided where a point is an invalid rig; for the statistics."""
        eye = np.eye(x.size)
        points = [x] + [x + step * eye[i] for i in range(x.size)] + [x - step * eye[i] for i in range(x.size)]
        responses = self.responses(points)
        res = [None if r is None else self.residual_of(r) for r in responses]
        if res[0] is None:
            raise FitError("the model cannot run at the fitted values")
        n = x.size
        cols = []
        for i in range(n):
            up, down = res[1 + i], res[1 + n + i]
            if up is not None and down is not None:
                cols.append((up - down) / (2 * step))
            elif up is not None:
                cols.append((up - res[0]) / step)
            elif down is not None:
                cols.append((res[0] - down) / step)
            else:
                raise FitError(f"--fit {self.space.names[i]}: no valid rig either side of the fitted value")
        return res[0], np.column_stack(cols)


def _steps(x: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Forward steps, backward where a forward one would leave the bounds."""
    return np.where(x + FD_STEP <= upper, FD_STEP, -FD_STEP)


@dataclass
class StartResult:
    """One start's outcome: its start ``x0``, optimum ``x``, ``cost`` (half the sum of squares),
    ``status`` text, evaluations and model solves, seconds."""

    x0: np.ndarray
    x: np.ndarray
    cost: float
    message: str
    evaluations: int
    jacobians: int
    solves: int
    seconds: float


def solve_from(problem: FitProblem, x0: np.ndarray, max_evaluations: int = MAX_EVALUATIONS,
               known: tuple | None = None) -> StartResult:
    """Bounded least squares from ``x0`` (one start; a Dask task). ``known``: (x, residual,
    Jacobian) already evaluated, reused if the search comes there (the start's check)."""
    t0 = time.perf_counter()
    problem.solves = 0
    lower, upper = problem.space.bounds
    cache: dict = {} if known is None else {np.asarray(known[0], float).tobytes(): tuple(known[1:])}

    def both(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residual_and_jacobian(x, _steps(x, upper))
        return cache[key]

    x0 = linear_unbalance(problem, np.clip(np.asarray(x0, float), lower, upper))
    sol = scipy.optimize.least_squares(lambda x: both(x)[0], x0, jac=lambda x: both(x)[1], bounds=(lower, upper),
                                       method="trf", x_scale=1.0, max_nfev=max_evaluations,
                                       xtol=1e-8, ftol=1e-10, gtol=1e-10)
    return StartResult(x0=x0, x=sol.x, cost=float(sol.cost), message=str(sol.message), evaluations=int(sol.nfev),
                       jacobians=int(sol.njev or 0), solves=problem.solves, seconds=time.perf_counter() - t0)


def _unbalance_index(space: ParameterSpace, recording: int) -> tuple[int | None, int | None]:
    found = {}
    for i, k in enumerate(space.keys):
        if k.key in ("unbalance.delta", "unbalance.phase") and k.recording in (None, recording):
            found[k.key] = i
    return found.get("unbalance.delta"), found.get("unbalance.phase")


def linear_unbalance(problem: FitProblem, x: np.ndarray) -> np.ndarray:
    """``x`` with each recording's fitted unbalance moved to its linear least-squares value for
    the other coordinates of ``x`` (one model solve). The response is linear in the complex
    unbalance ``U = delta exp(i phase)`` up to the film's amplitude dependence, so the best U
    for the weighted residual is ``sum w^2 conj(g) C_m / sum w^2 |g|^2`` with g the model's
    response per unit U: a closed-form step of the search (from the start's own model, nothing
    stored in a recording), after which a phase started on the wrong side needs no iterations.
    Only delta fitted: the best real scale of U; only the phase: the best rotation."""
    space = problem.space
    [response] = problem.responses([x])
    if response is None:
        return x
    lower, upper = space.bounds
    x = x.copy()
    for r, (m, c, w) in enumerate(zip(problem.measured, response, problem.weights())):
        i_d, i_p = _unbalance_index(space, r)
        if i_d is None and i_p is None:
            continue
        ww = (w ** 2)[:, None]
        num = complex(np.sum(ww * np.conj(c) * m.response))
        den = float(np.sum(ww * np.abs(c) ** 2))
        if den <= 0.0 or num == 0.0:
            continue
        ratio = num / den                 # the best U over the present one: C_model(U) = ratio C_model(U0)
        if i_d is not None and i_p is not None:
            x[i_d] += math.log(abs(ratio))
            x[i_p] += math.atan2(ratio.imag, ratio.real)
        elif i_d is not None and ratio.real > 0.0:
            x[i_d] += math.log(ratio.real)
        elif i_p is not None:
            x[i_p] += math.atan2(ratio.imag, ratio.real)
    return np.clip(x, lower, upper)


def start_points(space: ParameterSpace, n: int = DEFAULT_STARTS) -> list[np.ndarray]:
    """``n`` starts: the rig file's values first, then the phase turned by 90, 180, 270 deg and
    the scale parameters a factor START_FACTOR up or down (alternately), within the bounds."""
    x0 = space.x0
    lower, upper = space.bounds
    out = [x0]
    for k in range(1, n):
        x = x0.copy()
        for i, key in enumerate(space.keys):
            if key.coordinate == PERIODIC:
                x[i] += (k % 4) * math.pi / 2
            elif key.coordinate == LOG:
                x[i] += math.log(START_FACTOR) * (1 if k % 2 else -1) * (1 + (k - 1) // 4)
        out.append(np.clip(x, lower, upper))
    return out


@dataclass
class FitResult:
    """The fit's answer (``to_dict`` is the JSON of ``ersfd-rig identify``)."""

    problem: FitProblem
    best: StartResult
    starts: list
    x: np.ndarray
    jacobian: np.ndarray
    residual: np.ndarray
    response: list
    seconds: float
    extra_solves: int = 0      # model solves outside the starts (the effect check, the final Jacobian)

    # -- statistics -------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return max(1, self.residual.size - self.x.size)

    @property
    def t95(self) -> float:
        return float(scipy.stats.t.ppf(0.975, self.dof))

    @property
    def sigma(self) -> float:
        """Pooled residual standard deviation [-] (weighted units)."""
        return float(math.sqrt(self.residual @ self.residual / self.dof))

    def covariance(self) -> np.ndarray:
        """Sandwich covariance of the coordinates with per-channel residual variances."""
        J, r = self.jacobian, self.residual
        labels = self.problem.channel_index()
        var = np.zeros(r.size)
        scale = r.size / self.dof
        for k in np.unique(labels):
            sel = labels == k
            var[sel] = scale * np.mean(r[sel] ** 2)
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        keep = s > s[0] * RELATIVE_FLOOR
        inv = (Vt[keep].T / s[keep] ** 2) @ Vt[keep]        # (J^T J)^+
        meat = J.T @ (var[:, None] * J)
        cov = inv @ meat @ inv
        if not keep.all():   # a degenerate direction: its variance is unbounded
            for v in Vt[~keep]:
                cov += np.outer(v, v) * 1e12
        return cov

    def intervals(self) -> dict:
        space = self.problem.space
        cov = self.covariance()
        half = self.t95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
        out = {}
        for i, key in enumerate(space.keys):
            x, h = self.x[i], min(half[i], 700.0)
            if key.coordinate == LOG:
                value, lo, hi = math.exp(x), math.exp(x - h), math.exp(x + h)
            elif key.coordinate == PERIODIC:
                value = wrap_phase(x)
                lo, hi = value - h, value + h
            else:
                value, lo, hi = x, x - h, x + h
            out[key.name] = {"value": value, "ci95": [lo, hi], "unit": key.unit, "start": key.start,
                             "coordinate": key.coordinate, "half_width": float(half[i])}
        return out

    def correlation(self) -> dict:
        cov = self.covariance()
        d = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        corr = np.clip(cov / np.outer(d, d), -1.0, 1.0)
        names = self.problem.space.names
        return {"keys": names, "matrix": corr.tolist()}

    def identifiability(self) -> dict:
        space = self.problem.space
        J = self.jacobian
        s = np.linalg.svd(J, compute_uv=False)
        norms = np.maximum(np.linalg.norm(J, axis=0), 1e-300)
        _, s_unit, Vt = np.linalg.svd(J / norms, full_matrices=False)   # unit columns (Brun et al.)
        cov = self.covariance()
        marginal = self.t95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
        poor_keys, combinations, poor_dirs = set(), [], []
        for su, v in zip(s_unit, Vt):
            if su >= 1.0 / COLLINEARITY_LIMIT:
                continue
            dx = v / norms                       # the direction in the fit's coordinates
            dx = dx / np.linalg.norm(dx)
            poor_dirs.append(dx)
            half = self.t95 * math.sqrt(max(float(dx @ cov @ dx), 0.0))
            combinations.append(dict(_combination(space, dx), singular_value=float(su), ci95_half_width=half))
            poor_keys.update(space.names[i] for i in np.flatnonzero(np.abs(dx) > LOADING * np.abs(dx).max()))
        poor_keys.update(n for n, h in zip(space.names, marginal) if h > POOR_HALF_WIDTH)
        return {"condition": float(s[0] / max(s[-1], 1e-300)), "singular_values": s.tolist(),
                "collinearity_index": float(1.0 / max(s_unit[-1], 1e-300)),
                "poorly_determined": [n for n in space.names if n in poor_keys],
                "combinations": combinations, "determined": _determined(space, poor_dirs)}

    def nrmse(self) -> dict:
        """Per channel (``name`` or ``name@r`` with several recordings): RMS of |C_model - C_measured|
        over the speeds, divided by the channel's peak measured amplitude [-]."""
        out = {}
        several = len(self.problem.measured) > 1
        for r, (m, c) in enumerate(zip(self.problem.measured, self.response)):
            for j, name in enumerate(m.channels):
                rms = float(np.sqrt(np.mean(np.abs(c[j] - m.response[j]) ** 2)))
                out[f"{name}@{r}" if several else name] = rms / float(m.peak_amplitudes[j])
        return out

    def to_dict(self) -> dict:
        return {"parameters": self.intervals(), "correlation": self.correlation(),
                "identifiability": self.identifiability(), "residuals": self.nrmse(),
                "fit": {"cost": self.best.cost, "sigma": self.sigma, "residuals": int(self.residual.size),
                        "degrees_of_freedom": self.dof, "message": self.best.message,
                        "starts": [{"x0": s.x0.tolist(), "cost": s.cost, "evaluations": s.evaluations,
                                    "solves": s.solves, "seconds": s.seconds} for s in self.starts],
                        "model_solves": int(sum(s.solves for s in self.starts)) + self.extra_solves,
                        "seconds": self.seconds,
                        "weighting": "complex 1X misfit / channel's peak measured 1X amplitude",
                        "model": "batched integrator on each recording's ramp",
                        "recordings": [str(m.source) for m in self.problem.measured]}}

    def overrides(self, recording: int = 0) -> dict:
        """Dotted key -> fitted value of recording ``recording``'s rig (phase wrapped)."""
        space = self.problem.space
        out = space.overrides(self.x, recording)
        if "unbalance.phase" in out:
            out["unbalance.phase"] = wrap_phase(out["unbalance.phase"])
        return out


def _combination(space: ParameterSpace, v: np.ndarray) -> dict:
    """A vector ``v`` over the fit's coordinates as text and numbers, scaled so that its largest
    coefficient is +1."""
    v = v / v[np.argmax(np.abs(v))]
    terms = {space.coordinate_label(i): float(c) for i, c in enumerate(v) if abs(c) >= 0.05}
    text = " ".join(f"{'+' if c >= 0 else '-'} {abs(c):.2f} {label}" for label, c in terms.items())
    return {"terms": terms, "vector": v.tolist(), "text": text.lstrip("+ ").strip()}


def _determined(space: ParameterSpace, poor: list) -> list:
    """The combinations the data fix when ``poor`` directions are not: a basis of the linear
    functionals that stay constant along every poor direction (their orthogonal complement in
    the fit's coordinates); none when no direction is poor (every key is determined)."""
    if not poor:
        return []
    _, sv, Vt = np.linalg.svd(np.array(poor))
    rank = int(np.sum(sv > 1e-12))
    return [_combination(space, v) for v in Vt[rank:]]


def check_effects(problem: FitProblem) -> tuple[np.ndarray, np.ndarray]:
    """Residual and Jacobian at the start; FitError naming any key with no effect on the response."""
    space = problem.space
    x0 = space.x0
    r, J = problem.residual_and_jacobian(x0, _steps(x0, space.bounds[1]))
    if np.all(r == PENALTY):
        raise FitError("the model cannot run at the start values (invalid rig or diverged run-up)")
    norms = np.linalg.norm(J, axis=0)
    for name, n in zip(space.names, norms):
        if not n > 1e-9 * max(norms.max(), 1e-300):
            raise FitError(f"--fit {name}: has no effect on the measured 1X response of this rig")
    return r, J


def fit(problem: FitProblem, starts: int = DEFAULT_STARTS, client=None,
        max_evaluations: int = MAX_EVALUATIONS, progress=None) -> FitResult:
    """Fit ``problem`` from ``starts`` start points (on ``client``'s Dask workers, else here),
    at most ``max_evaluations`` residual evaluations per start; ``progress()`` is called as each
    start finishes."""
    t0 = time.perf_counter()
    problem.solves = 0
    known = (problem.space.x0, *check_effects(problem))
    checked = problem.solves
    points = start_points(problem.space, starts)
    if client is not None:
        from distributed import as_completed

        futures = client.map(solve_from, [problem] * len(points), points, max_evaluations=max_evaluations,
                             pure=False)
        for _ in as_completed(futures):
            if progress is not None:
                progress()
        results = client.gather(futures)
    else:
        results = []
        for i, x in enumerate(points):
            results.append(solve_from(problem, x, max_evaluations, known if i == 0 else None))
            if progress is not None:
                progress()
    best = min(results, key=lambda s: s.cost)
    if best.cost >= 0.5 * PENALTY ** 2:
        raise FitError("every start failed (invalid rigs or diverged run-ups)")
    problem.solves = 0
    r, J = problem.central_jacobian(best.x)
    response = problem.responses([best.x])[0]
    return FitResult(problem=problem, best=best, starts=list(results), x=best.x, jacobian=J, residual=r,
                     response=response, seconds=time.perf_counter() - t0, extra_solves=checked + problem.solves)
