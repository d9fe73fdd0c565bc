"""One batch of a campaign: each variant's steady-state curve and, batched, their run-ups.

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
  together by :class:`ersfd_rig.physics.integrator.BatchSimulation` (rtol 1e-6) from the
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

UM = 1e6
DEFAULT_RAMP_RATE = 1.0 / 122.914 ** 2     # alpha / w1^2 [-]: 1 rad/s^2 at Table 1's w1
CHUNK_SECONDS = 1.0
MIN_SAMPLE_RATE = 1000.0                   # Hz
SAMPLES_PER_REVOLUTION = 40
SEARCH_POINTS = 41                         # speeds per curve inside the fig. 4 zeta1 search
RUNUP_RTOL = 1e-6                          # integrator tolerance of the run-ups: its 1X error is ~1e-5
                                           # (bench/bench_integrator.py), far below the 2 % asked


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
    return dict(omega=float(omega), omega_1=float(omega / w1), um_0pk=float(amplitude * UM),
                um_pp=float(2.0 * amplitude * UM))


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
    from ersfd_rig.physics import steady_state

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
    from ersfd_rig.physics.oil_film import FilmModel

    return FilmModel.from_parameters(params.damper).dynamic


def steady_state_result(params, spec: VariantSpec) -> dict:
    """The harmonic-balance part of a variant's result (see the module docstring)."""
    from ersfd_rig.physics import linear, steady_state
    from ersfd_rig.physics.rotor import RotorModel

    rotor = RotorModel.from_parameters(params)
    fig = linear.linear_figures(rotor)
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
            rows.append([s.omega, s.omega_1, k, o.e * UM, o.disk_amplitude * UM, int(bool(o.stable)),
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


def _track(ramps: list, chunks_fn) -> dict:
    """Run the ramps together and order-track each; returns index -> per-revolution arrays."""
    from ersfd_rig.analysis.orbit import forward_backward
    from ersfd_rig.analysis.order_tracking import OrderTracker
    from ersfd_rig.physics.integrator import BatchSimulation

    sim = BatchSimulation([r.params for r in ramps], start="orbit", omega0=[r.w_lo for r in ramps],
                          rtol=RUNUP_RTOL)
    fs = max(MIN_SAMPLE_RATE, SAMPLES_PER_REVOLUTION * max(r.w_hi for r in ramps) / (2 * math.pi))
    fs = 100.0 * math.ceil(fs / 100.0)
    trackers = [OrderTracker(4, orders=(1,)) for _ in ramps]
    revs = [[] for _ in ramps]
    t_end = max(r.duration for r in ramps)
    while sim.time < t_end - 0.5 / fs:
        step = min(CHUNK_SECONDS, t_end - sim.time)
        chunk = sim.advance(step, [r.w_hi for r in ramps], [r.alpha for r in ramps], fs,
                            stations=("damper", "disk"))
        for j, r in enumerate(ramps):
            keep = chunk.t <= r.duration + 0.5 / fs
            if not keep.any():
                continue
            st = chunk.stations[j][keep]   # (n, 2 stations, 2)
            channels = np.ascontiguousarray(st.reshape(st.shape[0], 4).T)
            res = trackers[j].update(np.ascontiguousarray(chunk.t[keep]), np.ascontiguousarray(chunk.phi[j][keep]),
                                     np.ascontiguousarray(chunk.omega[j][keep]), channels)
            if len(res):
                v = res.vectors[:, :, 0]
                jr = forward_backward(v[:, 0], v[:, 1]).semi_major
                dk = forward_backward(v[:, 2], v[:, 3]).semi_major
                revs[j].append(np.column_stack([res.t_mid, res.omega_mean, res.omega_mean / r.w1, jr, dk]))
    out = {}
    for j, r in enumerate(ramps):
        out[r.index] = np.concatenate(revs[j]) if revs[j] else np.zeros((0, 5))
    return out, fs


def run_ups(items: list) -> tuple[dict, dict, float]:
    """Batched run-ups of ``items`` [(index, params, w_lo, w_hi, alpha, w1)]: (index -> revolutions
    array (t, omega, Omega_1, journal, disk [m])), (index -> failure reason), sample rate [Hz].
    A rig whose integration diverges is dropped with its reason and the rest run again."""
    from ersfd_rig.physics.integrator import DivergenceError

    ramps = [_Ramp(*it) for it in items]
    failed = {}
    fs = MIN_SAMPLE_RATE
    while ramps:
        try:
            out, fs = _track(ramps, None)
            return out, failed, fs
        except DivergenceError as exc:
            bad = ramps[exc.rig if exc.rig is not None else 0]
            failed[bad.index] = f"run-up integration diverged at t = {exc.time:.4g} s: {exc.reason}"
            ramps = [r for r in ramps if r is not bad]
    return {}, failed, fs


# --- a batch ---------------------------------------------------------------------------------

def _fail(spec: VariantSpec, reason: str, started: float) -> dict:
    return dict(spec.describe(), status="failed", reason=reason, seconds=time.perf_counter() - started)


def compute_batch(specs: list) -> list:
    """Results of a batch of :class:`VariantSpec` (one dict per spec, in order)."""
    from ersfd_rig.physics.parameters import load_parameters

    started = time.perf_counter()
    results, params = {}, {}
    for i, spec in enumerate(specs):
        t0 = time.perf_counter()
        try:
            params[i] = load_parameters(spec.base, spec.overrides)
            results[i] = dict(spec.describe(), status="ok", **steady_state_result(params[i], spec))
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            results[i] = _fail(spec, f"{type(exc).__name__}: {exc}", t0)
            params.pop(i, None)
            continue
        results[i]["seconds"] = time.perf_counter() - t0
    todo = [(i, params[i], *_ramp_of(specs[i], results[i])) for i in params if specs[i].time_domain]
    if todo:
        t0 = time.perf_counter()
        revs, failed, fs = run_ups(todo)
        share = (time.perf_counter() - t0) / len(todo)
        for i, reason in failed.items():
            results[i] = _fail(specs[i], reason, started)
        for i, arr in revs.items():
            results[i]["runup"] = _runup_summary(results[i], arr, fs, *_ramp_of(specs[i], results[i]))
            results[i]["runup_rows"] = (arr * np.array([1, 1, 1, UM, UM])).tolist()
            results[i]["seconds"] += share
    return [results[i] for i in range(len(specs))]


def _ramp_of(spec: VariantSpec, result: dict) -> tuple:
    w1 = result["linear"]["w1"]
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
    from ersfd_rig.physics.parameters import load_parameters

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
    try:
        lo, hi = (peak_ratio(spec, z) for z in spec.bracket)
        evaluations = [lo, hi]
        if (lo["ratio"] - spec.target) * (hi["ratio"] - spec.target) > 0:
            return dict(base, status="ok", found=False, evaluations=evaluations, seconds=time.perf_counter() - t0)

        def f(z):
            r = peak_ratio(spec, z)
            evaluations.append(r)
            return r["ratio"] - spec.target

        z = scipy.optimize.brentq(f, spec.bracket[0], spec.bracket[1], rtol=1e-3, xtol=1e-6)
        at = min(evaluations, key=lambda r: abs(r["zeta1"] - z))
        return dict(base, status="ok", found=True, zeta1=float(z), at=at,
                    evaluations=sorted(evaluations, key=lambda r: r["zeta1"]), seconds=time.perf_counter() - t0)
    except (ValueError, ArithmeticError) as exc:
        return dict(base, status="failed", reason=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0)
