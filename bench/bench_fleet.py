"""A fleet of N rigs in two processes (one simulator host, one analysis host), printed per N.

Each step starts ``nodes.rig_host`` twice, as ``launcher.HostSpec`` does for a fleet: N Table 1
rigs (``rig00`` ..) held at ``--speed`` (a fleet in operation), 10 kHz probes, 6 channels, probe
blocks of ``--block`` simulated seconds (FLEET_BLOCK, longer than a single rig's 20 ms: every message costs
each subscriber a Python wake-up, so at fleet scale blocks must grow), the standard topics on, at
real-time factor ``--factor`` (default 1), each rig's analysis node its required consumer (the
back-pressure window per rig). First it times the start of a single rig's 1 s ramp
(``run-up --from 120 --to 121 --real-time-factor max --no-record --no-views --no-report``), with
the node processes forked from the command (its default) and side by side started as
interpreters of their own (``ERSFD_RIG_FORK=0``): wall s to the first probe block and to the goal
accepted (the stamps of the simulator's and the ramp controller's log lines, timed before this
bench has a DDS participant of its own), and to the command's exit, with the CPU s the command
and its node processes used and the machine's 1-minute load average before and after
(wall time on 2 shared cores follows the load; the CPU s much less). Then per N, once every
rig's analysis has taken a block, it measures ``--seconds`` of wall time and prints:

- start: wall s from launching the two processes to every rig's first block taken by its analysis;
- CPU per rig-second: CPU s of both processes over the window / (N x simulated s), and split
  between the simulator host and the analysis host;
- achieved real-time factor: of the slowest rig, its analysis node's blocks taken x block length
  over the wall time between the reports of the first and the last of them;
- lost blocks: over every rig, the blocks before its analysis node's ``next_sequence`` that it
  did not take (``ConsumerProgress.blocks_taken``); the contract is 0 whatever the load;
- RSS of each process (MB) at the end of the window;
- other: % of one core the rest of the machine used meanwhile (a busy neighbour shows here);

and at the end how the CPU per rig-second grows with N (ratio to N = 1) and the largest N that
kept real time (achieved >= 0.98 of the factor asked) with nothing lost.

    source scripts/env.sh && python bench/bench_fleet.py [--rigs 1 4 16 32 64] [--seconds 20] [--start-only K] [--smoke]

``--smoke``: N = 1 and 2, 1.5 s each (blocks of 0.1 s, so that 15 reports fall in the window); its figures are not the README's. Exit code 1 if a block was lost
or a step failed.
"""
from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO / "bench"))
import conftest  # noqa: E402,F401  (claims a ROS domain as the tests do, before rclpy loads)
from bench_nodes import cpu_seconds, machine_cpu_seconds  # noqa: E402

START_TIMEOUT = 300.0   # s (wall): a step whose rigs have not all started by then failed
FLEET_BLOCK = 0.5
"""s (simulated): probe block of a fleet's rigs. Each block costs both hosts Python per rig (the
messages of it and of the low-rate topics that ride on it); 0.5 s cut the CPU per rig-second to
less than half of 0.1 s blocks' in this bench, and a monitoring system trends at about 1 s anyway."""
RUN_UP_1S = ("run-up", "--from", "120", "--to", "121", "--real-time-factor", "max", "--no-record", "--no-views",
             "--no-report")
"""The 1 s ramp end to end whose start time the bench prints first."""
REAL_TIME = 0.98        # achieved / asked factor that counts as keeping the pace


def rss_mb(pid: int) -> float:
    """Resident set size [MB] of process ``pid`` (Linux /proc; 0 where unavailable)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


class Progress:
    """The latest ConsumerProgress of every rig's analysis node, subscribed in this process."""

    def __init__(self, node, rigs):
        from ersfd_msgs.msg import ConsumerProgress
        from ersfd_rig.ros.qos_profiles import PROGRESS_SUBSCRIPTION_QOS

        self.latest = {rig: (0, 0, 0.0) for rig in rigs}   # rig -> (next_sequence, blocks_taken, wall s it came)
        for rig in rigs:
            node.create_subscription(ConsumerProgress, f"/{rig}/probe_progress",
                                     lambda m, rig=rig: self._on(rig, m), PROGRESS_SUBSCRIPTION_QOS)

    def _on(self, rig, msg):
        if msg.consumer == "analysis" and int(msg.next_sequence) != self.latest[rig][0]:
            self.latest[rig] = (int(msg.next_sequence), int(msg.blocks_taken), time.monotonic())

    def snapshot(self) -> dict:
        return dict(self.latest)


def run_step(n: int, opts, executor, node, log_root: Path) -> dict:
    """One fleet of ``n`` rigs: start, measure the window, stop; the figures."""
    from ersfd_rig.ros.launcher import HostSpec, NodeSet

    rigs = [f"rig{i:02d}" for i in range(n)]
    sim = {"initial_speed": opts.speed, "real_time_factor": opts.factor, "required_consumers": ["analysis"],
           "block_duration": opts.block}
    specs = [HostSpec("simulators", "simulator", {r: {} for r in rigs}, sim),
             HostSpec("analyses", "analysis", {r: {} for r in rigs}, {"theory_points": 0})]
    progress = Progress(node, rigs)
    t_launch = time.monotonic()
    with NodeSet(specs, log_root / f"n{n}") as nodes:
        pids = {s.name: nodes.process(s.name).popen.pid for s in specs}
        while min(seq for seq, _, _ in progress.snapshot().values()) < 1:
            nodes.check()
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() - t_launch > START_TIMEOUT:
                raise RuntimeError(f"N = {n}: not every rig started within {START_TIMEOUT:g} s")
        started = time.monotonic() - t_launch
        cpu0 = {k: cpu_seconds(p) for k, p in pids.items()}
        p0, t0, all0 = progress.snapshot(), time.monotonic(), machine_cpu_seconds()
        own0 = _own_cpu()
        while time.monotonic() - t0 < opts.seconds:
            executor.spin_once(timeout_sec=0.05)
        nodes.check()
        p1, t1 = progress.snapshot(), time.monotonic()
        cpu1 = {k: cpu_seconds(p) for k, p in pids.items()}
        rss = {k: rss_mb(p) for k, p in pids.items()}
        other = max(0.0, 100.0 * ((machine_cpu_seconds() - all0) - (_own_cpu() - own0)
                                  - sum(cpu1[k] - cpu0[k] for k in pids)) / (t1 - t0))
    simulated = sum(p1[r][0] - p0[r][0] for r in rigs) * opts.block / n   # s per rig
    # the pace of the slowest rig, between the arrivals of its first and last reports in the window
    rtf = min((p1[r][0] - p0[r][0]) * opts.block / (p1[r][2] - p0[r][2]) if p1[r][2] > p0[r][2] else 0.0
              for r in rigs)
    lost = sum(seq - taken for seq, taken, _ in p1.values())
    cpu = {k: cpu1[k] - cpu0[k] for k in pids}
    per_rig_s = sum(cpu.values()) / (n * simulated) if simulated > 0 else float("nan")
    return dict(n=n, start=started, cpu_per_rig_s=per_rig_s, sim_cpu=cpu["simulators"] / (n * simulated),
                analysis_cpu=cpu["analyses"] / (n * simulated), rtf=rtf, lost=lost,
                rss_sim=rss["simulators"], rss_analysis=rss["analyses"], other=other)


LOG_STAMP = re.compile(r"^\[\w+\] \[(\d+\.\d+)\] \[[^\]]+\]: (.*)$")
FIRST_BLOCK_LINE = "required consumers ready; the simulation starts"   # the simulator's, before its first block
ACCEPTED_LINE = "run_up goal accepted"                                # the ramp controller's


def run_up_start(cwd: Path, fork: bool = True) -> dict:
    """The 1 s ramp end to end as a user runs it (RUN_UP_1S): wall s from launching the command to
    its first probe block and to its goal accepted, and to its exit; the node processes forked
    from the command (its default), or with ``fork=False`` started as interpreters of their own
    (``ERSFD_RIG_FORK=0``). The first two are the wall-clock stamps of the simulator's and the ramp
    controller's log lines (:data:`FIRST_BLOCK_LINE`, :data:`ACCEPTED_LINE`): a subscriber of this
    bench would add a reader to every block and match the command's nodes only after they came up."""
    import subprocess

    from ersfd_rig.ros.launcher import FORK_ENV, child_environment

    out = Path(tempfile.mkdtemp(prefix="run_up_", dir=cwd))
    load = os.getloadavg()[0]
    cpu = _children_cpu()
    env = {**child_environment(), FORK_ENV: "1" if fork else "0"}
    launched, t0 = time.time(), time.monotonic()
    done = subprocess.run([sys.executable, "-m", "ersfd_rig.cli", *RUN_UP_1S, "--output", str(out)], cwd=cwd,
                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=300)
    total = time.monotonic() - t0
    if done.returncode != 0:
        raise RuntimeError(f"run-up failed ({done.returncode}): {done.stderr[-500:]}")
    [logs] = out.glob("run_up_*/logs")
    return dict(probe=_logged(logs / "simulator.log", FIRST_BLOCK_LINE) - launched,
                accepted=_logged(logs / "ramp_controller.log", ACCEPTED_LINE) - launched, total=total,
                cpu=_children_cpu() - cpu, load=(load, os.getloadavg()[0]))


def _logged(log: Path, text: str) -> float:
    """The wall-clock stamp [s since the epoch] of the first line of ``log`` that starts with ``text``."""
    for line in log.read_text(errors="replace").splitlines():
        m = LOG_STAMP.match(line)
        if m and m.group(2).startswith(text):
            return float(m.group(1))
    raise RuntimeError(f"{log}: no line {text!r}")


def _children_cpu() -> float:
    """CPU s (user + system) of this process's waited-for children and theirs (the nodes a command
    started and reaped count in the command's)."""
    t = os.times()
    return t.children_user + t.children_system


def _own_cpu() -> float:
    t = os.times()
    return t.user + t.system


def main() -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from ersfd_rig.ros.lean_node import LeanNode

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rigs", nargs="+", type=int, default=[1, 4, 16, 32, 64], help="fleet sizes N")
    ap.add_argument("--seconds", type=float, default=20.0, help="wall s measured per N (after the start)")
    ap.add_argument("--factor", type=float, default=1.0, help="real-time factor asked (> 0)")
    ap.add_argument("--block", type=float, default=FLEET_BLOCK, help="probe block, simulated s (whole 0.1 ms samples)")
    ap.add_argument("--speed", type=float, default=120.0, help="held spin speed, rad/s")
    ap.add_argument("--smoke", action="store_true", help="check that the bench runs: N = 1, 2, 1.5 s each")
    ap.add_argument("--start-only", type=int, default=0, metavar="K",
                    help="only time the 1 s ramp's start, K times (no fleet steps)")
    opts = ap.parse_args()
    if opts.smoke:
        opts.rigs, opts.seconds, opts.block = [1, 2], 1.5, 0.1
    if opts.start_only:
        opts.rigs = []
    if opts.factor <= 0 or opts.seconds <= 0 or any(n < 1 for n in opts.rigs):
        ap.error(f"--factor {opts.factor:g} and --seconds {opts.seconds:g} must be > 0, --rigs >= 1")
    print(f"fleet bench: {os.cpu_count()} cores, 10 kHz probes x 6 channels, blocks {opts.block:g} s, "
          f"{opts.speed:g} rad/s held, real-time factor {opts.factor:g} asked, {opts.seconds:g} s wall per N")
    failed = False
    with tempfile.TemporaryDirectory(prefix="bench_fleet_start_") as tmp:   # before this bench's own DDS participant
        print(f"start of `{' '.join(RUN_UP_1S)}`, the node processes forked from the command (its "
              f"default) and, side by side, each an interpreter of its own (ERSFD_RIG_FORK=0):")
        totals = {True: [], False: []}
        for _ in range(max(1, opts.start_only)):
            for fork in (True, False):
                how = "forked" if fork else "exec'd"
                try:
                    r = run_up_start(Path(tmp), fork)
                    totals[fork].append(r["total"])
                    print(f"  {how}: first probe block {r['probe']:.2f} s, goal accepted {r['accepted']:.2f} s, "
                          f"total {r['total']:.2f} s (wall); CPU {r['cpu']:.1f} s; load "
                          f"{r['load'][0]:.1f} -> {r['load'][1]:.1f}", flush=True)
                except Exception as exc:
                    print(f"  {how}: failed: {exc}")
                    failed = True
        if totals[True] and totals[False]:
            print(f"  total wall, exec'd / forked: {min(totals[False]) / min(totals[True]):.2f} "
                  f"(best of {len(totals[True])} each)")
    if opts.start_only:
        return 1 if failed else 0
    rclpy.init()
    node = LeanNode("bench_fleet")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    rows = []
    try:
        with tempfile.TemporaryDirectory(prefix="bench_fleet_") as tmp:
            print(f"{'N':>4} {'start s':>8} {'CPU ms/rig-s':>13} {'(sim':>6} {'analysis)':>10} {'RTF':>6} {'lost':>5} "
                  f"{'RSS sim MB':>11} {'RSS ana MB':>11} {'other %':>8}")
            for n in opts.rigs:
                try:
                    r = run_step(n, opts, executor, node, Path(tmp))
                except Exception as exc:   # a step that fails is reported, the others still run
                    print(f"{n:>4} failed: {exc}")
                    failed = True
                    continue
                rows.append(r)
                failed |= r["lost"] > 0
                print(f"{n:>4} {r['start']:8.1f} {1e3 * r['cpu_per_rig_s']:13.1f} {1e3 * r['sim_cpu']:6.1f} "
                      f"{1e3 * r['analysis_cpu']:10.1f} {r['rtf']:6.2f} {r['lost']:5d} {r['rss_sim']:11.0f} "
                      f"{r['rss_analysis']:11.0f} {r['other']:8.0f}", flush=True)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if rows:
        base = rows[0]["cpu_per_rig_s"]
        growth = ", ".join(f"N={r['n']}: {r['cpu_per_rig_s'] / base:.2f}" for r in rows)
        print(f"CPU per rig-second relative to N={rows[0]['n']}: {growth}")
        kept = [r["n"] for r in rows if r["rtf"] >= REAL_TIME * opts.factor and r["lost"] == 0]
        print(f"largest N at the pace asked with nothing lost: {max(kept) if kept else 'none'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
