"""Per-probe-block CPU of the analysis node's ROS-free work, before and after its speed-up.

The analysis node (no Rerun views, its default) does ``RunUpSession.feed_block(
ProbeBlockData.from_message(msg))`` for every ersfd_msgs/ProbeBlock. The blocks here are those of
``ersfd-rig run-up``'s default run: the Table 1 rig from 0.5 w1 to 1.5 w1 at 1 rad/s^2, 10 kHz,
6 channels, 200 samples (20 ms) per block, made by the simulator's ``Simulation`` and
``ProbeModel`` and filled in as ``Simulator._publish_block`` does, then serialized and deserialized
by rclpy, so each is what the node's callback gets (array.array fields). Printed, side by side:

1. ``OrderTracker.update`` per block, fed as ``RunUpAnalyzer`` feeds it: the numpy reference
   (``_NumpyOrderTracker``) and the numba kernels, in this process, best of ``--repeat``.
2. The whole ``feed_block(from_message(msg))`` over the run, with the files of the speed-up
   (``analysis/order_tracking.py``, ``views/session.py``, ``views/samples.py``,
   ``views/shared_analyzers.py``) as they were at ``--before`` and as in the working tree, and the
   working tree's session with ``curve_only=True`` (all a node without views needs); each run in
   its own process, the cases taking turns ``--repeat`` times (everything else is the working
   tree's in all).

Each as CPU us per block (the process's CPU time: being descheduled on the shared machine does not
count, and the fastest run counts), the ratio, and the share of the 1 ms a block lasts at 20x real
time (50 blocks per simulated second).

3. The tracker's first call in a fresh process (numba loads or compiles its kernels): with a cold
   cache (an empty ``NUMBA_CACHE_DIR``) and then warm (the same directory again).
4. The bearing-force samples' way to the live node's Rerun views, which run on their own thread
   (``views.background.BackgroundViews`` around ``RunUpViews``, writing an .rrd): the session given
   one sample at a time (``feed_forces``, a views call each) and a BearingForces block at a time
   (``feed_force_block``, one call per block, what the node does), at the simulator's defaults
   (50 Hz, a block per 0.1 s: 5 samples); the process's CPU (both threads and Rerun's) per
   simulated second, best of ``--repeat``, the two taking turns.

    source scripts/env.sh
    python bench/bench_analysis.py [--repeat 3] [--seconds 123] [--before REV] [--smoke]

``--smoke`` checks that the bench runs (2 s of the run, one repeat, the numba cache warm only);
its figures are not the README's.
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "ersfd_rig" / "ersfd_rig"
SPED_UP = ("analysis/order_tracking.py", "views/session.py", "views/samples.py", "views/shared_analyzers.py")
BEFORE = "cb6413a"          # the last commit before the speed-up
FS = 10_000.0               # Hz, the simulator's default probe rate
BLOCK = 200                 # samples per block (20 ms)
BLOCK_AT_20X = BLOCK / FS / 20.0       # s: a 20 ms block lasts 1 ms at 20x real time
RAMP_RATE = 1.0             # rad/s^2, ersfd-rig run-up's default
SMOKE_SECONDS = 2.0         # s of the run for --smoke: 100 blocks, enough for the sessions' warm-up
FORCE_RATE = 50.0           # Hz: the simulator's default force_rate
FORCE_BLOCK = 5             # samples per BearingForces block: its default force_period, 0.1 s


def run_up_messages(seconds: float | None) -> tuple[list[str], list[bytes]]:
    """The default run-up's ProbeBlock messages, serialized (channel names, CDR bytes)."""
    from rclpy.serialization import serialize_message

    from ersfd_msgs.msg import ProbeBlock
    from ersfd_rig.ros.message_fields import float_array, time_msg
    from ersfd_rig.physics.probes import ProbeModel
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.integrator import Simulation
    from ersfd_rig.physics.parameters import load_parameters
    from ersfd_rig.physics.rotor import RotorModel

    params = load_parameters(None)
    w1 = linear.first_critical_speed(RotorModel.from_parameters(params))
    w_start, w_end = 0.5 * w1, 1.5 * w1
    blocks = int(round((seconds or (w_end - w_start) / RAMP_RATE) * FS / BLOCK))
    probes = ProbeModel(params, seed=0)
    sim = Simulation(params, start="orbit", omega0=w_start)
    msg = ProbeBlock(sample_rate=FS, station_names=probes.station_names, channel_names=probes.channel_names,
                     axial_positions=probes.axial_positions, orientations=probes.orientations.tolist(),
                     sensitivities=probes.sensitivities, gap_voltages=probes.gap_voltages, keyphasor_angle=0.0)
    out = []
    for sequence in range(blocks):   # as Simulator._publish_block
        chunk = sim.advance(BLOCK / FS, w_end, RAMP_RATE, FS, stations=probes.stations)
        x = probes.readings(chunk.stations, chunk.phi)
        msg.sequence = sequence
        msg.samples_per_channel = x.shape[1]
        msg.header.stamp = time_msg(round(chunk.t[0] * 1e9))
        msg.displacements = float_array(x)
        msg.shaft_angles = float_array(chunk.phi)
        msg.shaft_speeds = float_array(chunk.omega)
        out.append(serialize_message(msg))
    return list(probes.channel_names), out


def received(data: list[bytes]) -> list:
    """The messages as the node's subscription callback gets them."""
    from rclpy.serialization import deserialize_message

    from ersfd_msgs.msg import ProbeBlock

    return [deserialize_message(d, ProbeBlock) for d in data]


def tracker_per_block(messages, repeat: int) -> dict[str, float]:
    """s per block of OrderTracker.update, numpy reference and kernels, on the run's blocks."""
    import numpy as np

    from ersfd_rig.analysis.order_tracking import OrderTracker, _NumpyOrderTracker
    from ersfd_rig.analysis.samples import ProbeBlockData

    blocks = []
    for m in messages:
        b = ProbeBlockData.from_message(m)
        blocks.append((float(b.t0) + np.arange(b.n) / b.sample_rate, b.shaft_angles, b.shaft_speeds, b.displacements))
    best = {}
    for _ in range(repeat):
        for label, cls in (("numpy reference", _NumpyOrderTracker), ("numba kernels", OrderTracker)):
            tracker = cls(blocks[0][3].shape[0], orders=(1, 2))
            start = time.process_time()
            for block in blocks:
                tracker.update(*block)
            best[label] = min(best.get(label, np.inf), (time.process_time() - start) / len(blocks))
    return best


def child_feed(path: str, curve_only: bool) -> None:
    """In the measuring process: print JSON {seconds, blocks, revolutions, module} of one run."""
    from ersfd_rig.analysis.samples import ProbeBlockData
    from ersfd_rig.analysis.session import RunUpSession

    with open(path, "rb") as f:
        names, data = pickle.load(f)
    messages = received(data)
    warm_up = RunUpSession(names, operating_range=(160.0, 185.0))   # loads the numba kernels, fills caches
    for msg in messages[:100]:
        warm_up.feed_block(ProbeBlockData.from_message(msg))
    session = RunUpSession(names, operating_range=(160.0, 185.0), **({"curve_only": True} if curve_only else {}))
    start = time.process_time()
    for msg in messages:
        session.feed_block(ProbeBlockData.from_message(msg))
    seconds = time.process_time() - start
    print(json.dumps({"seconds": seconds, "blocks": len(messages), "revolutions": session.analyzer.revolutions,
                      "module": __import__("ersfd_rig").__file__}))


def child_first_call() -> None:
    """In a fresh process: print JSON {import_s, first_update_s} of the tracker."""
    start = time.perf_counter()
    import numba  # noqa: F401  (its own import is paid by every numba user; reported with the import)
    import numpy as np

    from ersfd_rig.analysis.order_tracking import OrderTracker
    imported = time.perf_counter()
    t = np.arange(BLOCK) / FS
    OrderTracker(6).update(t, 100.0 * t, np.full(BLOCK, 100.0), np.zeros((6, BLOCK)))
    done = time.perf_counter()
    print(json.dumps({"import_s": imported - start, "first_update_s": done - imported}))


def tree_at(rev: str, root: Path) -> Path:
    """A copy of the working tree's ersfd_rig package with the sped-up files as at ``rev``; its sys.path entry."""
    dest = root / "ersfd_rig"
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns("__pycache__"))
    for name in SPED_UP:
        path = f"src/ersfd_rig/ersfd_rig/{name}"
        (dest / name).write_bytes(subprocess.run(["git", "show", f"{rev}:{path}"], cwd=REPO, check=True,
                                                 capture_output=True).stdout)
    return root


def in_child(path_entry: Path, args: list[str], env: dict | None = None) -> dict:
    env = dict(os.environ, **(env or {}))
    env["PYTHONPATH"] = os.pathsep.join([str(path_entry), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, __file__, *args], env=env, check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def force_calls(seconds: float, repeat: int) -> dict[str, float]:
    """Section 4 of the module docstring: label -> CPU s per simulated second."""
    from ersfd_rig.analysis.samples import ForceSample
    from ersfd_rig.analysis.session import RunUpSession
    from ersfd_rig.views.background import BackgroundViews
    from ersfd_rig.views.rerun_views import RunUpViews

    samples = [ForceSample(t=k / FORCE_RATE, support_force_x=(10.0, 20.0, 30.0), support_force_y=(-5.0, 1.0, 2.0),
                           damper_force_radial=-40.0, damper_force_tangential=12.0, eccentricity=2e-5,
                           eccentricity_ratio=0.15, whirl_rate=170.0, contact_state=1, rub=False, rub_force=0.0,
                           contact_event_count=0) for k in range(int(seconds * FORCE_RATE))]
    blocks = [samples[i:i + FORCE_BLOCK] for i in range(0, len(samples), FORCE_BLOCK)]
    cases = {"a call per sample (feed_forces)": False, "a call per block (feed_force_block)": True}
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench_analysis_forces_") as tmp:
        for r in range(repeat + 1):              # turn 0 warms Rerun and the session up, uncounted
            for i, (label, per_block) in enumerate(cases.items()):
                views = BackgroundViews(RunUpViews.open(Path(tmp) / f"{r}_{i}.rrd"))
                session = RunUpSession(("disk_x", "disk_y"), views=views)
                start = time.process_time()
                for block in blocks if r else blocks[:20]:
                    if per_block:
                        session.feed_force_block(block)
                    else:
                        for sample in block:
                            session.feed_forces(sample)
                views.drain()
                cpu = time.process_time() - start
                views.close()
                if r:
                    best[label] = min(best.get(label, float("inf")), cpu / seconds)
    return best


def _row(label: str, seconds: float, reference: float | None = None) -> str:
    us = 1e6 * seconds
    line = f"  {label:34s} {us:8.1f} us/block  {100 * seconds / BLOCK_AT_20X:5.1f} % of a block at 20x"
    if reference is not None:
        line += f"   {reference / seconds:5.1f}x faster"
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest counts")
    parser.add_argument("--seconds", type=float, help="simulated seconds of the run (default: all of it, ~123 s)")
    parser.add_argument("--before", default=BEFORE, help=f"git revision of the old files (default {BEFORE})")
    parser.add_argument("--smoke", action="store_true",
                        help="check that the bench runs: 2 s of the run, one repeat, no numba compile from cold")
    parser.add_argument("--child-feed", help=argparse.SUPPRESS)
    parser.add_argument("--child-first-call", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--curve-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.smoke:
        args.repeat, args.seconds = 1, args.seconds or SMOKE_SECONDS
    if args.repeat < 1:
        parser.error(f"--repeat: must be >= 1, got {args.repeat}")
    if args.seconds is not None and args.seconds <= 0.1:
        parser.error(f"--seconds: must be > 0.1 s, got {args.seconds}")
    if args.child_feed:
        child_feed(args.child_feed, args.curve_only)
        return
    if args.child_first_call:
        child_first_call()
        return

    names, data = run_up_messages(args.seconds)
    print(f"{len(data)} ProbeBlocks ({len(names)} channels x {BLOCK} samples at {FS:g} Hz) of the default run-up; "
          f"best of {args.repeat} runs per case")
    print("OrderTracker.update:")
    tracker = tracker_per_block(received(data), args.repeat)
    print(_row("numpy reference", tracker["numpy reference"]))
    print(_row("numba kernels", tracker["numba kernels"], tracker["numpy reference"]))

    with tempfile.TemporaryDirectory(prefix="bench_analysis_") as tmp:
        tmp = Path(tmp)
        with open(tmp / "messages.pickle", "wb") as f:
            pickle.dump((names, data), f)
        before = tree_at(args.before, tmp / "before")
        after = REPO / "src" / "ersfd_rig"
        feed = ["--child-feed", str(tmp / "messages.pickle")]
        cases = {f"before ({args.before})": (before, feed), "after (working tree)": (after, feed),
                 "after, curve_only=True": (after, feed + ["--curve-only"])}
        best, revolutions = {}, set()
        for _ in range(args.repeat):
            for label, (entry, child_args) in cases.items():
                result = in_child(entry, child_args)
                if not Path(result["module"]).resolve().is_relative_to(entry.resolve()):
                    raise RuntimeError(f"the measuring process imported {result['module']}, not the tree under {entry}")
                revolutions.add(result["revolutions"])
                best[label] = min(best.get(label, float("inf")), result["seconds"] / result["blocks"])
        if len(revolutions) != 1:
            raise RuntimeError(f"the cases tracked different numbers of revolutions: {sorted(revolutions)}")
        print(f"RunUpSession.feed_block(ProbeBlockData.from_message(msg)), views=None ({revolutions.pop()} revolutions):")
        old_s = best.pop(f"before ({args.before})")
        print(_row(f"before ({args.before})", old_s))
        for label, seconds in best.items():
            print(_row(label, seconds, old_s))

        print("first OrderTracker.update in a fresh process (numba kernels loaded from the cache or compiled):")
        # --smoke: the default cache, warmed by this process, instead of compiling into a new one
        cache = {} if args.smoke else {"NUMBA_CACHE_DIR": str(tmp / "numba_cache")}
        for label in ("warm cache",) if args.smoke else ("cold cache (compiles)", "warm cache"):
            first = in_child(after, ["--child-first-call"], cache)
            print(f"  {label:34s} {first['first_update_s']:8.3f} s   (import of numba + order_tracking "
                  f"{first['import_s']:.3f} s)")

    seconds = args.seconds or 123.0
    print(f"bearing-force samples to the live node's views ({FORCE_RATE:g} Hz, blocks of {FORCE_BLOCK}, "
          f"{seconds:g} s simulated, .rrd written), CPU per simulated s:")
    forces = force_calls(seconds, args.repeat)
    per_sample = forces["a call per sample (feed_forces)"]
    for label, cpu in forces.items():
        print(f"  {label:36s} {1e3 * cpu:7.3f} ms" + (f"   {per_sample / cpu:5.1f}x less" if cpu != per_sample else ""))


if __name__ == "__main__":
    main()
