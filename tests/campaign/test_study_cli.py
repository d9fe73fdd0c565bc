"""``ersfd-rig study``: bad input gives one clear line on stderr and a non-zero exit before any
work; a small campaign through the command's own LocalCluster writes what it says."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ersfd_rig import cli

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("args, message", [
    (("fig7",), "unknown study 'fig7'; known studies: fig4, fig5a"),
    (("custom", "--vary", "damper.clearence=2e-4,3e-4"), "unknown parameter damper.clearence"),
    (("custom", "--vary", "supports.zeta1=0.01:0.05:0"), "the range is empty"),
    (("custom", "--vary", "supports.zeta1="), "the list of values is empty"),
    (("custom",), "needs at least one --vary"),
    (("fig5c", "--vary", "supports.zeta1=0.01"), "--vary is for the custom study"),
    (("fig5c", "--points", "2"), "--points = 2 must be in [3, 5000]"),
    (("fig5c", "--set", "damper.clearance=-1"), "parameter damper.clearance = -1"),
])
def test_bad_input_is_one_line_and_a_non_zero_exit(args, message, tmp_path, capsys):
    code = cli.main(["study", *args, "--output", str(tmp_path)])
    err = capsys.readouterr().err
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err
    assert not (tmp_path / "cache").exists()


def test_a_scheduler_that_does_not_answer_is_one_line_within_10_s(tmp_path, capsys):
    import distributed  # noqa: F401  (imported before the clock starts: 1 to 5 s on a loaded machine)

    t0 = time.monotonic()
    code = cli.main(["study", "fig5c", "--scheduler", "tcp://127.0.0.1:9", "--output", str(tmp_path)])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "the Dask scheduler at tcp://127.0.0.1:9 does not answer" in lines[0], err
    assert elapsed < 10.0


def test_a_custom_campaign_through_the_command(tmp_path):
    """The command's default path: its own LocalCluster (in a child process: the cluster's
    processes end with it), --json on stdout, the JSON, CSV and PNG files it names."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "src" / "ersfd_rig"), env.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "study", "custom", "--vary",
                           "supports.zeta1=0.01,0.03", "--points", "5", "--no-time-domain", "--workers", "2",
                           "--output", str(tmp_path), "--json"], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    (study,) = out["studies"]
    assert study["workers"] == 2 and study["computed"] == 2 and study["failed"] == []
    assert [v["overrides"] for v in study["variants"]] == [{"supports.zeta1": 0.01}, {"supports.zeta1": 0.03}]
    peaks = [v["hb"]["peak"]["journal"]["um_0pk"] for v in study["variants"]]
    assert peaks[0] > peaks[1]                                   # more support damping, a lower peak
    folder = tmp_path / "custom"
    assert json.loads((folder / "custom.json").read_text())["variants"][0]["hb"] == study["variants"][0]["hb"]
    assert (folder / "custom.png").stat().st_size > 10_000
    for v in study["variants"]:
        assert (folder / v["csv"]["hb"]).exists() and "runup" not in v["csv"]
