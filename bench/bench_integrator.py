"""Benchmark of the time integrator on a Table 1 run-up (not a timed test: prints ratios).

Run: ``.venv/bin/python bench/bench_integrator.py`` (about a minute on 2 cores).

Measured side by side in one run, wall time per simulated second of a run-up from 0.5 w1 to
1.5 w1 (w1 = 122.914 rad/s) at 10 rad/s^2 (12.3 s simulated), started on the linearised orbit:

1. the rig integrator (numba DP5, rtol 1e-6: the 1X accuracy asked is 1e-4; the library's
   default is a more careful 1e-7) with 10 kHz output, its 1X damper amplitude
   against a tight reference (the same integrator at rtol 1e-11; cross-checked with scipy DOP853
   at rtol 1e-11 on the first second);
2. scipy ``solve_ivp`` LSODA and DOP853 at rtol 1e-8 on the same numba right-hand side (called
   from Python), 10 kHz ``t_eval`` output, on the run-up's first 2 s only (they are slow; the
   rig integrator is timed on the same 2 s for the ratio);
3. batches of N = 1, 16, 256 rigs (unbalance spread +-10 %) over the whole run-up, 1 kHz output,
   advanced in 1 s chunks: simulated seconds per wall second per rig;
4. ``damper.ring_state = dynamic`` (the ring as its own body, a 10-state right-hand side with the
   massless ring's balance) against ``reduced``: the right-hand side's cost per call (a numba loop
   over the states of a reduced run-up, the ring placed at its linear share; target <= 3x) and
   the whole run-up (steps, wall time).

numba compile (or cache load) time is excluded from the ratios and printed. The machine may be
shared: the load average is printed, each timing is the best of a few, and the batch lines give
the CPU time too (wall-clock factors drop under load, the side-by-side ratios much less).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "ersfd_rig"))

from ersfd_rig.physics import _integrator_kernels as kn  # noqa: E402
from ersfd_rig.physics import integrator as ig  # noqa: E402
from ersfd_rig.physics.parameters import load_parameters  # noqa: E402

W1 = 122.914
W_START, W_END, ALPHA = 0.5 * W1, 1.5 * W1, 10.0
DURATION = (W_END - W_START) / ALPHA
SCIPY_SEGMENT = 2.0
RTOL = 1e-6   # the rig integrator's tolerance here: the loosest decade that keeps the 1X error < 1e-4
PARAMS = load_parameters()


def one_x(t, phi, xd, yd):
    """1X damper amplitude [m] per whole revolution: demodulate by exp(-i phi), average."""
    z = (xd + 1j * yd) * np.exp(-1j * phi)
    rev = np.floor(phi / (2 * np.pi)).astype(int)
    edges = np.flatnonzero(np.diff(rev)) + 1
    return np.array([abs(seg.mean()) for seg in np.split(z, edges)[1:-1]])


def rig_run(rtol, fs, duration=DURATION):
    """One run-up (or its first ``duration`` s) of the rig integrator: (chunk, wall time [s])."""
    sim = ig.Simulation(PARAMS, start="orbit", omega0=W_START, rtol=rtol)
    t0 = time.perf_counter()
    c = sim.advance(duration, W_END, ALPHA, fs, stations=("damper",))
    return c, time.perf_counter() - t0


def scipy_run(method, rtol, fs, duration):
    """solve_ivp on the rig's numba right-hand side from the same start: (solution, wall [s])."""
    rp, rotor, film = ig.rig_vector(PARAMS)
    fp = film.vector
    pr = ig._Profile.make(0.0, W_START, 0.0, W_END, ALPHA)
    tr = pr[kn.PR_TR]

    def fun(t, y):
        dy = np.empty(8)
        kn.rhs(rp, fp, pr, 0 if t < tr else 1, t, y, dy)
        return dy

    q, qd = ig.linear_orbit(PARAMS, W_START)
    n = int(round(duration * fs))
    t_eval = np.arange(1, n + 1) / fs
    atol = rtol * ig.tolerance_scale(rotor, film)
    fun(0.0, np.concatenate([q, qd]))
    t0 = time.perf_counter()
    sol = solve_ivp(fun, (0.0, t_eval[-1]), np.concatenate([q, qd]), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"{method}: {sol.message}")
    return sol, wall


@njit(cache=True)
def _rhs_loop(rp, fp, pr, ys, repeat):
    """``repeat`` passes of kn.rhs over the states ys (n, N_MAX); returns a checksum."""
    dy = np.zeros(kn.N_MAX)
    s = 0.0
    for _ in range(repeat):
        for i in range(ys.shape[0]):
            d_r, k_r = kn.rhs(rp, fp, pr, 0, 0.0, ys[i], dy)
            s += dy[4] + d_r
    return s


def ring_cost():
    """Right-hand side cost and run-up of the dynamic ring against the reduced film, side by side."""
    dynamic = PARAMS.replace(**{"damper.ring_state": "dynamic"})
    c, _ = rig_run(RTOL, 2000)
    per_call = {}
    for name, params in (("reduced", PARAMS), ("dynamic", dynamic)):
        rp, _, film = ig.rig_vector(params)
        fp = film.vector
        pr = ig._Profile.make(0.0, W1, 0.0, W1, 0.0)
        ys = np.zeros((c.t.size, kn.N_MAX))
        ys[:, :4], ys[:, 4:8] = c.q, c.q_dot
        if film.dynamic:
            ys[:, 8:10] = ig.ring_split(film) * ig.station_displacement(c.q, PARAMS.rotor.l2)
        _rhs_loop(rp, fp, pr, ys[:2], 1)
        best = min(_timed(_rhs_loop, rp, fp, pr, ys, 20) for _ in range(5))
        per_call[name] = best / (20 * ys.shape[0])
    print(f"\nright-hand side per call, over the {c.t.size} states of the reduced run-up: reduced "
          f"{per_call['reduced'] * 1e9:.0f} ns, dynamic ring {per_call['dynamic'] * 1e9:.0f} ns "
          f"= {per_call['dynamic'] / per_call['reduced']:.2f}x (target <= 3x)")
    for name, params in (("reduced", PARAMS), ("dynamic", dynamic)):
        best = None
        for _ in range(3):
            sim = ig.Simulation(params, start="orbit", omega0=W_START, rtol=RTOL)
            t0 = time.perf_counter()
            run = sim.advance(DURATION, W_END, ALPHA, 10000, stations=("damper",))
            wall = time.perf_counter() - t0
            best = (wall, run) if best is None or wall < best[0] else best
        wall, run = best
        states = np.bincount(run.film_state, minlength=4) / run.t.size
        print(f"  run-up, {name:8s}: {DURATION / wall:5.0f}x real time, {run.steps} steps, peak eps "
              f"{run.film_eps.max():.3f}, suspension {100 * states[0]:.0f} % of the samples")


def _timed(fun, *args) -> float:
    t0 = time.perf_counter()
    fun(*args)
    return time.perf_counter() - t0


def damper(q):
    l2 = PARAMS.rotor.l2
    return q[..., 0] + l2 * q[..., 3], q[..., 1] - l2 * q[..., 2]


def main():
    start = t0 = time.perf_counter()
    ig.Simulation(PARAMS).advance(0.01, 10.0, 10.0, 1000)
    ig.BatchSimulation([PARAMS, PARAMS]).advance(0.01, 10.0, 10.0, 1000)
    print(f"numba compile / cache load: {time.perf_counter() - t0:.2f} s (excluded below)")
    print(f"run-up 0.5 -> 1.5 w1 at {ALPHA:g} rad/s^2: {DURATION:.2f} s simulated; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")

    ref, ref_wall = rig_run(1e-11, 10000)
    ref_1x = one_x(ref.t, ref.phi, ref.stations[:, 0, 0], ref.stations[:, 0, 1])
    peak = ref_1x.max()

    c, wall = min((rig_run(RTOL, 10000) for _ in range(3)), key=lambda r: r[1])
    err = np.max(np.abs(one_x(c.t, c.phi, c.stations[:, 0, 0], c.stations[:, 0, 1]) - ref_1x)) / peak
    print(f"rig integrator, rtol {RTOL:g}, 10 kHz output: {wall * 1e3 / DURATION:.2f} ms per "
          f"simulated s = {DURATION / wall:.0f}x real time; {c.steps} steps; 1X error vs reference "
          f"{err:.1e} (peak {peak * 1e6:.2f} um); reference (rtol 1e-11): {DURATION / ref_wall:.0f}x real time")

    # scipy on the first seconds, and the rig integrator on the same segment
    seg, seg_wall = min((rig_run(RTOL, 10000, SCIPY_SEGMENT) for _ in range(3)), key=lambda r: r[1])
    n_seg = seg.t.size
    ref_seg = np.concatenate([ref.q[:n_seg], ref.q_dot[:n_seg]], axis=1)
    scale = np.max(np.abs(ref_seg[:, :2]))
    check, _ = scipy_run("DOP853", 1e-11, 10000, 1.0)
    cross = np.max(np.abs(check.y[:2].T - ref_seg[:check.t.size, :2])) / scale
    print(f"reference cross-check vs scipy DOP853 rtol 1e-11 (first 1 s): max x, y difference {cross:.1e} "
          "of the amplitude")
    per_s = {"rig DP5": seg_wall / SCIPY_SEGMENT}
    errs = {"rig DP5": np.max(np.abs(seg.q[:, :2] - ref_seg[:, :2])) / scale}
    for method in ("LSODA", "DOP853"):
        sol, w = min((scipy_run(method, 1e-8, 10000, SCIPY_SEGMENT) for _ in range(2)), key=lambda r: r[1])
        per_s[method] = w / SCIPY_SEGMENT
        errs[method] = np.max(np.abs(sol.y[:2].T - ref_seg[:, :2])) / scale
    print(f"\nfirst {SCIPY_SEGMENT:g} s of the run-up, 10 kHz output (state error: max |x, y - ref| / amplitude):")
    for name, v in per_s.items():
        ratio = v / per_s["rig DP5"]
        rtol = RTOL if name == "rig DP5" else 1e-8
        print(f"  {name:8s} rtol {rtol:g}: {v * 1e3:8.2f} ms per simulated s  ({ratio:6.1f}x the rig "
              f"integrator's time)  error {errs[name]:.1e}")

    print("\nbatch, whole run-up, 1 kHz output, 1 s chunks:")
    base = None
    for n in (1, 16, 256):
        rigs = [PARAMS.replace(**{"unbalance.delta": PARAMS.unbalance.delta * f})
                for f in np.linspace(0.9, 1.1, n)]
        best = None
        for _ in range(2 if n > 16 else 3):
            sim = ig.BatchSimulation(rigs, start="orbit", omega0=W_START, rtol=RTOL)
            t0, c0 = time.perf_counter(), time.process_time()
            left = DURATION
            while left > 1e-9:
                d = min(1.0, left)
                sim.advance(d, W_END, ALPHA, 1000)
                left -= d
            run = (time.perf_counter() - t0, time.process_time() - c0)
            best = run if best is None or run[0] < best[0] else best
        wall, cpu = best
        per_rig = DURATION * n / wall
        base = base or per_rig
        print(f"  N = {n:3d}: {wall:6.2f} s wall ({cpu:6.2f} s CPU), {per_rig:7.0f}x real time per rig "
              f"({per_rig / base:.1f}x N = 1)")
    ring_cost()
    print(f"\ntotal bench time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
