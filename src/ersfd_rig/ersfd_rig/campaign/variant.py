"""A campaign's tasks: a batch's steady-state curves (:func:`compute_steady`), a batch's run-ups
integrated together (:func:`compute_runups`), and a variant's result from the two (:func:`combine`).

For every variant (a :class:`VariantSpec`):

- **harmonic balance** (:func:`ersfd_rig.physics.steady_state.harmonic_balance_curve`): every
  root at each of ``points`` speeds from ``omega_1_range[0] w1`` to ``omega_1_range[1] w1`` (w1
  the variant's own first critical speed), its stability, the run-up and run-down branches and
  their jumps. The peak of the run-up branch is refined between the grid neighbours of its
  maximum (bounded Brent on the branch's amplitude, to 1e-7 w1), for the journal (the damper
  station, the paper's amplitude) and the disk separately.
- **run-up** (unless ``time_domain`` is off): the same speed range ramped at
  ``alpha = ramp_rate w1^2`` [rad/s^2] (the dimensionless rate ``alpha / w1^2`` is held across
  variants; the default 6.62e-5 is 1 rad/s^2 at Table 1's w1), all the batch's rigs integrated
  together by :class:`ersfd_rig.physics.integrator.BatchSimulation` (rtol :data:`RUNUP_RTOL`,
  sampled at :data:`SAMPLES_PER_REVOLUTION` per revolution of the top speed) from the
  linearised orbit at the start speed, and order-tracked per rig with the rig's own 1X tracker
  (:class:`ersfd_rig.analysis.order_tracking.OrderTracker`); the 1X amplitude is the semi-major
  axis of the 1X orbit (:func:`ersfd_rig.analysis.orbit.forward_backward`).

Amplitudes are reported in um, 0-peak (the orbit radius) and peak-to-peak (twice it). A variant
that fails (invalid value, no steady orbit, integration diverged) comes back with
``status = "failed"`` and the reason; the rest of the batch completes.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ersfd_rig.analysis.orbit import forward_backward
from ersfd_rig.analysis.order_tracking import OrderTracker
from ersfd_rig.physics import linear, steady_state
from ersfd_rig.physics.integrator import BatchSimulation, DivergenceError
from ersfd_rig.physics.oil_film import FilmModel
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.units import UM_PER_M

DEFAULT_RAMP_RATE_PER_W1_SQ = 1.0 / 122.914 ** 2     # alpha / w1^2 [-]: 1 rad/s^2 at Table 1's w1
CHUNK_SECONDS = 4.0                        # s of run-up per integrator call (fewer Python round trips)
SEARCH_POINTS = 41                         # speeds per curve inside the fig. 4 zeta1 search
# The run-ups' numerics, the loosest that keep every paper-study variant's run-up peak (journal and
# disk) within 1e-3 relative of a tight reference (rtol 1e-9, 80 samples per revolution;
# tests/campaign/test_runup_accuracy.py checks it): the step is mostly bound by stability (the
# rotor's ~930 rad/s mode), not by rtol; the 1X tracker's trapezoid over the revolution sets the rest.
RUNUP_RTOL = 1e-4                          # integrator tolerance (the loosest that keeps the 1e-3 above)
SAMPLES_PER_REVOLUTION = 20                # at the highest speed of the batch, fed to the 1X tracker


@dataclass(frozen=True)
class VariantSpec:
    """Everything a worker needs for one variant (plain data, so it pickles and hashes)."""

    key: str                 # hash of the inputs (cache file name)
    study: str
    label: str
    group: str
    value: float | None
    base: dict               # the base rig (parameters dict)
    overrides: dict          # dotted key -> value on top of base
    points: int
    omega_1_range: tuple
    time_domain: bool
    ramp_rate: float

    def describe(self) -> dict:
        return dict(key=self.key, study=self.study, label=self.label, group=self.group, value=self.value,
                    overrides=dict(self.overrides))


def _peak_dict(omega: float, w1: float, amplitude: float) -> dict:
    return dict(omega=float(omega), omega_1=float(omega / w1), um_0pk=float(amplitude * UM_PER_M),
                um_pp=float(2.0 * amplitude * UM_PER_M))


def _branch_orbits(curve, branch) -> list:
    """The orbit the tracked branch sits on at each speed (None where it has none)."""
    out = []
    for sol, e in zip(curve.solutions, branch.e):
        out.append(min(sol.orbits, key=lambda o: abs(o.e - e)) if sol.orbits else None)
    return out


def refine_peak(rotor, curve, film, amplitude) -> tuple[float, float]:
    """(omega [rad/s], amplitude [m]) of the run-up branch's maximum of ``amplitude(orbit)``,
    refined between the grid neighbours of the grid maximum (bounded Brent on the branch: at each
    trial speed the root nearest the grid maximum's orbit)."""

    speeds = curve.speeds
    orbits = _branch_orbits(curve, curve.run_up)
    values = np.array([amplitude(o) if o is not None else 0.0 for o in orbits])
    i = int(np.argmax(values))
    if i == 0 or i == len(speeds) - 1:
        return float(speeds[i]), float(values[i])   # at the edge of the range: nothing to refine
    ref = orbits[i].e

    def neg(w):
        sol = steady_state.harmonic_balance(rotor, w, film, stability=False, w1=curve.w1)
        if not sol.orbits:
            return 0.0
        return -amplitude(min(sol.orbits, key=lambda o: abs(o.e - ref)))

    opt = scipy.optimize.minimize_scalar(neg, bounds=(speeds[i - 1], speeds[i + 1]), method="bounded",
                                         options=dict(xatol=1e-7 * curve.w1))
    if -opt.fun > values[i]:
        return float(opt.x), float(-opt.fun)
    return float(speeds[i]), float(values[i])


def _speeds(spec: VariantSpec, w1: float) -> np.ndarray:
    lo, hi = spec.omega_1_range
    return np.linspace(lo * w1, hi * w1, spec.points)


def _dynamic_ring(params) -> bool:
    return FilmModel.from_parameters(params.damper).dynamic


def steady_state_result(params, spec: VariantSpec) -> dict:
    """The harmonic-balance part of a variant's result (see the module docstring)."""

    rotor = RotorModel.from_parameters(params)
    fig = linear.linear_summary(rotor)
    film = None if _dynamic_ring(params) else steady_state.default_film(rotor)   # None: the ring's own balance
    speeds = _speeds(spec, fig.w1)
    curve = steady_state.harmonic_balance_curve(rotor, speeds, film)
    wj, aj = refine_peak(rotor, curve, film, lambda o: o.e)
    wd, ad = refine_peak(rotor, curve, film, lambda o: o.disk_amplitude)
    up, down = _branch_orbits(curve, curve.run_up), _branch_orbits(curve, curve.run_down)
    roots = [len(s.orbits) for s in curve.solutions]
    hb = dict(
        peak=dict(journal=_peak_dict(wj, fig.w1, aj), disk=_peak_dict(wd, fig.w1, ad),
                  eps=float(aj / params.damper.clearance)),
        jumps=[j.to_dict() for j in curve.jumps], max_roots=int(max(roots)),
        multi_root_speeds=int(sum(r > 1 for r in roots)),
        unstable_orbits=int(sum(o.stable is False for s in curve.solutions for o in s.orbits)),
        contact=bool(any(o.contact for s in curve.solutions for o in s.orbits)))
    rows = []
    for s, u, d in zip(curve.solutions, up, down):
        for k, o in enumerate(s.orbits):
            rows.append([s.omega, s.omega_1, k, o.e * UM_PER_M, o.disk_amplitude * UM_PER_M, int(bool(o.stable)),
                         int(o is u), int(o is d), o.state, int(o.contact)])
    linear_fig = dict(w1=fig.w1, omega_0=fig.omega_0, U=fig.U, B=fig.B)
    return dict(linear=linear_fig, hb=hb, hb_rows=rows)


HB_COLUMNS = ("omega_rad_s", "omega_1", "root", "journal_um_0pk", "disk_um_0pk", "stable", "on_run_up",
              "on_run_down", "ring_state", "contact")
RUNUP_COLUMNS = ("t_s", "omega_rad_s", "omega_1", "journal_um_0pk", "disk_um_0pk")


# --- the batched run-up ------------------------------------------------------------------------

@dataclass
class _Ramp:
    index: int               # position in the batch
    params: object
    w_lo: float
    w_hi: float
    alpha: float
    w1: float

    @property
    def duration(self) -> float:
        return (self.w_hi - self.w_lo) / self.alpha


def sample_rate(ramps: list, samples_per_revolution: float) -> float:
    """The batch's common sample rate [Hz]: ``samples_per_revolution`` at its highest speed,
    rounded up to 10 Hz."""
    fs = samples_per_revolution * max(r.w_hi for r in ramps) / (2 * math.pi)
    return 10.0 * math.ceil(fs / 10.0)


def _track(ramps: list, rtol: float, samples_per_revolution: float, chunk_seconds: float) -> tuple[dict, float]:
    """Run the ramps together and order-track each; returns (index -> per-revolution arrays, fs)."""

    sim = BatchSimulation([r.params for r in ramps], start="orbit", omega0=[r.w_lo for r in ramps], rtol=rtol)
    fs = sample_rate(ramps, samples_per_revolution)
    trackers = [OrderTracker(4, orders=(1,)) for _ in ramps]
    revs = [[] for _ in ramps]
    t_end = max(r.duration for r in ramps)
    while sim.time < t_end - 0.5 / fs:
        step = min(chunk_seconds, t_end - sim.time)
        chunk = sim.advance(step, [r.w_hi for r in ramps], [r.alpha for r in ramps], fs,
                            stations=("damper", "disk"))
        for j, r in enumerate(ramps):
            n = int(np.searchsorted(chunk.t, r.duration + 0.5 / fs, side="right"))   # the rig's ramp only
            if n == 0:
                continue
            channels = np.ascontiguousarray(chunk.stations[j, :n].reshape(n, 4).T)
            res = trackers[j].update(chunk.t[:n], np.ascontiguousarray(chunk.phi[j, :n]),
                                     np.ascontiguousarray(chunk.omega[j, :n]), channels)
            if len(res):
                v = res.vectors[:, :, 0]
                jr = forward_backward(v[:, 0], v[:, 1]).semi_major
                dk = forward_backward(v[:, 2], v[:, 3]).semi_major
                revs[j].append(np.column_stack([res.t_mid, res.omega_mean, res.omega_mean / r.w1, jr, dk]))
    out = {}
    for j, r in enumerate(ramps):
        out[r.index] = np.concatenate(revs[j]) if revs[j] else np.zeros((0, 5))
    return out, fs


def run_ups(items: list, rtol: float = RUNUP_RTOL, samples_per_revolution: float = SAMPLES_PER_REVOLUTION,
            chunk_seconds: float = CHUNK_SECONDS) -> tuple[dict, dict, float]:
    """Batched run-ups of ``items`` [(index, params, w_lo, w_hi, alpha, w1)]: (index -> revolutions
    array (t, omega, Omega_1, journal, disk [m])), (index -> failure reason), sample rate [Hz].
    ``rtol``: the integrator's tolerance; ``samples_per_revolution`` at the highest speed, fed to
    the tracker; ``chunk_seconds`` [s] per integrator call. A rig whose integration diverges is
    dropped with its reason and the rest run again."""

    ramps = [_Ramp(*it) for it in items]
    failed = {}
    fs = 0.0
    while ramps:
        try:
            out, fs = _track(ramps, rtol, samples_per_revolution, chunk_seconds)
            return out, failed, fs
        except DivergenceError as exc:
            bad = ramps[exc.rig if exc.rig is not None else 0]
            failed[bad.index] = f"run-up integration diverged at t = {exc.time:.4g} s: {exc.reason}"
            ramps = [r for r in ramps if r is not bad]
    return {}, failed, fs


# --- a batch ---------------------------------------------------------------------------------

def _fail(spec: VariantSpec, reason: str, seconds: float) -> dict:
    return dict(spec.describe(), status="failed", reason=reason, seconds=seconds)


def _params(spec: VariantSpec):
    return load_parameters(spec.base, spec.overrides)


_FAILURES = (ValueError, ArithmeticError, np.linalg.LinAlgError)


def compute_steady(specs: list) -> list:
    """The harmonic-balance part of each :class:`VariantSpec` of a batch (one dict per spec, in
    order): the variant's result without its run-up."""
    results = []
    for spec in specs:
        t0 = time.perf_counter()
        try:
            res = dict(spec.describe(), status="ok", **steady_state_result(_params(spec), spec))
        except _FAILURES as exc:
            res = _fail(spec, f"{type(exc).__name__}: {exc}", 0.0)
        res["seconds"] = time.perf_counter() - t0
        results.append(res)
    return results


def compute_runups(specs: list) -> list:
    """The run-ups of a batch of :class:`VariantSpec`, integrated together (one dict per spec, in
    order): ``status``, and if ok the revolutions array ``revolutions`` (t, omega, Omega_1,
    journal, disk [m]), ``sample_rate`` [Hz], ``ramp`` (w_lo, w_hi, alpha, w1); or the ``reason``."""

    t0 = time.perf_counter()
    results, todo = {}, []
    for i, spec in enumerate(specs):
        try:
            params = _params(spec)
            w1 = linear.first_critical_speed(RotorModel.from_parameters(params))
        except _FAILURES as exc:
            results[i] = dict(status="failed", reason=f"{type(exc).__name__}: {exc}")
            continue
        todo.append((i, params, *ramp_of(spec, w1)))
    revs, failed, fs = run_ups(todo) if todo else ({}, {}, 0.0)
    share = (time.perf_counter() - t0) / max(1, len(todo))
    for i, reason in failed.items():
        results[i] = dict(status="failed", reason=reason, seconds=share)
    for (i, _, *ramp) in todo:
        if i in revs:
            results[i] = dict(status="ok", revolutions=revs[i], sample_rate=fs, ramp=tuple(ramp), seconds=share)
    return [results[i] for i in range(len(specs))]


def combine(spec: VariantSpec, steady: dict, runup: dict | None) -> dict:
    """A variant's result from its harmonic-balance part and its run-up part (None: no run-up):
    failed with the first failure's reason, else the steady result with the run-up's summary,
    rows [um] and the time spent."""
    if steady.get("status") != "ok":
        return steady
    if runup is None:
        return steady
    seconds = steady["seconds"] + runup.get("seconds", 0.0)
    if runup["status"] != "ok":
        return _fail(spec, runup["reason"], seconds)
    arr, fs, ramp = runup["revolutions"], runup["sample_rate"], runup["ramp"]
    return dict(steady, runup=_runup_summary(steady, arr, fs, *ramp),
                runup_rows=(arr * np.array([1, 1, 1, UM_PER_M, UM_PER_M])).tolist(), seconds=seconds)


def ramp_of(spec: VariantSpec, w1: float) -> tuple:
    """(w_lo, w_hi [rad/s], alpha [rad/s^2], w1 [rad/s]) of a variant's run-up."""
    lo, hi = spec.omega_1_range
    return lo * w1, hi * w1, spec.ramp_rate * w1 * w1, w1


def _runup_summary(result: dict, arr: np.ndarray, fs: float, w_lo, w_hi, alpha, w1) -> dict:
    out = dict(alpha=alpha, duration=(w_hi - w_lo) / alpha, sample_rate=fs, rtol=RUNUP_RTOL,
               revolutions=int(len(arr)))
    if not len(arr):
        return dict(out, peak=None, ratio=None)
    ij, idk = int(np.argmax(arr[:, 3])), int(np.argmax(arr[:, 4]))
    peak = dict(journal=_peak_dict(arr[ij, 1], w1, arr[ij, 3]), disk=_peak_dict(arr[idk, 1], w1, arr[idk, 4]))
    hb = result["hb"]["peak"]
    ratio = dict(journal=peak["journal"]["um_0pk"] / hb["journal"]["um_0pk"],
                 disk=peak["disk"]["um_0pk"] / hb["disk"]["um_0pk"])
    return dict(out, peak=peak, ratio=ratio)


# --- fig. 4: the support damping for a 10 % lower ERSFD peak ------------------------------------

@dataclass(frozen=True)
class SearchSpec:
    """A :class:`ersfd_rig.campaign.studies.ZetaSearch` with its base rig and speed range."""

    key: str
    mapping: str
    base: dict
    sfd: dict
    ersfd: dict
    target: float
    bracket: tuple
    omega_1_range: tuple
    points: int


def peak_ratio(spec: SearchSpec, zeta1: float) -> dict:
    """ERSFD over SFD journal peak (harmonic balance, refined) at support damping ``zeta1``."""

    peaks = {}
    for name, ov in (("sfd", spec.sfd), ("ersfd", spec.ersfd)):
        p = load_parameters(spec.base, {**ov, "supports.damping": None, "supports.zeta1": float(zeta1)})
        vs = VariantSpec("", "", "", "", None, {}, {}, spec.points, spec.omega_1_range, False, 0.0)
        peaks[name] = steady_state_result(p, vs)["hb"]["peak"]["journal"]["um_0pk"]
    return dict(zeta1=float(zeta1), sfd_um_0pk=peaks["sfd"], ersfd_um_0pk=peaks["ersfd"],
                ratio=peaks["ersfd"] / peaks["sfd"])


def compute_search(spec: SearchSpec) -> dict:
    """The zeta1 in ``bracket`` where the peak ratio equals ``target`` (brentq, xtol 1e-3 relative)."""
    t0 = time.perf_counter()
    base = dict(key=spec.key, mapping=spec.mapping, target=spec.target, bracket=list(spec.bracket))
    seen = {}      # zeta1 -> evaluation: brentq evaluates the bracket ends again, solve them once

    def evaluate(z):
        if z not in seen:
            seen[z] = peak_ratio(spec, z)
        return seen[z]

    try:
        lo, hi = (evaluate(z) for z in spec.bracket)
        evaluations = [lo, hi]
        if (lo["ratio"] - spec.target) * (hi["ratio"] - spec.target) > 0:
            return dict(base, status="ok", found=False, evaluations=evaluations, seconds=time.perf_counter() - t0)

        def f(z):
            r = evaluate(z)
            if r not in evaluations:
                evaluations.append(r)
            return r["ratio"] - spec.target

        z = scipy.optimize.brentq(f, spec.bracket[0], spec.bracket[1], rtol=1e-3, xtol=1e-6)
        at = min(evaluations, key=lambda r: abs(r["zeta1"] - z))
        return dict(base, status="ok", found=True, zeta1=float(z), at=at,
                    evaluations=sorted(evaluations, key=lambda r: r["zeta1"]), seconds=time.perf_counter() - t0)
    except (ValueError, ArithmeticError) as exc:
        return dict(base, status="failed", reason=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0)


def warm_up() -> float:
    """Load (or compile, the first time on a machine) every numba kernel a variant uses, by a
    3-speed harmonic-balance curve and a 0.1 s run-up of Table 1's rig; returns the seconds taken."""

    t0 = time.perf_counter()
    spec = VariantSpec("", "", "", "", None, {}, {}, 3, (0.9, 1.1), True, DEFAULT_RAMP_RATE_PER_W1_SQ)
    params = load_parameters()
    result = steady_state_result(params, spec)
    w1 = result["linear"]["w1"]
    run_ups([(0, params, w1, 1.01 * w1, 12.0 * w1, w1)])
    return time.perf_counter() - t0
