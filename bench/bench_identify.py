"""``ersfd-rig identify`` on the sample run-up: the multi-start on Dask against the same starts
one after another in one process, side by side, and the whole command's wall time.

The benchmarked case: fit unbalance (magnitude, phase) and zeta1 to recordings/table1_ersfd_run_up.mcap
(the ROS rig's Table 1 run-up, 105 -> 140 rad/s at 2 rad/s^2, 6 channels, ~330 speeds), from a
start that is not the answer (unbalance 2e-3 kg m at 1 rad, zeta1 0.03; from Table 1 itself the
fit has nothing to do). Printed: reading the recording (the rig's offline analysis), the
LocalCluster's start, the fit on Dask and the same starts in this process (their ratio, the model
solves, and that both find the same optimum), then, without ``--smoke``, the whole command in a
fresh process (imports, reading, cluster, fit, twin, PNGs) against the 20 s target. The
machine's load average is printed beside them: the machine is shared, say under what load a
figure was measured.

    source scripts/env.sh
    python bench/bench_identify.py [--smoke] [--starts N] [--workers 2]

``--smoke``: the band 115 .. 130 rad/s and two starts, no whole-command run, so the code paths
stay exercised (tests/bench/test_bench_smoke.py).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RECORDING = REPO / "recordings" / "table1_ersfd_run_up.mcap"
KEYS = ["unbalance.delta", "unbalance.phase", "supports.zeta1"]
START = {"unbalance.delta": 2e-3, "unbalance.phase": 1.0, "supports.zeta1": 0.03}
TARGET_WALL = 20.0     # s, the target for the whole command on 2 cores


def whole_command(starts: int) -> tuple[float, dict]:
    """(wall seconds, JSON) of one ``ersfd-rig identify`` in a fresh process."""
    sets = [a for k, v in START.items() for a in ("--set", f"{k}={v}")]
    with tempfile.TemporaryDirectory(prefix="bench_identify_") as out:
        cmd = [sys.executable, "-m", "ersfd_rig.cli", "identify", str(RECORDING), "--fit", ",".join(KEYS), *sets,
               "--output", out, "--starts", str(starts), "--json"]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
    if done.returncode:
        raise SystemExit(f"bench_identify: identify failed ({done.returncode}): {done.stderr.strip()}")
    return wall, json.loads(done.stdout)


def main(argv=None) -> int:
    from ersfd_rig.identification.fit import cluster_client, fit
    from ersfd_rig.identification.problem import FitProblem
    from ersfd_rig.identification.measured_response import measured_response
    from ersfd_rig.physics.parameters import load_parameters

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="small size, for CI")
    parser.add_argument("--starts", type=int, default=None, help="multi-start points (default: identify's; smoke 2)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    args = parser.parse_args(argv)
    from ersfd_rig.identification.fit import DEFAULT_STARTS

    starts = args.starts or (2 if args.smoke else DEFAULT_STARTS)
    band = (115.0, 130.0) if args.smoke else None
    print(f"identify {RECORDING.name} --fit {','.join(KEYS)} from {START}" + (f", band {band} rad/s" if band else ""))
    print(f"load average (1 min) at start {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    t0 = time.perf_counter()
    with cluster_client(None, args.workers) as client:
        print(f"LocalCluster of {args.workers} workers: {time.perf_counter() - t0:.2f} s to start "
              "(they warm up while the recording is read)")
        t0 = time.perf_counter()
        measured = measured_response(RECORDING, band)
        print(f"read the recording: {time.perf_counter() - t0:.2f} s ({measured.speeds.size} speeds x "
              f"{len(measured.channels)} channels)")
        problem = FitProblem(load_parameters(None, START).to_dict(), KEYS, [measured])
        on_dask = fit(problem, starts=starts, client=client)
    here = fit(problem, starts=starts)
    solves = lambda r: sum(s.solves for s in r.starts) + r.extra_solves   # noqa: E731
    print(f"{starts} starts on Dask:      {on_dask.seconds:.2f} s, {solves(on_dask)} model solves")
    print(f"{starts} starts in process:   {here.seconds:.2f} s, {solves(here)} model solves")
    print(f"ratio in process / Dask: {here.seconds / on_dask.seconds:.2f}")
    a, b = on_dask.intervals(), here.intervals()
    worst = max(abs(a[k]["value"] - b[k]["value"]) / max(abs(b[k]["value"]), 1e-12) for k in KEYS)
    print(f"same optimum: largest relative difference {worst:.1e}")
    for name, p in a.items():
        print(f"  {name} = {p['value']:.6g} {p['unit']} (95 %: {p['ci95'][0]:.6g} .. {p['ci95'][1]:.6g})")
    print(f"load average (1 min) at the end of the fits {os.getloadavg()[0]:.2f}")
    if not args.smoke:
        wall, d = whole_command(starts)
        verdict = "met" if wall < TARGET_WALL else "missed"
        print(f"whole command, {starts} starts on Dask: {wall:.1f} s wall (fit {d['fit']['seconds']:.1f} s, "
              f"{d['fit']['model_solves']} model solves); target < {TARGET_WALL:g} s: {verdict}, "
              f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
