"""The node set on the real run-up, printed: the real-time factor it achieves with nothing lost.

Each step runs the main job exactly as ``ersfd-rig run-up`` does (simulator, ramp controller,
analysis node with its Rerun views, recorder; the default ramp 0.5 -> 1.5 w1 at 1 rad/s^2 through
the critical speed, 10 kHz probes, 6 channels, blocks of about 20 ms wall) at one requested real-time factor
(``max`` = as fast as the required consumers allow), and prints side by side:

- achieved factor over the run-up (simulated / wall time of the goal) and which consumer held
  the simulator back (``run-up``'s pace line);
- probe blocks published, received and lost at the analysis node (gaps in ProbeBlock.sequence)
  and in the recorded file (its ProbeBlocks' sequences, read back, gaps counted);
- probe-to-curve-update latency, p50 / p99: from the wall time the simulator published a
  block's RigState (right after the block; the DDS source timestamp) to the wall time the first
  AmplitudeFrequencyCurveUpdate whose stamp covers it reached the bench (the DDS reception
  timestamp, not the bench's callback, which runs late when the rig takes both cores), over the ramp
  (at ``max`` the slowest required consumer sets the pace, so blocks wait in the back-pressure
  window and the latency is about that window's wall time: no target there);
- the CPU everything else on the machine used meanwhile ("other", % of one core): on a shared
  machine a step with a busy "other" column measured the neighbours, not the rig;
- the integrator alone on the same ramp, as the reference: ``physics.integrator.Simulation`` (the
  simulator node's kernel, its rtol, its probe stations, 10 kHz) advanced in blocks as long as the
  simulator's longest (``max_block_factor`` x ``block_duration``), in this process, no ROS: CPU
  per simulated second and the factor one core gives it;
- each node process's CPU time over the ramp (from its first curve update to its last), per
  simulated second: stable under load, where the wall-clock figures are not. Their sum, and the
  largest, bound the factor a quiet 2-core machine allows (2 cores / sum, 1 core / largest).

The bench claims its ROS domain the way the tests do (tests/conftest.py: a lock file per domain
and a free discovery port), so it never talks to a test session's nodes.

    source scripts/env.sh && python bench/bench_nodes.py [--factors 20 max] [--no-views] [--smoke]

``--smoke`` checks that the bench runs: one step at ``max`` over a 120 s ramp through the critical
speed (SMOKE_RAMP); its figures are not the README's. The exit code is 1 if a run-up failed.
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SMOKE_RAMP = {"start": 100.0, "end": 160.0, "rate": 0.5}   # rad/s, rad/s, rad/s^2: 120 s through w1
"""The smoke's ramp: long enough in simulated time that its node CPU is resolved at any pace this
machine allows. The rig cannot outrun its integrator alone (about 250-400x here on one core), and
the CPU is sampled every 0.1 s wall: 120 s simulated last >= 0.3 s wall, at least two samples.
(A 2 s ramp at 89x took 22 ms, between two samples, and the smoke had no CPU line.)"""
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
sys.path.insert(0, str(REPO / "tests"))
import conftest  # noqa: E402,F401  (claims a ROS domain as the tests do, before rclpy loads)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] of process ``pid`` so far (Linux /proc; 0 where unavailable)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")   # utime, stime


def machine_cpu_seconds() -> float:
    """CPU time [s] all processes of the machine used so far (Linux /proc/stat, user to steal)."""
    fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
    busy = sum(int(v) for i, v in enumerate(fields[:8]) if i not in (3, 4))   # less idle, iowait
    return busy / os.sysconf("SC_CLK_TCK")


def latencies(window, arrivals):
    """ms from each (sim time, wall time) RigState of ``window`` to the first of ``arrivals``
    (stamp, wall time) whose stamp covers it (NaN where none does)."""
    import numpy as np

    got = np.array(arrivals) if arrivals else np.zeros((0, 2))
    out = []
    for s, w in window:
        later = got[got[:, 0] >= s - 1e-9]
        if later.size:
            out.append(1e3 * (later[0, 1] - w))
    return np.array(out) if out else np.array([np.nan])


def machine_other_cpu(t0, all0, own0):
    """% of one core the rest of the machine used since (t0, all0, own0)."""
    own = os.times()
    used = (own.user + own.system + own.children_user + own.children_system) - own0
    return max(0.0, 100.0 * ((machine_cpu_seconds() - all0) - used) / (time.monotonic() - t0))


class NodeCpu:
    """Samples the CPU time of this process's node children (by node module) every 0.1 s. The
    children are looked for once a second: a walk of /proc's task tree every sample was a load
    of its own on the machine being measured."""

    RESCAN = 1.0   # s (wall) between looks for the node processes

    def __init__(self):
        from process_tree import live_children

        self._children = live_children
        self.samples = []   # (wall time, {node: CPU s})
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        nodes, scanned = {}, -math.inf
        while not self._done.wait(0.1):
            now = time.monotonic()
            if now - scanned >= self.RESCAN:
                nodes = {cmd.split("ersfd_rig.nodes.")[1].split()[0]: pid
                         for pid, cmd in self._children(os.getpid()) if "ersfd_rig.nodes." in cmd}
                scanned = now
            cpu = {name: cpu_seconds(pid) for name, pid in nodes.items()}
            self.samples.append((now, {name: used for name, used in cpu.items() if used > 0}))   # 0: gone

    def stop(self):
        self._done.set()
        self._thread.join()

    def between(self, t0: float, t1: float) -> tuple[dict, float] | None:
        """CPU s each node used between the first and last samples inside wall times t0..t1, and
        those samples' wall span [s]; None when fewer than two samples fall inside (a short ramp
        at max pace can fit between two samples)."""
        inside = [(t, c) for t, c in self.samples if t0 <= t <= t1]
        if len(inside) < 2:
            return None
        (w0, first), (w1, last) = inside[0], inside[-1]
        return {name: last[name] - first.get(name, 0.0) for name in last}, w1 - w0


def integrator_alone(ramp: dict) -> tuple[float, float]:
    """CPU ms per simulated s of the integrator alone on the run-up's ramp (``ramp``: start, end
    speeds rad/s and rate rad/s^2, empty: the run-up's defaults) and the simulated seconds."""
    from ersfd_rig.commands.run_up import RunUpOptions, _first_critical, _rig_parameters, goal_for
    from ersfd_rig.nodes.simulator import BLOCK_DURATION, MAX_BLOCK_FACTOR, SAMPLE_RATE   # its defaults
    from ersfd_rig.physics.integrator import DEFAULT_RTOL, Simulation
    from ersfd_rig.physics.probes import ProbeModel

    options = RunUpOptions(**ramp)
    params = _rig_parameters(options)
    goal = goal_for(options, _first_critical(params))
    stations = ProbeModel(params, 0).stations
    block = MAX_BLOCK_FACTOR * BLOCK_DURATION   # the longest block, the one of max pace
    Simulation(params, start="orbit", omega0=goal.start_speed).advance(block, goal.start_speed, 0.0, SAMPLE_RATE,
                                                                       stations=stations)   # numba loaded
    sim = Simulation(params, start="orbit", omega0=goal.start_speed, rtol=DEFAULT_RTOL)
    samples = round((goal.end_speed - goal.start_speed) / goal.ramp_rate * SAMPLE_RATE)
    per_block = round(block * SAMPLE_RATE)
    t0 = time.process_time()
    for done in range(0, samples, per_block):
        n = min(per_block, samples - done)
        sim.advance(n / SAMPLE_RATE, goal.end_speed, goal.ramp_rate, SAMPLE_RATE, stations=stations)
    return 1e3 * (time.process_time() - t0) / sim.time, sim.time


def main() -> int:
    import numpy as np
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from ersfd_msgs.msg import AmplitudeFrequencyCurveUpdate, RigState
    from ersfd_rig.commands.common import CommandError
    from ersfd_rig.commands.run_up import RunUpOptions, execute, real_time_factor_arg
    from ersfd_rig.ros.draining_subscription import create_draining_subscription
    from ersfd_rig.ros.lean_node import LeanNode
    from ersfd_rig.ros.message_fields import seconds
    from ersfd_rig.ros.qos_profiles import STATE_QOS
    from ersfd_rig.nodes.analysis import UPDATE_QOS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", nargs="+", default=["20", "max"],
                    help="requested real-time factors, a number or max (default: 20 max)")
    ap.add_argument("--no-views", action="store_true", help="without the analysis node's Rerun views")
    ap.add_argument("--smoke", action="store_true", help="check that the bench runs: one 120 s run-up at max")
    opts = ap.parse_args()
    ramp_options = SMOKE_RAMP if opts.smoke else {}
    if opts.smoke:
        opts.factors = ["max"]
    factors = [(f, real_time_factor_arg(f)) for f in opts.factors]

    states, updates = [], []
    context = rclpy.Context()
    rclpy.init(context=context)
    node = LeanNode("bench_nodes", context=context)   # the observer costs the rig as little as it can
    # (sim time, DDS wall time s); updates also the bench's monotonic time, for the CPU window
    create_draining_subscription(
        node, RigState, "rig_state", with_info=True, qos=STATE_QOS,
        callback=lambda m, info: states.append((seconds(m.sim_time), 1e-9 * info["source_timestamp"])))
    create_draining_subscription(
        node, AmplitudeFrequencyCurveUpdate, "amplitude_frequency_curve_updates", with_info=True, qos=UPDATE_QOS,
        callback=lambda m, info: updates.append((seconds(m.header.stamp), 1e-9 * info["received_timestamp"],
                                                 time.monotonic())))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    done = threading.Event()

    def spin():
        while not done.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin)
    spinner.start()

    what = ("a short run-up ({start:g} -> {end:g} rad/s at {rate:g} rad/s^2".format(**ramp_options) if ramp_options else
            "the default run-up (0.5 -> 1.5 w1 at 1 rad/s^2")
    print(f"{what}, 10 kHz x 6 channels, blocks of ~20 ms wall), recorded, "
          f"views {'off' if opts.no_views else 'on'}; ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} (locked)")
    print(f"{'requested':>9} {'achieved':>8} {'held back by':>12} {'published':>9} {'received':>8} {'lost':>5} "
          f"{'recorded':>8} {'lost':>5} {'update p50 ms':>13} {'p99 ms':>7} {'other CPU %':>11}")
    rows, cpu_rows, failed = {}, {}, []
    out = Path(tempfile.mkdtemp(prefix="bench_nodes_"))
    try:   # whatever a run raises, the spin thread stops (it is not a daemon: the process would wait for it)
        for text, factor in factors:
            del states[:], updates[:]
            own = os.times()
            t0, all0 = time.monotonic(), machine_cpu_seconds()
            own0 = own.user + own.system + own.children_user + own.children_system
            sampler = NodeCpu()
            try:
                report = execute(RunUpOptions(real_time_factor=factor, output=str(out), record=True,
                                              views=not opts.no_views, report=False, **ramp_options))
            except CommandError as exc:   # e.g. a node that failed to start: this row fails, the bench goes on
                print(f"{text:>9} run-up failed: {exc} (logs under {out})", flush=True)
                failed.append(text)
                continue
            finally:
                sampler.stop()
            other = machine_other_cpu(t0, all0, own0)
            if not report.success or "recording" not in report.blocks:
                print(f"{text:>9} run-up failed: {report.message} (logs in {report.output_dir})", flush=True)
                failed.append(text)
                continue
            b, r, pace = report.blocks, report.blocks["recording"], report.pace
            first = min((u[0] for u in updates), default=float("inf"))   # the curve starts with the ramp
            on_ramp = [(s, w) for s, w in states if s >= first]
            lat = latencies(on_ramp, [u[:2] for u in updates])
            # node CPU over the ramp (first to last curve update) per simulated second, at the ramp's pace
            sampled = sampler.between(updates[0][2], updates[-1][2]) if updates else None
            if sampled is None:
                cpu_rows[text] = None
            else:
                used, span = sampled
                per_wall = max(updates[-1][0] - updates[0][0], 1e-9) / max(updates[-1][2] - updates[0][2], 1e-9)
                cpu_rows[text] = {name: 1e3 * v / (per_wall * span) for name, v in sorted(used.items())}
            rows[text] = (pace["achieved"], b["blocks_lost"], r["blocks_lost"], float(np.nanpercentile(lat, 99)))
            print(f"{text:>9} {pace['achieved']:8.1f} {pace['held_back_by'] or '-':>12} {b['blocks_published']:9d} "
                  f"{b['blocks_received']:8d} {b['blocks_lost']:5d} {r['probe_blocks']:8d} {r['blocks_lost']:5d} "
                  f"{np.nanpercentile(lat, 50):13.1f} {np.nanpercentile(lat, 99):7.1f} {other:11.0f}", flush=True)
    finally:
        done.set()
        spinner.join()
        executor.shutdown(timeout_sec=2.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    base = rows.get(opts.factors[0])
    for text, (achieved, lost, rec_lost, p99) in rows.items():
        if base and text != opts.factors[0]:
            print(f"{text} / {opts.factors[0]}: {achieved / base[0]:.2f}x the achieved factor")
    own = os.times()
    own0 = own.user + own.system + own.children_user + own.children_system
    t0, all0 = time.monotonic(), machine_cpu_seconds()
    alone, simulated = integrator_alone(ramp_options)
    other = machine_other_cpu(t0, all0, own0)
    for text, per_node in cpu_rows.items():
        if not per_node:
            print(f"{text:>9}: node CPU over the ramp not resolved (the ramp took less than two 0.1 s CPU samples)")
            continue
        total, largest = sum(per_node.values()), max(per_node.values())
        nodes = ", ".join(f"{name} {ms:.1f}" for name, ms in per_node.items())
        print(f"{text:>9}: node CPU ms per simulated s over the ramp: {nodes}; sum {total:.1f} "
              f"-> a quiet 2-core machine allows <= {min(2e3 / total, 1e3 / largest):.0f}x; "
              f"{total / alone:.1f}x the integrator alone")
    print(f"integrator alone, same ramp ({simulated:.1f} s simulated, no ROS): {alone:.2f} ms CPU per simulated s "
          f"-> {1e3 / alone:.0f}x on one core (other CPU {other:.0f} %)")
    print(f"targets: >= 50x (>= 100x at max) with zero lost blocks at the analysis node and in the recording; "
          f"update p99 < 50 ms at 20x. Runs in {out}")
    if opts.smoke and not failed:
        shutil.rmtree(out)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
