"""bench/bench_identify.py --smoke runs (so the bench never rots): both cases, their ratio."""
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_the_bench_smoke_runs():
    done = subprocess.run([sys.executable, str(REPO / "bench" / "bench_identify.py"), "--smoke"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "2 starts on Dask" in out and "2 starts in process" in out and "model solves" in out
    assert "ratio in process / Dask" in out
    assert "unbalance.delta = 0.0035" in out     # the sample is the Table 1 rig: 3.5e-3 kg m
