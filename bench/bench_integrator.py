"""Benchmark of the time integrator on a Table 1 run-up (not a timed test: prints ratios).

Run: ``.venv/bin/python bench/bench_integrator.py`` (a few minutes on 2 cores: scipy is slow).

Measured side by side in one run, over the whole of one run-up from 0.5 w1 to 1.5 w1
(w1 = 122.914 rad/s) at 10 rad/s^2 (12.3 s simulated, through the critical speed), started on the
linearised orbit, with 10 kHz output:

1. a tight reference: the rig integrator at rtol 1e-11, cross-checked with scipy DOP853 at
   rtol 1e-11 on the first second;
2. at equal accuracy: the rig integrator (numba DP5) and scipy ``solve_ivp`` LSODA and DOP853 on
   the same numba right-hand side (called from Python), each at the loosest tolerance of the
   ladder 1e-3, 3e-4, 1e-4, ... 1e-10 (atol = rtol x the state scale, as the rig uses) that keeps
   the 1X damper amplitude within 1e-4 of the reference's peak at every revolution of the run;
   wall time per simulated second and the ratio to the rig integrator;
3. batches of N = 1, 16, 256 rigs (unbalance spread +-10 %) over the whole run-up, 1 kHz output,
   advanced in 1 s chunks: simulated seconds per wall second per rig;
4. ``damper.ring_state = dynamic`` (the ring as its own body, a 10-state right-hand side with the
   massless ring's balance) against ``reduced``: the right-hand side's cost per call (a numba loop
   over the states of a reduced run-up, the ring placed at its linear share; target <= 3x) and
   the whole run-up (steps, wall time).

``--ring`` runs part 4 alone (also with the ring's seepage holes and with a steel ring's mass).
``--smoke`` runs every part on the same code paths at a small size (0.9 -> 1.1 w1, 2 kHz, a short
tolerance ladder, batches of 1 and 4, single repeats) to check that the bench runs; its figures
are not the README's.

numba compile (or cache load) time is excluded from the ratios and printed. The machine may be
shared: the load average is printed beside the figures, each timing is the best of a few, and
the batch lines give the CPU time too (wall-clock factors drop under load, the side-by-side
ratios much less).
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
ACCURACY = 1e-4   # the 1X accuracy asked: max |1X - reference 1X| / reference peak
LADDER = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10)
FS = 10000
CHECK_SECONDS = 1.0          # s: the scipy DOP853 cross-check of the reference
BATCH_SIZES = (1, 16, 256)
REPEATS = 3                  # best of this many timings
RING_LOOPS = 20              # passes of the right-hand side loop per timing


def use_smoke_size() -> None:
    """``--smoke``: the same parts at a small size, through the critical speed still."""
    global W_START, W_END, DURATION, LADDER, FS, CHECK_SECONDS, BATCH_SIZES, REPEATS, RING_LOOPS
    W_START, W_END = 0.9 * W1, 1.1 * W1
    DURATION = (W_END - W_START) / ALPHA
    LADDER, FS, CHECK_SECONDS = (1e-3, 1e-4, 1e-5, 1e-6), 2000, 0.05
    BATCH_SIZES, REPEATS, RING_LOOPS = (1, 4), 1, 2
RTOL = ig.DEFAULT_RTOL   # part 4 runs at the rig's own tolerance (the simulator node's)
PARAMS = load_parameters()


def one_x(t, phi, xd, yd):
    """1X damper amplitude [m] per whole revolution: demodulate by exp(-i phi), average."""
    z = (xd + 1j * yd) * np.exp(-1j * phi)
    rev = np.floor(phi / (2 * np.pi)).astype(int)
    edges = np.flatnonzero(np.diff(rev)) + 1
    return np.array([abs(seg.mean()) for seg in np.split(z, edges)[1:-1]])


def rig_run(rtol, fs, duration=None):
    """One run-up (or its first ``duration`` s) of the rig integrator: (chunk, wall time [s])."""
    duration = DURATION if duration is None else duration
    sim = ig.Simulation(PARAMS, start="orbit", omega0=W_START, rtol=rtol)
    t0 = time.perf_counter()
    c = sim.advance(duration, W_END, ALPHA, fs, stations=("damper",))
    return c, time.perf_counter() - t0


def scipy_run(method, rtol, fs, duration):
    """solve_ivp on the rig's numba right-hand side from the same start: (solution, wall [s])."""
    rp, rotor, film = ig.rig_vector(PARAMS)
    fp = film.vector
    pr = ig.SpeedProfile.make(0.0, W_START, 0.0, W_END, ALPHA)
    tr = pr[kn.PR_TR]
    # the kernel reads and writes N_ALLOC-long states; scipy integrates the model's own states
    n_state = int(rp[kn.RP_NSTATE])
    full, dy = np.zeros(kn.N_ALLOC), np.zeros(kn.N_ALLOC)
    full[kn.Y_TW] = np.nan   # no ring velocity carried, as the rig integrator starts

    def fun(t, y):
        full[:n_state] = y
        kn.rhs(rp, fp, pr, 0 if t < tr else 1, t, full, dy)
        return dy[:n_state].copy()

    q, qd = ig.linear_orbit(PARAMS, W_START)
    y0 = np.concatenate([q, qd, np.zeros(n_state - kn.N_STATE)])
    n = int(round(duration * fs))
    t_eval = np.arange(1, n + 1) / fs
    atol = rtol * ig.tolerance_scale(rotor, film)[:n_state]
    fun(0.0, y0)
    t0 = time.perf_counter()
    sol = solve_ivp(fun, (0.0, t_eval[-1]), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"{method}: {sol.message}")
    return sol, wall


@njit(cache=True)
def _rhs_loop(rp, fp, pr, ys, repeat):
    """``repeat`` passes of kn.rhs over the states ys (n, N_ALLOC); returns a checksum."""
    dy = np.zeros(kn.N_ALLOC)
    s = 0.0
    for _ in range(repeat):
        for i in range(ys.shape[0]):
            d_r, k_r = kn.rhs(rp, fp, pr, 0, 0.0, ys[i], dy)
            s += dy[4] + d_r
    return s


def ring_cost():
    """Right-hand side cost and run-up of the dynamic ring against the reduced film, side by side."""
    dynamic = PARAMS.replace(**{"damper.ring_state": "dynamic"})
    variants = (("reduced", PARAMS), ("dynamic", dynamic),
                ("dynamic, seepage holes", dynamic.replace(**{"damper.seepage": "holes"})),
                ("dynamic, steel ring with mass", dynamic.replace(**{"damper.ring_density": 7850.0})))
    c, _ = rig_run(RTOL, 2000)
    per_call = {}
    for name, params in variants:
        rp, _, film = ig.rig_vector(params)
        fp = film.vector
        pr = ig.SpeedProfile.make(0.0, W1, 0.0, W1, 0.0)
        ys = np.zeros((c.t.size, kn.N_ALLOC))
        ys[:, :4], ys[:, 4:8] = c.q, c.q_dot
        ys[:, kn.Y_TW] = -1e-4   # a ring with mass: its velocity carried from one step (0.1 ms) back
        if film.dynamic:
            ys[:, 8:10] = ig.ring_split(film) * ig.station_displacement(c.q, PARAMS.rotor.l2)
        _rhs_loop(rp, fp, pr, ys[:2], 1)
        best = min(_timed(_rhs_loop, rp, fp, pr, ys, RING_LOOPS) for _ in range(REPEATS + 2))
        per_call[name] = best / (RING_LOOPS * ys.shape[0])
    print(f"\nright-hand side per call, over the {c.t.size} states of the reduced run-up "
          f"(load average {os.getloadavg()[0]:.2f}):")
    for name, _ in variants:
        print(f"  {name:30s} {per_call[name] * 1e9:5.0f} ns = {per_call[name] / per_call['reduced']:.2f}x reduced"
              + (" (target <= 3x)" if name == "dynamic" else ""))
    for name, params in (("reduced", PARAMS), ("dynamic", dynamic)):
        best = None
        for _ in range(REPEATS):
            sim = ig.Simulation(params, start="orbit", omega0=W_START, rtol=RTOL)
            t0 = time.perf_counter()
            run = sim.advance(DURATION, W_END, ALPHA, FS, stations=("damper",))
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


def rig_error_and_wall(rtol, ref_1x, peak):
    c, wall = rig_run(rtol, FS)
    return np.max(np.abs(one_x(c.t, c.phi, c.stations[:, 0, 0], c.stations[:, 0, 1]) - ref_1x)) / peak, wall


def scipy_error_and_wall(method, rtol, ref, ref_1x, peak):
    sol, wall = scipy_run(method, rtol, FS, DURATION)
    if sol.t.size != ref.t.size or not np.allclose(sol.t, ref.t, rtol=0, atol=1e-9):
        raise RuntimeError(f"{method}: output times differ from the reference's")
    xd, yd = damper(sol.y[:4].T)
    return np.max(np.abs(one_x(ref.t, ref.phi, xd, yd) - ref_1x)) / peak, wall


def loosest(run, repeats):
    """(rtol, 1X error, best wall) at the loosest LADDER tolerance meeting ACCURACY, or None."""
    for rtol in LADDER:
        err, wall = run(rtol)
        if err <= ACCURACY:
            walls = [wall] + [run(rtol)[1] for _ in range(repeats - 1)]
            return rtol, err, min(walls)
    return None


def main():
    start = t0 = time.perf_counter()
    ig.Simulation(PARAMS).advance(0.01, 10.0, 10.0, 1000)
    ig.BatchSimulation([PARAMS, PARAMS]).advance(0.01, 10.0, 10.0, 1000)
    print(f"numba compile / cache load: {time.perf_counter() - t0:.2f} s (excluded below)")
    print(f"run-up {W_START / W1:g} -> {W_END / W1:g} w1 at {ALPHA:g} rad/s^2: {DURATION:.2f} s simulated, {FS} Hz output; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores\n")

    ref, ref_wall = rig_run(1e-11, FS)
    ref_1x = one_x(ref.t, ref.phi, ref.stations[:, 0, 0], ref.stations[:, 0, 1])
    peak = ref_1x.max()
    check, _ = scipy_run("DOP853", 1e-11, FS, CHECK_SECONDS)
    n_check = check.t.size
    scale = np.max(np.abs(ref.q[:n_check, :2]))
    cross = np.max(np.abs(check.y[:2].T - ref.q[:n_check, :2])) / scale
    print(f"reference: rig integrator rtol 1e-11 ({DURATION / ref_wall:.0f}x real time, {ref_1x.size} "
          f"revolutions, 1X peak {peak * 1e6:.2f} um); vs scipy DOP853 rtol 1e-11 on the first {CHECK_SECONDS:g} s: "
          f"max x, y difference {cross:.1e} of the amplitude")

    print(f"\nequal accuracy, whole run-up: each at the loosest rtol with 1X error <= {ACCURACY:g} of the peak "
          f"(load average {os.getloadavg()[0]:.2f}):")
    results = {"rig DP5": loosest(lambda r: rig_error_and_wall(r, ref_1x, peak), REPEATS)}
    for method in ("LSODA", "DOP853"):
        results[method] = loosest(lambda r, m=method: scipy_error_and_wall(m, r, ref, ref_1x, peak), 1)
    base = results["rig DP5"][2]
    for name, found in results.items():
        if found is None:
            print(f"  {name:8s}: no tolerance down to {LADDER[-1]:g} met the accuracy")
            continue
        rtol, err, wall = found
        print(f"  {name:8s} rtol {rtol:7.0e}: 1X error {err:.1e}, {wall * 1e3 / DURATION:8.2f} ms per simulated s "
              f"= {DURATION / wall:6.0f}x real time  ({wall / base:6.1f}x the rig integrator's time)")

    print(f"\nbatch, whole run-up, 1 kHz output, 1 s chunks, rtol {results['rig DP5'][0]:g}:")
    base = None
    for n in BATCH_SIZES:
        rigs = [PARAMS.replace(**{"unbalance.delta": PARAMS.unbalance.delta * f})
                for f in np.linspace(0.9, 1.1, n)]
        best = None
        for _ in range(min(REPEATS, 2) if n > 16 else REPEATS):
            sim = ig.BatchSimulation(rigs, start="orbit", omega0=W_START, rtol=results["rig DP5"][0])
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
    if "--smoke" in sys.argv[1:]:
        use_smoke_size()
    if "--ring" in sys.argv[1:]:   # only part 4: the dynamic ring against the reduced film
        ring_cost()
    else:
        main()
