"""Wall time and model solves of ``ersfd-rig identify`` on the sample run-up: the multi-start on
Dask against a single start in process (no cluster), side by side.

The issue's case: fit unbalance (magnitude, phase) and zeta1 to recordings/table1_ersfd_run_up.mcap
(the ROS rig's Table 1 run-up, 105 -> 140 rad/s at 2 rad/s^2, 6 channels), starting from a rig
that is not the answer (``--set unbalance.delta=2e-3 --set unbalance.phase=1.0 --set
supports.zeta1=0.03``; from Table 1 itself the fit has nothing to do). Each case is the whole
command in a fresh process (imports, reading the recording, the cluster, the fit, the twin and
the PNGs), timed from outside; the JSON says the fit's own seconds and model solves. Printed:
the wall time of each case, their ratio, the model solves, the fitted values, and the machine's
load average (the machine is shared: say under what load a figure was measured).

    source scripts/env.sh
    python bench/bench_identify.py [--smoke] [--starts 4]

``--smoke``: the same two cases at small size (the band 115 .. 130 rad/s, two starts, one Dask
worker), so the code paths stay exercised (tests/identification/test_bench_identify.py).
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
KEYS = "unbalance.delta,unbalance.phase,supports.zeta1"
START = ["--set", "unbalance.delta=2e-3", "--set", "unbalance.phase=1.0", "--set", "supports.zeta1=0.03"]
TARGET_WALL = 20.0     # s, the target for the full case on 2 cores


def run_identify(out: Path, extra: list[str]) -> tuple[float, dict]:
    """(wall seconds, JSON) of one ``ersfd-rig identify`` in a fresh process."""
    cmd = [sys.executable, "-m", "ersfd_rig.cli", "identify", str(RECORDING), "--fit", KEYS, *START,
           "--output", str(out), "--json", *extra]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if done.returncode:
        raise SystemExit(f"bench_identify: identify failed ({done.returncode}): {done.stderr.strip()}")
    return wall, json.loads(done.stdout)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="small size, for CI")
    parser.add_argument("--starts", type=int, default=None, help="multi-start points (default 4; smoke 2)")
    args = parser.parse_args(argv)
    starts = args.starts or (2 if args.smoke else 4)
    small = ["--speed-range", "115", "130"] if args.smoke else []
    workers = ["--workers", "1"] if args.smoke else []
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_identify_") as work:
        dask_wall, dask = run_identify(Path(work) / "dask", [*small, *workers, "--starts", str(starts)])
        serial_wall, one = run_identify(Path(work) / "serial", [*small, "--starts", "1"])
        serial_fit = one["fit"]["seconds"]
    load_after = os.getloadavg()
    f = dask["fit"]
    print(f"identify {RECORDING.name} --fit {KEYS}{' (smoke: ' + ' '.join(small + workers) + ')' if args.smoke else ''}")
    print(f"load average (1 min) before {load_before[0]:.2f}, after {load_after[0]:.2f} on {os.cpu_count()} cores")
    print(f"multi-start on Dask, {starts} starts: wall {dask_wall:.1f} s (fit {f['seconds']:.1f} s), "
          f"model solves {f['model_solves']}, residuals {f['residuals']}")
    print(f"one start in process:            wall {serial_wall:.1f} s (fit {serial_fit:.1f} s)")
    print(f"ratio wall multi-start / one start: {dask_wall / serial_wall:.2f} "
          f"({starts} starts for the price of {dask_wall / serial_wall:.2f})")
    for name, p in dask["parameters"].items():
        print(f"  {name} = {p['value']:.6g} {p['unit']} (95 %: {p['ci95'][0]:.6g} .. {p['ci95'][1]:.6g})")
    if not args.smoke:
        verdict = "meets" if dask_wall < TARGET_WALL else "misses"
        print(f"target < {TARGET_WALL:g} s wall: {verdict} ({dask_wall:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
