"""Throughput and peak memory of ``ersfd-rig import`` on a large NI TDMS file.

Generates (streamed with npTDMS, segment by segment, so the generator itself stays small) a TDMS
of ``--gigabytes`` of raw float64 samples: 8 channels at 50 kHz (three X/Y proximity-probe pairs
of a Jeffcott rotor run-up through its critical speed, a keyphasor, and an accelerometer channel
the map leaves out), then runs, each in its own process, side by side:

1. ``read``: npTDMS reading every mapped channel chunk by chunk and nothing else (the floor);
2. ``import``: ``ersfd-rig import FILE --map MAP --output DIR`` (every pass: statistics, pulses,
   conversion, probe blocks, MCAP uncompressed: the command's default);
3. ``import zstd``: the same with ``--compression zstd``;
4. ``analyze``: ``ersfd-rig analyze`` of the recording of 2 (``--no-rrd --no-theory``), whose peak
   RSS must not grow with the file either.

Printed: file size, raw bytes of the mapped channels (7 x 8 B per sample), wall time, throughput
in MB/s of those raw samples (1 MB = 1e6 B) per wall second and per CPU second (user + system of
the process: what it would take alone on a core), peak RSS of each process (MB), their ratio, and the
machine's load average while it ran (2 cores shared with other work: the figures are upper
bounds of the time on an idle machine), and the import's CPU per thread (main: conversion and
serialization; reader: the file read ahead; writer: MCAP chunks and the disk): on two idle cores
the busiest thread bounds the wall time. Targets: import >= 100 MB/s, peak RSS <= 600 MB.

    source scripts/env.sh
    python bench/bench_import.py [--gigabytes 2] [--dir /tmp] [--keep]
    python bench/bench_import.py --smoke          # a few MB, a few s: the real code path, small
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

RATE = 50_000.0          # Hz
CHANNELS = 8
SEGMENT = 1 << 20        # samples per channel per TDMS segment (8 MiB each)
W_N, ZETA, EPS = 300.0, 0.05, 20e-6       # rad/s, 1, m: the rotor
W_FROM, W_TO = 100.0, 500.0               # rad/s over the file
SENSITIVITY = 7.874      # V/mm
GAP = -9.5               # V
PAIRS = (("brg1", 45.0, 135.0, 0.2), ("brg2", 45.0, 135.0, -0.25), ("disk", 0.0, 90.0, 0.0))
TARGET_MB_S, TARGET_RSS_MB = 100.0, 600.0

_READ = """
import json, resource, sys, time
from nptdms import TdmsFile
names = json.loads(sys.argv[2]); t = time.perf_counter(); n = 0
with TdmsFile.open(sys.argv[1]) as f:
    channels = [f["Rig"][c] for c in names]
    length = len(channels[0])
    for offset in range(0, length, 65536):
        for c in channels:
            n += c.read_data(offset, min(65536, length - offset)).size
u = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"seconds": time.perf_counter() - t, "samples": n, "cpu": u.ru_utime + u.ru_stime,
                  "rss_mb": u.ru_maxrss / 1024}))
"""


def channel_names() -> list[str]:
    return [f"{p}_{a}" for p, *_ in PAIRS for a in "XY"] + ["Keyphasor", "Accel"]


def write_tdms(path: Path, samples: int) -> None:
    """The run-up, segment by segment: a linear ramp W_FROM -> W_TO over the file."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    duration = samples / RATE
    alpha = (W_TO - W_FROM) / duration
    rng = np.random.default_rng(1)
    props = {"wf_increment": 1.0 / RATE, "wf_start_offset": 0.0, "unit_string": "V"}
    with TdmsWriter(path) as writer:
        for a in range(0, samples, SEGMENT):
            t = np.arange(a, min(a + SEGMENT, samples)) / RATE
            omega = W_FROM + alpha * t
            phi = W_FROM * t + 0.5 * alpha * t * t
            r = omega / W_N
            x = EPS * r * r / (1 - r * r + 2j * ZETA * r) * np.exp(1j * phi)
            data = {}
            for name, ax, ay, runout in PAIRS:
                for axis, angle in (("X", ax), ("Y", ay)):
                    theta = np.radians(angle)
                    d = np.real(x * np.exp(-1j * theta)) + 2e-6 * np.cos(phi - runout - theta)
                    data[f"{name}_{axis}"] = GAP - SENSITIVITY * 1e3 * (d + 0.3e-6 * rng.standard_normal(t.size))
            u = np.mod(phi + np.pi, 2 * np.pi) - np.pi
            data["Keyphasor"] = 5.0 * np.clip(0.5 + u / 0.3, 0, 1) * np.clip(0.5 + (1.0 - u) / 0.3, 0, 1)
            data["Accel"] = rng.standard_normal(t.size)
            objects = [RootObject({"name": "bench"}), GroupObject("Rig")] if a == 0 else []
            objects += [ChannelObject("Rig", n, data[n], properties=props if a == 0 else {}) for n in channel_names()]
            writer.write_segment(objects)


def channel_map() -> dict:
    return {"keyphasor": {"channel": "Rig/Keyphasor", "edge": "rising"},
            "probes": [{"name": name, "station": 0.1 * i, "x": {"channel": f"Rig/{name}_X", "angle_deg": ax},
                        "y": {"channel": f"Rig/{name}_Y", "angle_deg": ay}, "sensitivity": SENSITIVITY,
                        "unit": "V/mm", "gap_voltage": GAP} for i, (name, ax, ay, _) in enumerate(PAIRS)]}


def child_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def run_read(path: Path, mapped: list[str]) -> dict:
    out = subprocess.run([sys.executable, "-c", _READ, str(path), json.dumps(mapped)], check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout)


def run_import(path: Path, map_path: Path, output: Path, *options: str) -> dict:
    """``ersfd-rig import`` in a child process (:func:`run_command`)."""
    return run_command("import", str(path), "--map", str(map_path), "--output", str(output), "--json", *options)


def run_command(*args: str) -> dict:
    """``ersfd-rig ARGS`` in a child process; its wall time, CPU and peak RSS (RUSAGE_CHILDREN of
    a fresh helper process, so an earlier run's RSS does not mask it) and its JSON output."""
    code = ("import json, resource, subprocess, sys, time\n"
            "t = time.perf_counter()\n"
            "r = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
            "print(json.dumps({'seconds': time.perf_counter() - t, 'code': r.returncode, 'out': r.stdout,"
            " 'err': r.stderr, 'rss_mb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,"
            " 'cpu': resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime"
            " + resource.getrusage(resource.RUSAGE_CHILDREN).ru_stime}))\n")
    cmd = [sys.executable, "-c", code, sys.executable, "-m", "ersfd_rig.cli", *args]
    result = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    if result["code"] != 0:
        raise SystemExit(f"{args[0]} failed: {result['err'].strip()}")
    result["summary"] = json.loads(result["out"])
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gigabytes", type=float, default=2.0, help="raw sample bytes of the file, GB (1e9 B)")
    parser.add_argument("--dir", default=tempfile.gettempdir(), help="where the TDMS and the recording go")
    parser.add_argument("--smoke", action="store_true", help="a few MB: checks the code path, not the figures")
    parser.add_argument("--keep", action="store_true", help="keep the generated files")
    args = parser.parse_args(argv)
    gigabytes = 0.02 if args.smoke else args.gigabytes
    samples = int(gigabytes * 1e9 / (8 * CHANNELS))
    work = Path(tempfile.mkdtemp(prefix="bench_import_", dir=args.dir))
    try:
        path, map_path = work / "run.tdms", work / "map.yaml"
        t = time.perf_counter()
        write_tdms(path, samples)
        generated = time.perf_counter() - t
        map_path.write_text(yaml.safe_dump(channel_map()))
        mapped = [n for n in channel_names() if n != "Accel"]
        load_before = os.getloadavg()
        read = run_read(path, mapped)
        imported = run_import(path, map_path, work / "rec")
        rec_size = sum(f.stat().st_size for f in (work / "rec").iterdir())
        analyzed = run_command("analyze", str(work / "rec"), "--no-rrd", "--no-theory", "--json")
        shutil.rmtree(work / "rec")
        zstd = run_import(path, map_path, work / "rec", "--compression", "zstd")
        zstd_size = sum(f.stat().st_size for f in (work / "rec").iterdir())
        load_after = os.getloadavg()
        raw = 8.0 * samples * len(mapped)
        print(f"TDMS: {path.stat().st_size / 1e9:.3f} GB, {CHANNELS} channels x {samples} samples at {RATE:g} Hz "
              f"({samples / RATE:.0f} s), generated in {generated:.1f} s")
        print(f"mapped raw samples: {len(mapped)} channels, {raw / 1e6:.0f} MB")
        print(f"{'case':11} {'wall [s]':>9} {'MB/s':>8} {'CPU [s]':>8} {'MB/CPU s':>9} {'peak RSS [MB]':>14}")
        for name, r in (("read", read), ("import", imported), ("import zstd", zstd), ("analyze", analyzed)):
            print(f"{name:11} {r['seconds']:9.2f} {raw / 1e6 / r['seconds']:8.1f} {r['cpu']:8.2f} "
                  f"{raw / 1e6 / r['cpu']:9.1f} {r['rss_mb']:14.0f}")
        print(f"import / read: {imported['seconds'] / read['seconds']:.2f} x the time; "
              f"zstd / none: {zstd['seconds'] / imported['seconds']:.2f} x the time, "
              f"{zstd['cpu'] / imported['cpu']:.2f} x the CPU")
        s = imported["summary"]
        print(f"recording: {s['probe_blocks']} probe blocks, {s['keyphasor_pulses']} pulses, "
              f"{rec_size / 1e6:.0f} MB (uncompressed), {zstd_size / 1e6:.0f} MB with zstd")
        print(f"load average (1 min) before/after: {load_before[0]:.2f} / {load_after[0]:.2f} on {os.cpu_count()} cores")
        threads = imported["summary"]["cpu_seconds"]
        bound = max(max(threads.values()), imported["cpu"] / 2)   # the busiest thread, or both cores full
        print("import CPU per thread [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in threads.items())
              + f"; on two idle cores its wall time is at least max(busiest thread, process CPU / 2) = "
              f"{bound:.1f} s, i.e. at most {raw / 1e6 / bound:.0f} MB/s (from CPU times, not a wall-clock "
              f"measurement)")
        if not args.smoke:
            mb_s = raw / 1e6 / imported["seconds"]
            print(f"targets: throughput {mb_s:.0f} MB/s (>= {TARGET_MB_S:.0f}: "
                  f"{'met' if mb_s >= TARGET_MB_S else 'MISSED'}), peak RSS {imported['rss_mb']:.0f} MB "
                  f"(<= {TARGET_RSS_MB:.0f}: {'met' if imported['rss_mb'] <= TARGET_RSS_MB else 'MISSED'}); "
                  f"analyze peak RSS {analyzed['rss_mb']:.0f} MB")
        if s["probe_blocks"] != -(-samples // int(round(0.02 * RATE))):
            raise SystemExit(f"expected {samples} samples in 20 ms blocks, got {s['probe_blocks']} blocks")
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
