"""Long operation: a rig held at speed for an hour of simulated time, at max pace; the analysis
session's memory (the process RSS) sampled every simulated minute.

The rig (Table 1, 10 kHz, 6 probe channels, 20 ms blocks, bearing forces at 50 Hz) is the
simulator's ``Simulation`` and ``ProbeModel`` as the simulator node drives them; every block and
force sample goes to a ``RunUpSession`` as the analysis node feeds it (the node without views
uses ``curve_only=True``; the full session, which the views use, keeps more: both are run).
ROS-free: the nodes' messages add no state that grows. Printed: RSS after each simulated
minute, and the growth after the first minute (the target: < 10 %).

    source scripts/env.sh
    python bench/bench_long_run.py [--minutes 60] [--speed 170] [--smoke]

``--smoke``: 2 simulated minutes with the history bounds cut to 2^12 samples, so the bounding
runs; its figures are not the README's.
"""
from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "ersfd_rig"))

FS, BLOCK, FORCE_EVERY = 10_000.0, 200, 200   # Hz, samples per block, samples per force sample (50 Hz)


def rss_mb() -> float:
    """The process's resident set size now [MB] (/proc/self/status VmRSS)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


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
        for f in forces_of(chunk, events):
            session.feed_forces(f)
        events += int(chunk.contact_events)
        if (sequence + 1) % per_minute == 0:
            samples.append(((sequence + 1) / per_minute, rss_mb()))
    return samples


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes held (default 60)")
    parser.add_argument("--speed", type=float, default=170.0, help="rad/s held (default 170)")
    parser.add_argument("--curve-only", action="store_true", help="only the node's lean session (default: both)")
    parser.add_argument("--smoke", action="store_true", help="2 simulated minutes, small history bounds")
    args = parser.parse_args()
    minutes = 2.0 if args.smoke else args.minutes
    bounds = {"history_samples": 2 ** 12, "force_samples": 2 ** 10} if args.smoke else {}
    print(f"hold at {args.speed:g} rad/s for {minutes:g} simulated min, max pace, Table 1 rig, 10 kHz, "
          f"6 channels; RSS per simulated minute (load: whatever else runs on this machine)")
    for curve_only in ([True] if args.curve_only else [True, False]):
        start = time.process_time()
        samples = run(minutes, args.speed, curve_only, bounds)
        cpu = time.process_time() - start
        first, last = samples[0][1], samples[-1][1]
        label = "curve_only session (analysis node, no views)" if curve_only else "full session (views)"
        print(f"  {label}: RSS {first:.1f} MB after 1 min, {last:.1f} MB after {samples[-1][0]:g} min: "
              f"growth {100.0 * (last - first) / first:+.1f} % ; CPU {cpu:.1f} s = "
              f"{60.0 * minutes / cpu:.0f}x real time")
        print("    minute: " + " ".join(f"{m:g}:{r:.0f}" for m, r in samples))


if __name__ == "__main__":
    main()
