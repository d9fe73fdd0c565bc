"""The study campaigns' speed figures, measured side by side in one run.

    source scripts/env.sh && python bench/bench_studies.py [--all] [--quick] [--smoke]

1. One harmonic-balance curve of 201 speeds (Table 1, 0.5-1.5 w1, with stability), against the
   same curve through a generic film callable (no kernel fast path): target < 0.5 s.
2. The batched run-up of a 64-variant family (fig. 5c's deltas repeated) through
   ``campaign.variant.run_ups`` (integration + the rig's 1X order tracking), in x real time per
   variant, with the study numerics (rtol 1e-4, 20 samples per revolution, 4 s chunks) and the
   previous ones (rtol 1e-6, 40 per revolution, 1 s chunks) interleaved: wall (numba's threads,
   one per core) and this process's CPU (x real time per core-second, stable under load):
   target >= 2000x by wall.
3. One campaign (fig5c, 201 speeds, run-ups on) on a LocalCluster of 1 and of 2 workers (started
   and warmed up before the clock), from an empty cache each, with the CPU per variant of this
   process and its workers: target 2 workers >= 1.7 x one.
4. With ``--all``: ``study all`` (every paper study, 201 speeds, run-ups) on 2 workers from an
   empty cache: target < 3 min on a 2-core machine.

Beside each figure it prints the CPU the rest of the machine used meanwhile (% of one core,
from /proc/stat less this process and its children): figures measured while other jobs ran are
lower bounds. ``--quick`` uses 61 speeds and 16 variants; ``--smoke`` (what CI runs, to check that
the bench runs) 21 speeds and 4 variants: neither gives the README's figures.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))

import numpy as np  # noqa: E402


def machine_cpu_seconds() -> float:
    fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
    return sum(int(v) for i, v in enumerate(fields[:8]) if i not in (3, 4)) / os.sysconf("SC_CLK_TCK")


def own_cpu_seconds() -> float:
    """CPU [s] of this process and its descendants (the Dask workers, a ``study all`` child) so far,
    from /proc: each live process's own time plus that of its children already reaped."""
    total, todo = 0.0, [os.getpid()]
    tick = os.sysconf("SC_CLK_TCK")
    while todo:
        pid = todo.pop()
        try:
            f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(f[11]) + int(f[12]) + int(f[13]) + int(f[14])) / tick
            for tid in os.listdir(f"/proc/{pid}/task"):
                todo += [int(c) for c in Path(f"/proc/{pid}/task/{tid}/children").read_text().split()]
        except OSError:
            continue
    return total


class Measure:
    """Wall time of a block and the CPU the rest of the machine used meanwhile (% of a core)."""

    def __enter__(self):
        self.m0, self.o0, self.t0 = machine_cpu_seconds(), own_cpu_seconds(), time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.t0
        own = self.own = own_cpu_seconds() - self.o0
        self.other = max(0.0, 100.0 * ((machine_cpu_seconds() - self.m0) - own) / self.wall)

    def text(self) -> str:
        return f"(rest of the machine: {self.other:.0f} % of a core)"


def bench_curve(points: int) -> None:
    from ersfd_rig.physics import linear, steady_state
    from ersfd_rig.physics.oil_film import film_force, FilmModel
    from ersfd_rig.physics.parameters import load_parameters
    from ersfd_rig.physics.rotor import RotorModel

    rotor = RotorModel.from_parameters(load_parameters())
    w1 = linear.first_critical_speed(rotor)
    speeds = np.linspace(0.5 * w1, 1.5 * w1, points)
    model = FilmModel.from_parameters(rotor.params.damper)
    generic = lambda *a: film_force(model, *a)          # the same film, without the kernel fast path
    steady_state.harmonic_balance_curve(rotor, speeds[:3])
    with Measure() as fast:
        a = steady_state.harmonic_balance_curve(rotor, speeds)
    with Measure() as slow:
        b = steady_state.harmonic_balance_curve(rotor, speeds, film=generic)
    same = max(abs(x.e - y.e) / y.e for s, t in zip(a.solutions, b.solutions) for x, y in zip(s.orbits, t.orbits))
    print(f"1. harmonic-balance curve, {points} speeds: {fast.wall:.3f} s {fast.text()}; generic film "
          f"callable {slow.wall:.3f} s {slow.text()}: {slow.wall / fast.wall:.1f}x; roots equal to {same:.1e}; "
          f"target < 0.5 s: {'met' if fast.wall < 0.5 else 'NOT met'}")


PREVIOUS_NUMERICS = dict(rtol=1e-6, samples_per_revolution=40, chunk_seconds=1.0)
"""Tighter numerics than the studies': the side-by-side shows what the study numerics save."""


def bench_batch(n: int) -> None:
    """The study numerics against the previous ones (rtol 1e-6, 40 samples per revolution, 1 s
    chunks), interleaved twice in this process; best of each. Wall time with numba's threads (one
    per core) and this process's own CPU time (stable under load: x real time per core-second)."""
    from ersfd_rig.campaign import variant
    from ersfd_rig.physics import linear
    from ersfd_rig.physics.parameters import load_parameters
    from ersfd_rig.physics.rotor import RotorModel

    base = load_parameters()
    w1 = linear.first_critical_speed(RotorModel.from_parameters(base))
    deltas = np.resize(np.arange(2.0e-3, 5.01e-3, 0.5e-3), n)
    alpha = variant.DEFAULT_RAMP_RATE_PER_W1_SQ * w1 * w1
    items = [(i, base.replace(**{"unbalance.delta": float(d)}), 0.8 * w1, 1.2 * w1, alpha, w1)
             for i, d in enumerate(deltas)]
    variant.run_ups(items[:2])   # compile / load the kernels
    sim = 0.4 * w1 / alpha
    runs = {"study": {}, "previous": PREVIOUS_NUMERICS}
    best = {}
    for _ in range(2):
        for name, numerics in runs.items():
            c0 = time.process_time()
            with Measure() as m:
                revs, failed, fs = variant.run_ups(items, **numerics)
            cpu = time.process_time() - c0
            peak = max(r[:, 3].max() for r in revs.values())
            if name not in best or m.wall < best[name][0].wall:
                best[name] = (m, cpu, fs, len(failed), peak)
    for name, (m, cpu, fs, failed, peak) in best.items():
        print(f"2. batched run-up of {n} variants, {name} numerics ({sim:.1f} s simulated each, {fs:.0f} Hz, "
              f"order-tracked): {m.wall:.2f} s wall, {sim * n / m.wall:.0f}x real time per variant "
              f"{m.text()}; own CPU {cpu:.2f} s: {sim * n / cpu:.0f}x per core-second; failed {failed}; "
              f"largest journal peak {peak * 1e6:.3f} um")
    (ms, cs, *_), (mp, cp, *_) = best["study"], best["previous"]
    factor = sim * n / ms.wall
    print(f"2. study numerics {mp.wall / ms.wall:.2f}x faster by wall, {cp / cs:.2f}x by own CPU; "
          f"target >= 2000x real time per variant: {'met' if factor >= 2000 else 'NOT met'} ({factor:.0f}x)")


def _campaign(names, workers: int, points: int) -> tuple[float, float, int]:
    """(wall [s], CPU of this process and its workers [s], variants) of the campaigns ``names``
    on a fresh LocalCluster of ``workers`` (started and warmed up before the clock starts)."""
    from ersfd_rig.campaign import cluster, studies
    from ersfd_rig.physics.parameters import load_parameters

    base = load_parameters()
    with tempfile.TemporaryDirectory() as out, cluster.dask_client(workers=workers) as client:
        client.run(lambda: __import__("ersfd_rig.campaign.variant"))     # workers up and importing
        c0, t0, n = own_cpu_seconds(), time.perf_counter(), 0
        for name in names:
            result = cluster.run_campaign(studies.paper_study(name, base), base, cluster.Options(points=points), out,
                                          client=client)
            n += len(result.variants)
        return time.perf_counter() - t0, own_cpu_seconds() - c0, n


def bench_workers(points: int) -> None:
    with Measure() as m1:
        one, cpu1, n = _campaign(["fig5c"], 1, points)
    with Measure() as m2:
        two, cpu2, _ = _campaign(["fig5c"], 2, points)
    print(f"3. fig5c campaign ({n} variants, {points} speeds, run-ups): 1 worker {one:.2f} s {m1.text()}, "
          f"2 workers {two:.2f} s {m2.text()}: {one / two:.2f}x; own CPU per variant {cpu1 / n:.3f} s (1 worker), "
          f"{cpu2 / n:.3f} s (2 workers); target >= 1.7x: {'met' if one / two >= 1.7 else 'NOT met'}")


def bench_all(points: int) -> None:
    """``ersfd-rig study all`` as a user runs it (cluster start-up, files and figures included)."""
    import subprocess

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "src" / "ersfd_rig"), os.environ.get("PYTHONPATH", "")]))
    with tempfile.TemporaryDirectory() as out, Measure() as m:
        subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "study", "all", "--points", str(points), "--workers", "2",
                        "--output", out, "--json"], env=env, check=True, stdout=subprocess.DEVNULL)
    print(f"4. ersfd-rig study all ({points} speeds, run-ups) on 2 workers: {m.wall:.1f} s {m.text()}, "
          f"own CPU {m.own:.1f} s; "
          f"target < 180 s: {'met' if m.wall < 180 else 'NOT met'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--all", action="store_true", help="also time study all (minutes)")
    ap.add_argument("--quick", action="store_true", help="61 speeds, 16 variants: a check of the script")
    ap.add_argument("--smoke", action="store_true", help="21 speeds, 4 variants: that the bench runs (CI)")
    args = ap.parse_args()
    points, n = (21, 4) if args.smoke else (61, 16) if args.quick else (201, 64)
    print(f"bench_studies on {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    bench_curve(points)
    bench_batch(n)
    bench_workers(points)
    if args.all:
        bench_all(points)


if __name__ == "__main__":
    main()
