"""``ersfd-rig run-up``'s bad input: one line on stderr naming the option, value, unit and allowed
range, exit code 2, and no node started (every check runs before the launch)."""
import pytest

from ersfd_rig.cli import main


@pytest.mark.parametrize("argv, words", [
    (["--max-bag-size", "-1"], ["--max-bag-size", "-1 B", ">= 0"]),
    (["--max-bag-duration", "-2"], ["--max-bag-duration", "-2 s", ">= 0"]),
    (["--max-bag-duration", "nan"], ["--max-bag-duration", "nan s", "finite"]),
    (["--max-bag-duration", "inf"], ["--max-bag-duration", "inf s", "finite"]),
    (["--foxglove", "70000"], ["--foxglove", "70000", "[1, 65535]"]),
])
def test_bad_input_is_one_line_naming_it(argv, words, capsys, tmp_path):
    assert main(["run-up", *argv, "--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ersfd-rig run-up: error:"), err
    for word in words:
        assert word in err, (word, err)
    assert not any(tmp_path.iterdir()), "a run directory was made for bad input"
