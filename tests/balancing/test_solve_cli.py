"""``ersfd-rig balance solve``: the documented field-data file as written, its JSON keys, and bad input as one
line on stderr with a non-zero exit."""
import json
import textwrap

import pytest

from ersfd_rig import cli

ISSUE_FILE = textwrap.dedent("""\
    method: least_squares          # least_squares | min_max
    keep_trial: false              # true: each trial mass stayed on for the later trial runs
    initial: ["170@112", "53@78"]  # 1X per measurement point (probe x speed): amplitude@phase_deg
    trials:                        # one per correction plane, in plane order
      - mass: "1.15@0"             # trial mass@angle_deg
        response: ["235@94", "58@68"]
      - mass: "1.15@0"
        response: ["189@115", "77@104"]
    # or, instead of trials, the influence coefficients (rows: points, columns: planes):
    # influence: [["78.26@58", "18.26@140"], ["9.48@10", "32.96@142"]]
    max_mass: [3.4, 3.4]           # optional per-plane limits (min_max)
    """)


def solve(tmp_path, capsys, text, *flags):
    path = tmp_path / "job.yaml"
    path.write_text(text)
    code = cli.main(["balance", "solve", str(path), *flags])
    return code, capsys.readouterr()


def test_the_issue_file_solves_to_the_published_bruel_kjaer_answer(tmp_path, capsys):
    code, out = solve(tmp_path, capsys, ISSUE_FILE, "--json")
    assert code == 0
    result = json.loads(out.out)
    assert [c["plane"] for c in result["corrections"]] == [1, 2]
    # Brüel & Kjær Application Note 17-227 (J. Vaughan): 1.96 g @ 238 deg, 1.06 g @ 121 deg
    assert result["corrections"][0]["mass"] == pytest.approx(1.96, rel=0.015)
    assert result["corrections"][0]["angle_deg"] == pytest.approx(238.0, abs=1.0)
    assert result["corrections"][1]["mass"] == pytest.approx(1.06, rel=0.015)
    assert result["corrections"][1]["angle_deg"] == pytest.approx(121.0, abs=1.0)
    assert len(result["residual"]) == 2 and all("@" in r for r in result["residual"])
    assert result["rms_residual"] == pytest.approx(0.0, abs=1e-9)


def test_min_max_with_limits_splitting_and_iso(tmp_path, capsys):
    text = ISSUE_FILE.replace("method: least_squares", "method: min_max").replace(
        "max_mass: [3.4, 3.4]", "max_mass: [1.5, 3.4]") + textwrap.dedent("""\
        split:
          - plane: 2
            hole_angles_deg: [0, 45, 90, 135, 180, 225, 270, 315]
            weights: [0.25, 0.5, 1.0]
        iso: {grade: 1.0, rotor_mass: 20.0, speed_rpm: 3000, unbalance_per_mass: 100.0}
        """)
    code, out = solve(tmp_path, capsys, text, "--json")
    assert code == 0, out.err
    result = json.loads(out.out)
    assert result["corrections"][0]["mass"] <= 1.5 * (1 + 1e-6)
    assert result["max_residual"] > 0                    # the limit leaves a residual
    split = result["splits"][0]
    assert split["plane"] == 2 and 1 <= len(split["placements"]) <= 2
    assert result["iso"]["permissible_residual_unbalance_gmm"] == pytest.approx(9549.0 * 20.0 / 3000.0)
    code, out = solve(tmp_path, capsys, text)
    assert code == 0 and "plane 2 split:" in out.out and "ISO 21940-11" in out.out


@pytest.mark.parametrize("change, message", [
    (("method: least_squares", "method: lsq"), "method = 'lsq' is not allowed; allowed: least_squares, min_max"),
    (('"235@94"', '"235#94"'), "trials[0].response[0] = '235#94' is not an amplitude@phase_deg vector"),
    (('"1.15@0"             # trial', '"0@0"             # trial'), "trial mass of plane 1 is 0"),
    (("keep_trial: false", "keep_trial: false\nspeed: 3"), "unknown key speed; known keys:"),
    (('["189@115", "77@104"]', '["189@115"]'), "trials[1].response has 1 points, initial has 2"),
    (("max_mass: [3.4, 3.4]", "max_mass: [3.4, -1]"), "max_mass[1] = -1 must be a finite number > 0"),
])
def test_bad_files_are_one_line_and_exit_2(tmp_path, capsys, change, message):
    code, out = solve(tmp_path, capsys, ISSUE_FILE.replace(*change))
    assert code == 2
    assert message in out.err and out.err.count("\n") == 1 and out.out == ""


def test_missing_file(tmp_path, capsys):
    code = cli.main(["balance", "solve", str(tmp_path / "none.yaml")])
    assert code == 2 and "cannot read" in capsys.readouterr().err
