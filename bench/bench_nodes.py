"""The node set under load, printed: the largest real-time factor it sustains and the analysis latency.

The whole node set of ``ersfd-rig run-up`` (simulator, ramp controller, analysis, recorder) runs as
processes at 10 kHz probes (6 channels, 20 ms blocks) with the rotor held at w1, where the order
tracker closes a revolution every 51 ms. The real-time factor is raised step by step (live,
through the simulator's parameter service); each step runs ``--window`` wall seconds and counts:

- achieved factor: simulated / wall time between the bench's first and last RigState of the step;
- lost probe blocks: gaps in ProbeBlock.sequence seen by the analysis node (its diagnostics);
- analysis latency per probe block: from the wall time its RigState reaches the bench
  (published right after the block) to the wall time the first curve update
  (AmplitudeFrequencyCurveUpdate, the changed cells) whose stamp covers the block reaches the
  bench, p50 / p99; and the same to the first full curve (AmplitudeFrequencyCurve, published
  every ``curve_period``, so p50 is about half of it), p99. A block that completes no revolution
  is covered by the update of the block that does (at w1 a revolution is 2.6 blocks).

A step is sustained when no block is lost and the achieved factor is within 5 % of the request.
Per step it also prints each node process's CPU use (user + system time over wall time, % of one
core, from /proc), so the node that runs out of CPU first is named, and the CPU everything else
on the machine used meanwhile ("other"): on a shared machine a step with a busy "other" column
measured the neighbours, not the rig.

    source scripts/env.sh && python bench/bench_nodes.py [--views] [--window 4] [--warmup 3]
        [--factors 10 20 30 40 60 80] [--param NODE.NAME=VALUE]

``--views`` adds the analysis node's Rerun views (an .rrd file), which ``ersfd-rig run-up`` writes.
"""
from __future__ import annotations

import argparse
import os
import random
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 101)))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


TARGET_FACTOR = 20.0   # issue 4: >= 20x real time, zero lost blocks, p99 latency < 50 ms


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


def main() -> int:
    import numpy as np
    import rclpy
    import yaml
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor

    from ersfd_msgs.msg import AmplitudeFrequencyCurve, AmplitudeFrequencyCurveUpdate, RigState, SpeedSetpoint
    from ersfd_rig.launcher import NodeSet, rig_nodes
    from ersfd_rig.nodes._common import LATCHED_QOS, STATE_QOS, create_draining_subscription, seconds, time_msg
    from ersfd_rig.nodes.analysis import UPDATE_QOS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", type=float, default=4.0, help="wall seconds per step (default 4)")
    ap.add_argument("--factors", type=float, nargs="+", default=[10, 20, 30, 40, 60, 80])
    ap.add_argument("--views", action="store_true",
                    help="the analysis node also writes the Rerun views (.rrd), as in ersfd-rig run-up")
    ap.add_argument("--warmup", type=float, default=3.0, help="wall seconds before the first step (default 3)")
    ap.add_argument("--param", action="append", default=[], metavar="NODE.NAME=VALUE",
                    help="a node parameter (YAML value), e.g. simulator.force_rate=10; repeatable")
    opts = ap.parse_args()
    extra = {"simulator": {}, "ramp_controller": {}, "analysis": {}, "recorder": {}}
    for item in opts.param:
        key, sep, value = item.partition("=")
        node_name, dot, name = key.partition(".")
        if not (sep and dot and name) or node_name not in extra:
            ap.error(f"--param {item!r}: expected NODE.NAME=VALUE with NODE one of {', '.join(extra)}")
        extra[node_name][name] = yaml.safe_load(value)

    out = Path(tempfile.mkdtemp(prefix="bench_nodes_"))
    specs = rig_nodes(None, [], simulator={"real_time_factor": opts.factors[0], "initial_speed": 122.9,
                                           **extra["simulator"]},
                      ramp_controller=extra["ramp_controller"], analysis={"theory_points": 0, **({"rrd_path": str(out / "run_up.rrd")} if opts.views else {}),
                                **extra["analysis"]},
                      recorder={"output": str(out / "recording"), **extra["recorder"]})
    lock = threading.Lock()
    states, curves, updates, diag = [], [], [], {}

    rclpy.init()
    node = rclpy.create_node("bench_nodes")
    # the bench shares the 2 cores with the node set: its own subscriptions drain like the nodes'
    create_draining_subscription(node, RigState, "rig_state",
                                 lambda m: states.append((seconds(m.sim_time), time.monotonic())), STATE_QOS)
    node.create_subscription(AmplitudeFrequencyCurve, "amplitude_frequency_curve",
                             lambda m: curves.append((seconds(m.header.stamp), time.monotonic())), LATCHED_QOS)
    create_draining_subscription(node, AmplitudeFrequencyCurveUpdate, "amplitude_frequency_curve_updates",
                                 lambda m: updates.append((seconds(m.header.stamp), time.monotonic())),
                                 UPDATE_QOS)

    def on_diag(msg):
        for s in msg.status:
            if s.name == "analysis":
                with lock:
                    diag.update({kv.key: int(kv.value) for kv in s.values})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, STATE_QOS)
    setpoint = node.create_publisher(SpeedSetpoint, "speed_setpoint", LATCHED_QOS)
    params = node.create_client(SetParameters, "simulator/set_parameters")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)

    def call(client, request):
        future = client.call_async(request)
        deadline = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        return future.result()

    def begin_curve():
        """A new curve from now: a SPIN_UP then a RAMP set-point to the speed the rig holds, stamped
        with the newest sim time (the analysis starts a curve at the first RAMP after another phase;
        the pause lets the depth-1 latched topic deliver both)."""
        for phase in (SpeedSetpoint.PHASE_SPIN_UP, SpeedSetpoint.PHASE_RAMP):
            msg = SpeedSetpoint(speed=122.9, acceleration=50.0, phase=phase)
            msg.header.stamp = time_msg(round(states[-1][0] * 1e9))
            setpoint.publish(msg)
            time.sleep(0.2)

    print(f"node set: simulator + ramp_controller + analysis{' (with Rerun views)' if opts.views else ''} + "
          f"recorder, 10 kHz x 6 channels, 20 ms blocks, rotor at w1; {opts.window:g} s per step; "
          f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}")
    names = [spec.name for spec in specs]
    print(f"{'':37} {'update latency ms':>17} {'curve ms':>8}")
    print(f"{'requested':>9} {'achieved':>9} {'blocks':>7} {'lost':>5} {'p50':>8} {'p99':>8} {'p99':>8} "
          f"{'sustained':>9}  CPU % of a core: " + " ".join(f"{n[:10]:>10}" for n in names) + "      bench      other")
    best, steps = 0.0, {}
    with NodeSet(specs, out / "logs") as nodes:
        spinner.start()
        deadline = time.monotonic() + 90.0
        while not (states and params.service_is_ready()):
            nodes.check()
            if time.monotonic() > deadline:
                raise SystemExit("the node set did not come up in 90 s")
            time.sleep(0.05)
        setpoint.publish(SpeedSetpoint(speed=122.9, acceleration=50.0))
        # warm-up, not measured: the first curve runs the lazy paths (numba dispatch, curve
        # features) and the analysis node's one-off garbage-collector freeze after them
        time.sleep(1.0)
        begin_curve()
        time.sleep(opts.warmup)
        for factor in opts.factors:
            value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(factor))
            result = call(params, SetParameters.Request(parameters=[Parameter(name="real_time_factor", value=value)]))
            if not result.results[0].successful:
                print(f"{factor:9g} rejected: {result.results[0].reason}")
                continue
            time.sleep(0.5)
            begin_curve()
            pids = [nodes.process(n).popen.pid for n in names] + [os.getpid()]
            cpu0, all0, t0 = [cpu_seconds(pid) for pid in pids], machine_cpu_seconds(), time.monotonic()
            time.sleep(opts.window)
            cpu1, all1, t1 = [cpu_seconds(pid) for pid in pids], machine_cpu_seconds(), time.monotonic()
            cpu = [100.0 * (b - a) / (t1 - t0) for a, b in zip(cpu0, cpu1)]
            cpu.append(max(0.0, 100.0 * (all1 - all0) / (t1 - t0) - sum(cpu)))   # everything else
            time.sleep(0.3)   # let the last curve of the window arrive
            with lock:
                d = dict(diag)
            window = [(s, w) for s, w in states if t0 <= w <= t1]
            achieved = (window[-1][0] - window[0][0]) / (window[-1][1] - window[0][1]) if len(window) > 1 else 0.0
            lat = latencies(window, [u for u in updates if u[1] >= t0])
            curve_lat = latencies(window, [c for c in curves if c[1] >= t0])
            lost = d.get("blocks_lost", -1)
            ok = lost == 0 and achieved >= 0.95 * factor
            best = max(best, factor) if ok else best
            steps[factor] = (ok, float(np.percentile(lat, 99)))
            print(f"{factor:9g} {achieved:9.1f} {d.get('blocks_received', 0):7d} {lost:5d} "
                  f"{np.percentile(lat, 50):8.1f} {np.percentile(lat, 99):8.1f} {np.percentile(curve_lat, 99):8.1f} "
                  f"{'yes' if ok else 'no':>9}  "
                  f"                 " + " ".join(f"{c:10.0f}" for c in cpu), flush=True)
            nodes.check()
        executor.shutdown(timeout_sec=2.0)
    node.destroy_node()
    rclpy.try_shutdown()
    print(f"largest sustained real-time factor: {best:g} (target >= 20); logs and recording in {out}")
    if TARGET_FACTOR in steps:
        ok, p99 = steps[TARGET_FACTOR]
        print(f"at {TARGET_FACTOR:g}x: {'sustained' if ok else 'NOT sustained'}, update latency p99 {p99:.1f} ms "
              f"(target < 50): {'met' if ok and p99 < 50.0 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
