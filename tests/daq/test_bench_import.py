"""bench/bench_import.py --smoke runs (a few MB of TDMS through ``ersfd-rig import``), so the bench never rots."""
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_import.py"


def test_bench_import_smoke(tmp_path):
    out = subprocess.run([sys.executable, str(BENCH), "--smoke", "--dir", str(tmp_path)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "import " in out.stdout and "peak RSS" in out.stdout and "313 probe blocks" in out.stdout
    assert list(tmp_path.iterdir()) == []   # the generated files are removed
