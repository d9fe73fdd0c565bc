"""``ersfd-rig fleet``'s bad input: one line on stderr naming the option, value and allowed
range, exit code 2, and no node started (every check runs before the launch)."""
import pytest

from ersfd_rig.cli import main


@pytest.mark.parametrize("argv, words", [
    (["fleet"], ["FLEET.yaml or --rigs N"]),
    (["fleet", "f.yaml", "--rigs", "2"], ["FLEET.yaml or --rigs N"]),
    (["fleet", "--rigs", "0"], ["rigs", "0", "[1, 4096]"]),
    (["fleet", "--rigs", "2", "--duration", "-1"], ["--duration", "-1", "(0, 1e9]"]),
    (["fleet", "--rigs", "2", "--part", "3/2"], ["--part", "3/2", "1 <= K <= N"]),
    (["fleet", "--rigs", "2", "--part", "3/3"], ["--part 3/3", "no rig"]),
    (["fleet", "--rigs", "2", "--seed", "-4"], ["--seed", "-4", ">= 0"]),
    (["fleet", "--rigs", "2", "--foxglove", "70000"], ["--foxglove", "70000", "[1, 65535]"]),
    (["fleet", "--rigs", "2", "--layout", "one"], ["--layout", "'one'", "hosts, per-rig"]),
    (["fleet", "--rigs", "2", "--record", "--max-bag-size", "-5"], ["--max-bag-size", "-5 B", ">= 0"]),
    (["fleet", "--rigs", "2", "--record", "--max-bag-duration", "-1"], ["--max-bag-duration", "-1 s", "finite"]),
])
def test_bad_input_is_one_line_naming_it(argv, words, capsys, tmp_path):
    assert main(argv + ["--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ersfd-rig fleet: error:"), err
    for word in words:
        assert word in err, (word, err)
    assert not any(tmp_path.iterdir()), "a run directory was made for bad input"
