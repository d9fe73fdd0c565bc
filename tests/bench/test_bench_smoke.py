"""Every bench in bench/ runs: each is started as a user starts it, with ``--smoke`` (the same
code paths at a small size), and must exit 0 and print the lines that carry its figures, so a
bench broken by a change fails CI instead of rotting until someone measures again. The figures
themselves are not checked here (a loaded CI machine gives any timing), except what a bench
states as the rig's contract whatever the load: no probe block lost."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"
HANG = 600.0
"""s: a smoke that has not finished by then hangs (each takes well under a minute); the limit only
turns a hang into a failure with the bench's output."""

EXPECTED = {
    "bench_fleet.py": [r"^  forked: first probe block [\d.]+ s, goal accepted [\d.]+ s, total [\d.]+ s "
                       r"\(wall\); CPU [\d.]+ s; load [\d.]+ -> [\d.]+$",
                       r"^  exec'd: first probe block [\d.]+ s, goal accepted [\d.]+ s, total [\d.]+ s ",
                       r"^  total wall, exec'd / forked: [\d.]+ ",
                       r"^\s+1\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+0\s",   # nothing lost
                       r"^\s+2\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+0\s",
                       r"^CPU per rig-second relative to N=1: N=1: 1.00, N=2: "],
    "bench_fleet_command.py": [r"^\s+2\s+hosts\s+forked\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+0\s",   # data flowed, nothing lost
                               r"^\s+2\s+hosts\s+exec\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+0\s",
                               r"^\s+2\s+per-rig\s+forked\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+0\s",
                               r"^N=2: per-rig / hosts: up [\d.]+x, CPU [\d.]+x, wall [\d.]+x",
                               r"^N=2: hosts, exec'd / forked: up [\d.]+x, CPU [\d.]+x, wall [\d.]+x"],
    "bench_integrator.py": [r"^reference: rig integrator rtol 1e-11", r"^  rig DP5\s+rtol", r"^  DOP853\s+rtol",
                            r"^  N =\s+4:", r"^  dynamic\s+\d+ ns = [\d.]+x reduced", r"^  run-up, dynamic :",
                            r"^total bench time"],
    "bench_analysis.py": [r"^  numba kernels\s+[\d.]+ us/block", r"^  after \(working tree\)\s+[\d.]+ us/block",
                          r"^  after, curve_only=True", r"^  warm cache\s+[\d.]+ s",
                          r"^  a call per sample \(feed_forces\)\s+[\d.]+ ms",
                          r"^  a call per block \(feed_force_block\)\s+[\d.]+ ms"],
    "bench_long_run.py": [r"^  curve_only session .*: RSS [\d.]+ MB after 1 min, [\d.]+ MB after 2 min: growth",
                          r"^  full session \(views\): RSS [\d.]+ MB after 1 min",
                          r"^\s+analysis: RSS [\d.]+ MB after 1 min, [\d.]+ MB after \d+ min: growth",
                          r"^\s+recorder: RSS [\d.]+ MB after 1 min",
                          r"blocks lost: analysis 0 of \d+, recording 0 of \d+ .*recording: (?:[2-9]|\d{2,}) files"],
    "bench_nodes.py": [r"^\s+max\s+[\d.]+\s+\S+\s+\d+\s+\d+\s+0\s+\d+\s+0\s",   # nothing lost, node or file
                       r"^\s+max: node CPU ms per simulated s over the ramp: .*simulator"],
    "bench_recording.py": [r"^writer core", r"^  \d+ messages \(\d+ probe blocks", r"--paced-by recorder\).*: +0 of \d+ "
                           r"probe blocks lost", r"^  \d+ messages in [\d.]+ s = \d+ msg/s"],
    "bench_studies.py": [r"^1\. harmonic-balance curve, 21 speeds", r"^2\. study numerics",
                         r"^3\. fig5c campaign \(\d+ variants, 21 speeds"],
    "bench_identify.py": [r"^read the recording: [\d.]+ s \(\d+ speeds x 6 channels\)",
                          r"^2 starts on Dask: +[\d.]+ s, \d+ model solves",
                          r"^2 starts in process: +[\d.]+ s, \d+ model solves", r"^ratio in process / Dask: [\d.]+",
                          r"^  unbalance\.delta = 0\.0035"],   # the sample is the Table 1 rig: 3.5e-3 kg m
    "bench_import.py": [r"^read\s+[\d.]+\s+[\d.]+", r"^import\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+\d+$",
                        r"^recording: 313 probe blocks", r"^import CPU per thread"],   # every 20 ms block written
    "bench_views.py": [r"^recording .*: 250 probe blocks", r"^  MCAP read \+ decode only",
                       r"^  working tree, without \.rrd", r"^  working tree, with \.rrd"],
}


def test_every_bench_has_a_smoke_test():
    assert sorted(p.name for p in BENCH.glob("bench_*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("bench", sorted(EXPECTED))
def test_bench_smoke_runs_and_prints_its_figures(bench):
    result = subprocess.run([sys.executable, str(BENCH / bench), "--smoke"], capture_output=True, text=True,
                            timeout=HANG, env=dict(os.environ))
    output = f"stdout:\n{result.stdout[-3000:]}\nstderr:\n{result.stderr[-3000:]}"
    assert result.returncode == 0, output
    missing = [p for p in EXPECTED[bench] if not re.search(p, result.stdout, re.MULTILINE)]
    assert not missing, f"lines missing: {missing}\n{output}"
