"""``ersfd-rig fleet`` as a user runs it, in both process layouts side by side, per fleet size N.

For each N it runs ``ersfd-rig fleet --rigs N --duration D --json --layout L`` for L = hosts
(one simulator host stepping all rigs, one analysis host: ``ros/fleet_launch.py``) and L =
per-rig (a simulator and an analysis process per rig), each with the node processes forked from
the command (its default) and started as interpreters of their own (``ERSFD_RIG_FORK=0``), one
right after the other so that all see the same load, and prints per run:

- up s: wall s from the command's launch of its processes to the last rig up (its simulator's
  rig_state heard, its services ready: the ``start_time`` the command reports per rig), max over
  the rigs;
- block s: wall s from the launch to the last rig's first probe block taken by its analysis
  node (the command's ``first_block_time``, max over the rigs): when every rig's data flows;
  the start figure a monitoring team sees (a fleet has no RunUp goal, so no "goal accepted");
- RTF: the achieved real-time factor of the slowest rig (the command's ``real_time_factor``,
  simulated s over wall s from its first step to its end), asked ``--factor``;
- lost: blocks lost over every rig (each analysis node's count; the contract is 0);
- CPU s: user + system CPU of the command and every process it started (``RUSAGE_CHILDREN``, the
  processes it waited for), and that per rig and simulated second;
- wall s: the command from launch to exit;
- other %: of one core, what the rest of the machine used meanwhile (a busy neighbour shows here);

and at the end, per N, the ratios per-rig / hosts (both forked) and exec'd / forked (per layout) of
the start, the CPU and the wall time.

    source scripts/env.sh && python bench/bench_fleet_command.py [--rigs 4 16 32] [--duration 60]
        [--layouts hosts per-rig] [--processes forked exec] [--smoke]

``--smoke``: N = 2, 1 s simulated at real-time factor 4, hosts forked and exec'd and per-rig forked
(the same code paths; its figures are not the README's). Exit code 1 if a block was lost, a rig's
analysis took none, or a run failed.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO / "bench"))
import conftest  # noqa: E402,F401  (claims a ROS domain as the tests do)
from bench_nodes import machine_cpu_seconds  # noqa: E402

LAYOUTS = ("hosts", "per-rig")
PROCESSES = ("forked", "exec")
RUN_TIMEOUT = 1800.0   # s (wall): a run that has not ended by then hangs


def children_cpu() -> float:
    """CPU s (user + system) of this process's waited-for descendants so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_fleet(n: int, layout: str, processes: str, opts, output: Path) -> dict:
    """One ``ersfd-rig fleet`` run; its figures (module docstring)."""
    from ersfd_rig.ros.launcher import FORK_ENV, child_environment

    cmd = [sys.executable, "-m", "ersfd_rig.cli", "fleet", "--rigs", str(n), "--duration", str(opts.duration),
           "--real-time-factor", str(opts.factor), "--layout", layout, "--output", str(output), "--json"]
    cpu0, all0, t0 = children_cpu(), machine_cpu_seconds(), time.monotonic()
    env = {**child_environment(), FORK_ENV: "1" if processes == "forked" else "0"}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, env=env)
    wall, cpu = time.monotonic() - t0, children_cpu() - cpu0
    other = max(0.0, 100.0 * (machine_cpu_seconds() - all0 - cpu) / wall)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}")
    rigs = json.loads(done.stdout)["rigs"]
    simulated = sum(r["sim_time"] for r in rigs)
    blocks = [r["first_block_time"] for r in rigs]
    return dict(n=n, layout=layout, processes=processes, up=max(r["start_time"] for r in rigs),
                block=None if None in blocks else max(blocks), rtf=min(r["real_time_factor"] for r in rigs),
                lost=sum(r["blocks_lost"] for r in rigs), cpu=cpu, cpu_per_rig_s=cpu / simulated, wall=wall,
                other=other)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rigs", nargs="+", type=int, default=[4, 16, 32], help="fleet sizes N")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated s per rig (> 0)")
    ap.add_argument("--factor", type=float, default=1.0, help="real-time factor asked (> 0)")
    ap.add_argument("--layouts", nargs="+", choices=LAYOUTS, default=list(LAYOUTS),
                    help="layouts to run per N (default both; the ratios need both)")
    ap.add_argument("--processes", nargs="+", choices=PROCESSES, default=list(PROCESSES),
                    help="node processes forked from the command and/or exec'd (default both)")
    ap.add_argument("--smoke", action="store_true", help="check that the bench runs: N = 2, 1 s at 4x")
    opts = ap.parse_args()
    runs = [(layout, processes) for layout in opts.layouts for processes in opts.processes]
    if opts.smoke:
        opts.rigs, opts.duration, opts.factor = [2], 1.0, 4.0
        runs = [("hosts", "forked"), ("hosts", "exec"), ("per-rig", "forked")]
    if opts.factor <= 0 or opts.duration <= 0 or any(n < 1 for n in opts.rigs):
        ap.error(f"--factor {opts.factor:g} and --duration {opts.duration:g} must be > 0, --rigs >= 1")
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"fleet command bench: {os.cpu_count()} cores, load average {load} at the start; --rigs N --duration "
          f"{opts.duration:g} --real-time-factor {opts.factor:g}; per N: {', '.join(' '.join(r) for r in runs)}")
    print(f"{'N':>4} {'layout':>8} {'procs':>7} {'up s':>7} {'block s':>8} {'RTF':>6} {'lost':>5} {'CPU s':>8} {'CPU ms/rig-s':>13} "
          f"{'wall s':>7} {'other %':>8}", flush=True)
    rows, failed = {}, False
    with tempfile.TemporaryDirectory(prefix="bench_fleet_command_") as tmp:
        for n in opts.rigs:
            for layout, processes in runs:
                try:
                    r = run_fleet(n, layout, processes, opts, Path(tmp) / f"{layout}_{processes}_{n}")
                except Exception as exc:   # a run that fails is reported, the others still run
                    print(f"{n:>4} {layout:>8} {processes:>7} failed: {exc}", flush=True)
                    failed = True
                    continue
                rows[(n, layout, processes)] = r
                failed |= r["lost"] > 0 or r["block"] is None
                block = "none" if r["block"] is None else f"{r['block']:.1f}"
                print(f"{n:>4} {layout:>8} {processes:>7} {r['up']:7.1f} {block:>8} {r['rtf']:6.2f} {r['lost']:5d} {r['cpu']:8.1f} "
                      f"{1e3 * r['cpu_per_rig_s']:13.1f} {r['wall']:7.1f} {r['other']:8.0f}", flush=True)
    def ratio(what: str, a: dict, b: dict) -> str:
        return f"{what}: up {a['up'] / b['up']:.2f}x, CPU {a['cpu'] / b['cpu']:.2f}x, wall {a['wall'] / b['wall']:.2f}x"
    for n in opts.rigs:
        if (n, "hosts", "forked") in rows and (n, "per-rig", "forked") in rows:
            print(f"N={n}: " + ratio("per-rig / hosts", rows[(n, "per-rig", "forked")], rows[(n, "hosts", "forked")]))
        for layout in LAYOUTS:
            if (n, layout, "forked") in rows and (n, layout, "exec") in rows:
                print(f"N={n}: " + ratio(f"{layout}, exec'd / forked", rows[(n, layout, "exec")],
                                         rows[(n, layout, "forked")]))
    print(f"load average {', '.join(f'{v:.1f}' for v in os.getloadavg())} at the end")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
