"""Fit the rig's parameters to measured 1X responses: bounded least squares, multi-start on Dask,
confidence intervals and identifiability from the Jacobian.

**Solver.** ``scipy.optimize.least_squares`` (trust-region reflective, bounded) on the
weighted residual of :mod:`problem`, in the coordinates of :mod:`parameter_space` (log for scale
parameters, radians for the phase), with its forward-difference Jacobian while iterating and its
central one at the optimum (for the statistics).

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
``exp(x +- h)`` is asymmetric in the value. The correlation matrix is the covariance's; the
identifiability (condition, collinearity, the poorly determined keys and combinations) is
:mod:`identifiability`'s.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.stats

from ersfd_rig.identification.identifiability import identifiability
from ersfd_rig.identification.multi_start import DEFAULT_STARTS
from ersfd_rig.identification.parameter_space import LOG, PERIODIC, ParameterSpace, wrap_phase
from ersfd_rig.identification.problem import PENALTY, FitError, FitProblem, forward_steps
from ersfd_rig.physics.parameters import load_parameters

RELATIVE_FLOOR = 1e-9        # s_i / s_max below this: a null direction of the covariance's pseudo-inverse
START_FACTOR = 2.0           # the further starts' scale parameters: a factor 2 up or down
MAX_EVALUATIONS = 60         # least_squares max_nfev per start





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
    from ersfd_rig.campaign.cluster import connected_client

    with connected_client(scheduler, workers) as client:
        warming = _warm_workers(client)
        yield client
        del warming


def _warm_workers(client) -> list:
    """One :func:`warm_up` task pinned to each worker, not waited for (the futures are kept, so
    the tasks are not released before they run)."""
    return [client.submit(warm_up, workers=[w], allow_other_workers=False, pure=False)
            for w in client.scheduler_info()["workers"]]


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
            cache[key] = problem.residual_and_jacobian(x, forward_steps(x, upper))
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
        """:func:`~ersfd_rig.identification.identifiability.identifiability` at the optimum."""
        return identifiability(self.problem.space, self.jacobian, self.covariance(), self.t95)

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


def check_effects(problem: FitProblem) -> tuple[np.ndarray, np.ndarray]:
    """Residual and Jacobian at the start; FitError naming any key with no effect on the response."""
    space = problem.space
    x0 = space.x0
    r, J = problem.residual_and_jacobian(x0, forward_steps(x0, space.bounds[1]))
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
