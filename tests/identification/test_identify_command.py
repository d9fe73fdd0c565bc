"""``ersfd-rig identify``: the JSON contract, the outputs, and the clear errors (in process, one
start, no cluster: the Dask path is the bench's smoke test)."""
import json

import pytest

import twin_recordings as tr
from ersfd_rig.cli import main
from ersfd_rig.physics.parameters import load_parameters


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    rig = tr.machine({"unbalance.delta": 4.0e-3, "unbalance.phase": 0.8})
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    return tr.write_recording(path, rig, tr.run_up([rig], band=(112.0, 133.0), rate=5.0, seeds=[31])[0])


def test_json_output_and_files(recording, tmp_path, capsys):
    out = tmp_path / "twin"
    code = main(["identify", str(recording), "--fit", "unbalance.delta,unbalance.phase", "--fit", "supports.zeta1",
                 "--speed-range", "113", "132", "--channels", "damper_x", "damper_y", "disk_x",
                 "--output", str(out), "--starts", "1", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["parameters"]) == {"unbalance.delta", "unbalance.phase", "supports.zeta1"}
    p = d["parameters"]["unbalance.delta"]
    assert p["ci95"][0] < p["value"] < p["ci95"][1] and p["value"] == pytest.approx(4.0e-3, rel=0.02)
    assert d["correlation"]["keys"] == ["unbalance.delta", "unbalance.phase", "supports.zeta1"]
    assert {"condition", "poorly_determined", "combinations"} <= set(d["identifiability"])
    assert set(d["residuals"]) == {"damper_x", "damper_y", "disk_x"}
    for name in ("twin.yaml", "bode.png", "polar.png", "identify.json"):
        assert (out / name).stat().st_size > 0
    assert load_parameters(out / "twin.yaml").unbalance.delta == pytest.approx(p["value"])
    assert json.loads((out / "identify.json").read_text())["parameters"] == d["parameters"]


def test_several_recordings_share_the_machine_and_keep_their_unbalance(recording, tmp_path, capsys):
    other = tmp_path / "trial.mcap"
    rig = tr.machine({"unbalance.delta": 8.0e-3, "unbalance.phase": -0.5})
    tr.write_recording(other, rig, tr.run_up([rig], band=(112.0, 133.0), rate=5.0, seeds=[32])[0])
    out = tmp_path / "twin"
    assert main(["identify", str(recording), str(other), "--fit", "unbalance.delta,unbalance.phase,supports.zeta1",
                 "--channels", "damper_x", "damper_y", "--output", str(out), "--starts", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["parameters"]) == {"supports.zeta1", "unbalance.delta@0", "unbalance.delta@1",
                                    "unbalance.phase@0", "unbalance.phase@1"}
    assert d["parameters"]["unbalance.delta@1"]["value"] == pytest.approx(8.0e-3, rel=0.02)
    assert set(d["residuals"]) == {"damper_x@0", "damper_y@0", "damper_x@1", "damper_y@1"}
    assert load_parameters(out / "twin.yaml").unbalance.delta == pytest.approx(4.0e-3, rel=0.02)
    assert load_parameters(out / "twin_1.yaml").unbalance.delta == pytest.approx(8.0e-3, rel=0.02)
    assert (out / "bode_1.png").stat().st_size > 0


@pytest.mark.parametrize("args, code, words", [
    (["--fit", "damper.boss_count"], 2, "integer"),
    (["--fit", "supports.zeta1", "--set", "supports.damping=[100, 300, 600]"], 2, "no effect"),
    (["--fit", "damper.ring_modulus"], 1, "no effect on the measured 1X"),
    (["--fit", "unbalance.delta", "--channels", "nope_x"], 2, "nope_x"),
    (["--fit", "unbalance.delta", "--speed-range", "140", "100"], 2, "LO < HI"),
    (["--fit", "unbalance.delta", "--speed-range", "300", "400"], 2, "need >= 8"),
    (["--fit", "unbalance.delta", "--starts", "2", "--scheduler", "tcp://127.0.0.1:9"], 1, "does not answer"),
])
def test_bad_input_is_one_clear_line(recording, tmp_path, capsys, args, code, words):
    starts = [] if "--starts" in args else ["--starts", "1"]
    assert main(["identify", str(recording), "--output", str(tmp_path), *starts, *args]) == code
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
