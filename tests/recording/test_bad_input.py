"""Missing, empty, non-MCAP and foreign-profile files: a clear error naming file and reason."""
import pytest
from mcap.writer import Writer

from ersfd_rig.recording import BagReader, RecordingError


def _foreign_profile(path):
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros1", library="test")
        schema = writer.register_schema("std_msgs/String", "ros1msg", b"string data")
        channel = writer.register_channel("/chatter", "ros1", schema)
        writer.add_message(channel, log_time=1, data=b"\x00\x00\x00\x00", publish_time=1)
        writer.finish()


CASES = {
    "missing": (lambda p: None, "no such file"),
    "empty": (lambda p: p.write_bytes(b""), "empty file (0 bytes)"),
    "text": (lambda p: p.write_text("rosbag2_bagfile_information:\n  version: 9\n"), "not an MCAP file"),
    "foreign_profile": (_foreign_profile, "profile is 'ros1', expected 'ros2'"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_reader_error_names_file_and_reason(tmp_path, case):
    make, reason = CASES[case]
    path = tmp_path / f"{case}.mcap"
    make(path)
    with pytest.raises(RecordingError) as err:
        BagReader(path)
    assert str(path) in str(err.value) and reason in str(err.value)


@pytest.mark.parametrize("command", ["info", "recover", "play"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_cli_exits_non_zero_with_one_line(tmp_path, cli, case, command):
    make, reason = CASES[case]
    path = tmp_path / f"{case}.mcap"
    make(path)
    result = cli(command, path)
    assert result.returncode != 0
    assert str(path) in result.stderr and reason in result.stderr
    assert "Traceback" not in result.stderr and result.stderr.startswith(f"ersfd-rig {command}: error:")


def test_directory_without_mcap_files(tmp_path, cli):
    result = cli("info", tmp_path)
    assert result.returncode != 0 and "no .mcap files" in result.stderr


@pytest.mark.parametrize("flag, value, error", [
    ("--rate", "0", "--rate = 0.0; must be > 0"),
    ("--start", "-1", "--start = -1.0; must be >= 0 s"),
    ("--clock", "0", "--clock = 0.0; must be > 0 Hz"),
    ("--window", "0", "--window = 0 blocks; must be an integer >= 1"),
    ("--delay", "-2", "--delay = -2.0; must be >= 0 s"),
])
def test_play_rejects_an_option_out_of_range_naming_it_as_given(tmp_path, cli, flag, value, error):
    """Checked before the file is opened (it does not exist here), by playback's and the window's
    own checks, named with the command's flag."""
    result = cli("play", tmp_path / "x.mcap", flag, value)
    assert result.returncode == 2 and error in result.stderr and "Traceback" not in result.stderr
