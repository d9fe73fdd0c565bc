"""``ersfd-rig balance run`` over the node set (simulator, ramp controller, analysis, recorder as
processes on this session's isolated ROS domain): the real procedure, kept short (two balance
speeds, one correction, the simulator at full pace).

Truth: the applied unbalance. On the SFD away from the critical speed the film is near linear
(e/c < 0.2, physics tests), so the single-plane correction from the trial run must be minus the
rig's unbalance within 2 % and 2 deg."""
import json
import math
from pathlib import Path

import pytest

from ersfd_rig import cli
from ersfd_rig.physics.faults import parse_fault
from ersfd_rig.recording.reader import BagReader


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = tmp_path_factory.mktemp("balance")
    code = cli.main(["balance", "run", "--planes", "disk", "--speeds", "100,150", "--trial", "2e-3@0",
                     "--set", "damper.type=sfd", "--set", "unbalance.phase=1.0", "--max-corrections", "1",
                     "--output", str(out), "--json"])
    assert code == 0
    [run_dir] = list(out.glob("balance_*"))
    return json.loads((run_dir / "result.json").read_text()), run_dir


def test_single_plane_correction_is_minus_the_applied_unbalance(job):
    result, _ = job
    [c] = result["corrections"]
    assert c["plane"] == "disk"
    assert c["mass_radius"] == pytest.approx(3.5e-3, rel=0.02)
    expected = math.degrees(1.0) + 180.0
    assert (c["angle_deg"] - expected + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=2.0)
    assert result["reduction_percent"] >= 95.0 and result["iterations"] == 1


def test_every_run_is_recorded_with_its_plane_masses_as_events(job):
    result, run_dir = job
    assert [r["label"] for r in result["runs"]] == ["reference", "trial 1 (disk)", "verification 1"]
    assert all(r["recording"] for r in result["runs"]) and all(all(r["settled"]) for r in result["runs"])
    reader = BagReader(run_dir / "recording")
    events = [m for _, m in reader.decoded(["/fault_events"])]
    # the trial fitted, then swapped for the correction at the same plane (one mass per plane)
    assert [e.kind for e in events] == ["plane_mass", "plane_mass"]
    assert events[0].spec == "plane_mass:plane=disk,mass_radius=0.002,angle=0"
    fitted = parse_fault(events[1].spec).values          # the verification's mass is the correction
    assert fitted["mass_radius"] == pytest.approx(result["corrections"][0]["mass_radius"], rel=1e-9)
    assert fitted["angle"] == pytest.approx(result["corrections"][0]["angle_deg"], abs=1e-6)
    assert sorted(p.name for p in run_dir.glob("balance_*.png")) == ["balance_100.png", "balance_150.png"]


def test_run_up_session_over_ros_under_a_namespace_balances_from_the_measured_curves(tmp_path):
    """Every run a run-up over the node set, under a namespace: the speeds are the measured critical
    speed (the rig's w1 = 123 rad/s lifted by the 5 rad/s^2 ramp's lag) and the top of the
    operating range; the correction, from 1X read off the run-ups' curves at the critical speed
    (where the SFD film is least linear), is still minus the applied unbalance within 6 % and 3 deg."""
    code = cli.main(["balance", "run", "--planes", "disk", "--run-up", "--trial", "2e-3@0",
                     "--set", "damper.type=sfd", "--set", "unbalance.phase=1.0", "--max-corrections", "1",
                     "--namespace", "rig_a", "--output", str(tmp_path), "--json"])
    assert code == 0
    [run_dir] = list(tmp_path.glob("balance_*"))
    result = json.loads((run_dir / "result.json").read_text())
    low, top = result["speeds"]
    assert 123.0 < low < 130.0 and top == 185.0
    [c] = result["corrections"]
    assert c["mass_radius"] == pytest.approx(3.5e-3, rel=0.06)
    assert (c["angle_deg"] - math.degrees(1.0) - 180.0 + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=3.0)
    assert [r["label"] for r in result["runs"]] == ["reference", "trial 1 (disk)", "verification 1"]
    assert all(r["recording"] for r in result["runs"]) and result["reduction_percent"] >= 90.0
