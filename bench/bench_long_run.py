"""Long operation: a rig held at speed for an hour of simulated time, at max pace; the analysis
session's memory (the process RSS) sampled every simulated minute.

The rig (Table 1, 10 kHz, 6 probe channels, 20 ms blocks, bearing forces at 50 Hz) is the
simulator's ``Simulation`` and ``ProbeModel`` as the simulator node drives them; every block and
force sample goes to a ``RunUpSession`` as the analysis node feeds it (the node without views
uses ``curve_only=True``; the full session, which the views use, keeps more: both are run).
ROS-free: the nodes' messages add no state that grows. Printed: RSS after each simulated
minute, and the growth after the first minute (the target: < 10 %).

    source scripts/env.sh
    python bench/bench_long_run.py [--minutes 60] [--speed 170] [--nodes] [--smoke]

``--nodes``: instead, the same hour through the node processes, as a user runs it: ``ersfd-rig run-up
--from SPEED-1 --to SPEED --dwell 3720 --real-time-factor max --max-bag-size 256 MiB --no-report``
(views and recording on, the nodes forked from the command; the two minutes beyond the hour are
:data:`CONSUMER_LAG`). Each node process's RSS (by its
process name) is sampled at each simulated minute that node has reached: the rig's /clock for the
simulator and the ramp controller; for the analysis node and the recorder, once they have taken the
probe block that ends at the minute (their ``probe_progress`` against the blocks' stamps, which this
process hears too): at max pace they take a block some simulated seconds behind the clock, up to a
minute while they start. Printed with the growth after the first minute, the pace, the blocks lost
at the analysis node and in the recording, and the recording's files (one rosbag2 bag, read as one:
the run-up's own count of its blocks).

``--smoke``: 2 simulated minutes with the history bounds cut to 2^12 samples, so the bounding
runs, then the nodes' hold over 2 simulated minutes split at 20 MiB; its figures are not the
README's.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
sys.path.insert(0, str(REPO / "tests"))

FS, BLOCK, FORCE_EVERY = 10_000.0, 200, 200   # Hz, samples per block, samples per force sample (50 Hz)


NODE_BAG_SIZE, SMOKE_BAG_SIZE = 256 * 2 ** 20, 20 * 2 ** 20   # B per recording file (--max-bag-size)
NODE_NAMES = ("simulator", "ramp_controller", "analysis", "recorder")
CONSUMERS = ("analysis", "recorder")   # the required consumers of the probe blocks (probe_progress)
CONSUMER_LAG = 120.0
"""s simulated that the hold runs on past the minutes sampled: a consumer takes its blocks up to the
back-pressure window (50 blocks of up to 2 s) behind the clock, and must take the last minute's
before the goal ends and the command stops the nodes."""


def rss_mb(pid: int | str = "self") -> float | None:
    """Resident set size of process ``pid`` now [MB] (/proc/PID/status VmRSS); None once it is gone."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 if pid == "self" else None


def forces_of(chunk, count_before: int):
    from ersfd_rig.analysis.samples import ForceSample

    out = []
    for k in range(FORCE_EVERY - 1, chunk.t.size, FORCE_EVERY):
        out.append(ForceSample(
            t=float(chunk.t[k]), support_force_x=tuple(map(float, chunk.support_force[k, :, 0])),
            support_force_y=tuple(map(float, chunk.support_force[k, :, 1])),
            damper_force_radial=float(chunk.film_fr[k]), damper_force_tangential=float(chunk.film_ft[k]),
            eccentricity=float(chunk.film_e[k]), eccentricity_ratio=float(chunk.film_eps[k]),
            whirl_rate=float(chunk.film_whirl[k]), contact_state=int(chunk.film_state[k]), rub=bool(chunk.contact[k]),
            rub_force=float(chunk.film_rub_force[k]), contact_event_count=count_before + int(chunk.contact_events)))
    return out


def run(minutes: float, speed: float, curve_only: bool, bounds: dict) -> list[tuple[float, float]]:
    """(simulated minute, RSS MB) after each simulated minute of the hold."""
    import numpy as np

    from ersfd_rig.analysis.samples import ProbeBlockData
    from ersfd_rig.analysis.session import RunUpSession
    from ersfd_rig.physics.integrator import Simulation
    from ersfd_rig.physics.parameters import load_parameters
    from ersfd_rig.physics.probes import ProbeModel

    params = load_parameters(None)
    probes = ProbeModel(params, seed=0)
    sim = Simulation(params, start="orbit", omega0=speed)
    session = RunUpSession(probes.channel_names, tuple(params.operation.speed_range), curve_only=curve_only, **bounds)
    per_minute = int(round(60.0 * FS / BLOCK))
    samples, events = [], 0
    for sequence in range(int(round(minutes * per_minute))):
        chunk = sim.advance(BLOCK / FS, speed, 0.0, FS, stations=probes.stations)
        x = probes.readings(chunk.stations, chunk.phi)
        session.feed_block(ProbeBlockData(
            t0=float(chunk.t[0]), sample_rate=FS, sequence=sequence, channel_names=tuple(probes.channel_names),
            station_names=tuple(probes.station_names), axial_positions=np.asarray(probes.axial_positions),
            orientations=np.asarray(probes.orientations), displacements=x, shaft_angles=chunk.phi,
            shaft_speeds=chunk.omega, keyphasor_angle=0.0))
        session.feed_force_block(forces_of(chunk, events))
        events += int(chunk.contact_events)
        if (sequence + 1) % per_minute == 0:
            samples.append(((sequence + 1) / per_minute, rss_mb()))
    return samples


class RigProgress:
    """What this process hears of the rig, on a spin thread of its own: its latest /clock [s], the
    end time [s] of each probe block by sequence, and each required consumer's next sequence
    (``probe_progress``: the analysis node and the recorder)."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock

        from ersfd_msgs.msg import ConsumerProgress, ProbeBlock
        from ersfd_rig.ros.lean_node import LeanNode
        from ersfd_rig.ros.qos_profiles import PROGRESS_QOS

        self.now: float | None = None
        self._block_ends: list[tuple[int, float]] = []   # (sequence, simulated s at its last sample), as heard
        self.next_sequence: dict[str, int] = {}
        self._lock = threading.Lock()
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self._node = LeanNode("bench_long_run", context=self._context)
        self._node.create_subscription(Clock, "/clock", self._heard, qos_profile_sensor_data)
        # best effort: a reliable reader would make the simulator keep every block until this
        # process acknowledges it (a missed block only makes a minute wait for the next one)
        self._node.create_subscription(ProbeBlock, "probes", self._block, qos_profile_sensor_data)
        self._node.create_subscription(ConsumerProgress, "probe_progress", self._progress, PROGRESS_QOS)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _heard(self, msg) -> None:
        self.now = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def _block(self, msg) -> None:
        t0 = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        with self._lock:
            self._block_ends.append((msg.sequence, t0 + (msg.samples_per_channel - 1) / msg.sample_rate))

    def _progress(self, msg) -> None:
        with self._lock:
            self.next_sequence[msg.consumer] = max(self.next_sequence.get(msg.consumer, 0), msg.next_sequence)

    def reached(self, node: str, t: float) -> bool:
        """Whether ``node`` has got to simulated time ``t`` [s]: the simulator and the ramp controller
        by the rig's /clock; a consumer once it has taken the first block that ends at ``t`` or later
        (at max pace it takes them some simulated seconds, even a minute, behind the clock)."""
        if node not in CONSUMERS:
            return self.now is not None and self.now >= t
        with self._lock:
            block = next((seq for seq, end in self._block_ends if end >= t), None)
            return block is not None and self.next_sequence.get(node, 0) > block

    def _spin(self) -> None:
        while not self._done.is_set():
            self._executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        self._done.set()
        self._thread.join()
        self._executor.shutdown(timeout_sec=2.0)
        self._node.destroy_node()
        rclpy.try_shutdown(context=self._context)


def node_rss(command_pid: int) -> dict[str, float]:
    """RSS [MB] of each node process of the run-up command (its children, by process name)."""
    from process_tree import live_children, process_name

    out = {}
    for pid, _ in live_children(command_pid):
        name, rss = process_name(pid), rss_mb(pid)
        if name in NODE_NAMES and rss is not None:
            out[name] = rss
    return out


def nodes_run(minutes: float, speed: float, bag_size: int, views: bool = True) -> int:
    """The hold through the node processes (see the module docstring); prints its rows; exit code."""
    import conftest  # noqa: F401  (claims a ROS domain as the tests do, before the nodes start)

    out = Path(tempfile.mkdtemp(prefix="bench_long_run_"))
    cmd = [sys.executable, "-m", "ersfd_rig.cli", "run-up", "--from", f"{speed - 1.0:g}", "--to", f"{speed:g}",
           "--dwell", f"{60.0 * minutes + CONSUMER_LAG:g}", "--real-time-factor", "max", "--max-bag-size", str(bag_size),
           "--no-report", "--output", str(out), "--json"] + ([] if views else ["--no-views"])
    print(f"the nodes: {' '.join(['ersfd-rig'] + cmd[3:])} (ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, locked)",
          flush=True)
    rig = RigProgress()
    started = time.monotonic()
    command = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    samples = {name: [] for name in NODE_NAMES}   # node -> (simulated minute, RSS MB), minutes 1 .. the hold's
    while command.poll() is None:
        time.sleep(0.05)
        rss = node_rss(command.pid)
        for name, taken in samples.items():
            # the rig's own time: its ramp and hold come after whatever it ran before the goal, so the
            # hold's last minute is always reached before the goal ends (a first /clock heard late is not)
            minute = (taken[-1][0] if taken else 0) + 1
            if minute <= minutes and name in rss and rig.reached(name, 60.0 * minute):
                taken.append((minute, rss[name]))
    output, _ = command.communicate()   # its JSON, read to the end (a full pipe would stall it)
    wall = time.monotonic() - started
    rig.close()
    report = json.loads(output or "{}")
    short = [name for name, taken in samples.items() if len(taken) < 2]
    if command.returncode != 0 or short:
        print(f"  run-up failed (exit {command.returncode}; under 2 minutes sampled of {', '.join(short) or '-'}); "
              f"output in {out}")
        return 1
    for name, taken in samples.items():
        (m0, first), (m1, last) = taken[0], taken[-1]
        trace = " ".join(f"{m}:{r:.0f}" for m, r in taken[::max(1, len(taken) // 10)])
        print(f"  {name:>15}: RSS {first:.1f} MB after {m0} min, {last:.1f} MB after {m1} min: growth "
              f"{100.0 * (last - first) / first:+.1f} % (minute:MB {trace})")
    common = [m for m, _ in samples["simulator"] if all(any(m == k for k, _ in t) for t in samples.values())]
    totals = [(m, sum(r for t in samples.values() for k, r in t if k == m)) for m in common]
    (m0, total0), (m1, total1) = totals[0], totals[-1]
    print(f"  {'all nodes':>15}: {total0:.0f} -> {total1:.0f} MB from minute {m0} to {m1} "
          f"({100.0 * (total1 - total0) / total0:+.1f} %); minute: " + " ".join(f"{m}:{r:.0f}" for m, r in totals))
    blocks, recorded = report["blocks"], report["blocks"]["recording"]
    [bag] = report["recording_paths"]
    files = sorted(Path(bag).glob("*.mcap"))
    sizes = [f.stat().st_size for f in files]
    print(f"  pace {report['pace']['achieved']:.1f}x (held back by {report['pace']['held_back_by'] or '-'}), "
          f"{wall:.0f} s wall in all; blocks lost: analysis {blocks['blocks_lost']} of {blocks['blocks_published']}, "
          f"recording {recorded['blocks_lost']} of {recorded['probe_blocks']} "
          f"(sequences {recorded['first_sequence']}..{recorded['last_sequence']}); recording: {len(files)} files, "
          f"{sum(sizes) / 2 ** 20:.0f} MiB, largest {max(sizes) / 2 ** 20:.1f} MiB")
    whole = recorded["first_sequence"] == 0 and recorded["probe_blocks"] == recorded["last_sequence"] + 1
    if blocks["blocks_lost"] or recorded["blocks_lost"] or not whole:
        print(f"  blocks lost: the run is kept in {out}")
        return 1
    shutil.rmtree(out)   # an hour's recording is about 2 GB
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes held (default 60)")
    parser.add_argument("--speed", type=float, default=170.0, help="rad/s held (default 170)")
    parser.add_argument("--curve-only", action="store_true", help="only the node's lean session (default: both)")
    parser.add_argument("--nodes", action="store_true", help="the hold through the node processes (run-up) "
                                                                 "instead of the ROS-free sessions")
    parser.add_argument("--no-views", action="store_true", help="the nodes' hold without the analysis node's views")
    parser.add_argument("--smoke", action="store_true", help="2 simulated minutes, small history bounds, the nodes too")
    args = parser.parse_args()
    minutes = 2.0 if args.smoke else args.minutes
    bounds = {"history_samples": 2 ** 12, "force_samples": 2 ** 10} if args.smoke else {}
    print(f"hold at {args.speed:g} rad/s for {minutes:g} simulated min, max pace, Table 1 rig, 10 kHz, "
          f"6 channels; RSS per simulated minute (load: whatever else runs on this machine)")
    for curve_only in [] if args.nodes else [True] if args.curve_only else [True, False]:
        start = time.process_time()
        samples = run(minutes, args.speed, curve_only, bounds)
        cpu = time.process_time() - start
        first, last = samples[0][1], samples[-1][1]
        label = "curve_only session (analysis node, no views)" if curve_only else "full session (views)"
        print(f"  {label}: RSS {first:.1f} MB after 1 min, {last:.1f} MB after {samples[-1][0]:g} min: "
              f"growth {100.0 * (last - first) / first:+.1f} % ; CPU {cpu:.1f} s = "
              f"{60.0 * minutes / cpu:.0f}x real time")
        print("    minute: " + " ".join(f"{m:g}:{r:.0f}" for m, r in samples))
    if args.nodes or args.smoke:
        return nodes_run(minutes, args.speed, SMOKE_BAG_SIZE if args.smoke else NODE_BAG_SIZE, not args.no_views)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
