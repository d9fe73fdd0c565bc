"""The ground-truth log: written line by line, read back, bad lines named."""
import json

import pytest

from ersfd_rig.fleet.ground_truth import GroundTruthError, GroundTruthLog, read_events


def test_events_round_trip_and_are_on_disk_before_close(tmp_path):
    path = tmp_path / "run" / "ground_truth.jsonl"
    clock = iter([100.0, 101.5]).__next__
    log = GroundTruthLog(path, clock=clock)
    log.write(0.0, "rig00", "start", {"speed": 0.0})
    log.write(12.5, "rig01", "fault", {"kind": "rub", "clearance": 2e-4})
    lines = path.read_text().splitlines()          # before close: flushed
    assert json.loads(lines[1]) == {"time": 12.5, "wall_time": 101.5, "rig": "rig01", "event": "fault",
                                    "values": {"kind": "rub", "clearance": 2e-4}}
    log.close()
    events = read_events(path)
    assert [(e.time, e.rig, e.event, e.wall_time) for e in events] == [(0.0, "rig00", "start", 100.0),
                                                                     (12.5, "rig01", "fault", 101.5)]


def test_bad_events_are_refused(tmp_path):
    with GroundTruthLog(tmp_path / "g.jsonl") as log:
        with pytest.raises(GroundTruthError, match="event = 'alarm'"):
            log.write(1.0, "rig00", "alarm")
        with pytest.raises(GroundTruthError, match=r"time = -1.0 s"):
            log.write(-1.0, "rig00", "fault")
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"time": 0, "wall_time": 0, "rig": "a", "event": "start", "values": {}}\n{"time": 1}\n')
    with pytest.raises(GroundTruthError, match=r"bad.jsonl:2: keys"):
        read_events(bad)
