"""The offline analysis tells a progress callback how far the replay is, and draws nothing itself
(the terminal bar is the command's): ``progress(done, total)`` once per replayed message."""
from pathlib import Path

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.recording import BagReader

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_sfd_run_up.mcap"
REPLAYED = ("ersfd_msgs/msg/ProbeBlock", "ersfd_msgs/msg/BearingForces", "ersfd_msgs/msg/SpeedSetpoint",
            "ersfd_msgs/msg/FaultEvent")


def test_progress_counts_every_replayed_message(capsys):
    calls = []
    analysis = analyze_recording(SAMPLE, rrd=False, theory=False,
                                 progress=lambda done, total: calls.append((done, total)))
    # the truth: the recording's own message counts of the replayed types (its summary section)
    expected = sum(1 for m in BagReader(SAMPLE).messages([t.name for t in BagReader(SAMPLE).topics.values()
                                                            if t.type in REPLAYED]))
    assert [done for done, _ in calls] == list(range(1, expected + 1))
    assert {total for _, total in calls} == {expected}
    assert analysis.result.revolutions > 0
    assert capsys.readouterr().err == ""     # no bar drawn by the analysis

