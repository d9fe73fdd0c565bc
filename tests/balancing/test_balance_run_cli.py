"""``ersfd-rig balance run``: the contract's JSON keys and the files written (the integrator engine,
no ROS: the same session as over the node set), and bad options as one line with exit 2."""
import json

import pytest

from ersfd_rig import cli


def test_run_on_the_integrator_writes_the_contract_keys_and_the_figures(tmp_path, capsys):
    code = cli.main(["balance", "run", "--planes", "disk,-0.62", "--speeds", "100,150", "--trial", "1e-3@0",
                     "--engine", "integrator", "--set", "damper.type=sfd", "--grade", "0.5",
                     "--output", str(tmp_path), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    result = json.loads(out.out)
    assert [c["plane"] for c in result["corrections"]] == ["disk", "-0.62"]
    assert set(result["corrections"][0]) == {"plane", "mass_radius", "angle_deg"}
    assert result["reduction_percent"] >= 90.0 and 1 <= result["iterations"] <= 3
    assert result["iso"]["permissible_residual_unbalance_gmm"] == pytest.approx(9549 * 0.5 * 643 / 1766.6, rel=1e-3)
    [run_dir] = list(tmp_path.glob("balance_*"))
    assert json.loads((run_dir / "result.json").read_text())["corrections"] == result["corrections"]
    assert (run_dir / "report.txt").read_text().startswith("corrections to install")
    assert sorted(p.name for p in run_dir.glob("*.png")) == ["balance_100.png", "balance_150.png"]


@pytest.mark.parametrize("args, message", [
    (["--planes", "rotor", "--speeds", "100"], "--planes: 'rotor' is not a station"),
    (["--planes", "disk", "--speeds", "100,-3"], "--speeds: -3 rad/s is outside (0, 10000] rad/s"),
    (["--planes", "disk"], "give the balance speeds: --speeds W,... or --run-up"),
    (["--planes", "disk,0", "--speeds", "100"], "names one plane twice"),
    (["--planes", "disk,-0.62", "--speeds", "100", "--trial", "1e-3@0,1e-3@0,1e-3@0"], "one trial for all planes or one per plane (2), got 3"),
    (["--planes", "disk", "--speeds", "100", "--target-reduction", "120"], "--target-reduction = 120 % is outside (0, 100] %"),
    (["--planes", "disk", "--speeds", "100", "--slow-roll", "120"], "--slow-roll = 120 rad/s must lie in (0, 100) rad/s"),
    (["--planes", "disk", "--speeds", "100", "--from", "90"], "--from/--to need --run-up"),
    (["--planes", "disk", "--run-up", "--to", "150"], "must contain the top of operation.speed_range (185 rad/s)"),
    (["--planes", "disk", "--run-up", "--slow-roll", "20"], "--slow-roll = 20 rad/s must lie in (61."),
    (["--planes", "disk", "--speeds", "100", "--set", "unbalance.masses=3"], "parameter unbalance.masses = 3 must be a list"),
])
def test_bad_options(tmp_path, capsys, args, message):
    code = cli.main(["balance", "run", *args, "--engine", "integrator", "--output", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
