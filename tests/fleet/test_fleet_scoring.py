"""Alarm scoring against a hand-made ground truth: delays, misses and false alarms counted by hand."""
import pytest

from ersfd_rig.fleet.ground_truth import GroundTruthEvent
from ersfd_rig.fleet.scoring import score

EVENTS = [GroundTruthEvent(0.0, "a", "start"), GroundTruthEvent(100.0, "a", "fault", {"kind": "rub"}),
          GroundTruthEvent(150.0, "b", "fault", {"kind": "blade_loss"}), GroundTruthEvent(300.0, "a", "fault",
                                                                                       {"kind": "oil_loss"}),
          GroundTruthEvent(120.0, "b", "wear", {"unbalance.delta": 4e-3})]


def test_delays_misses_and_false_alarms():
    alarms = [(50.0, "a"),      # before any fault of a: false
              (103.5, "a"),     # detects a's rub after 3.5 s
              (104.0, "a"),     # same window: neither a detection nor false
              (170.0, "a"),     # after a's rub window, in b's: a's alarm, false
              (400.0, "a")]     # 100 s after a's oil loss: outside the 60 s window, false; the oil loss is missed
    s = score(EVENTS, alarms, window=60.0).to_dict()
    assert (s["faults"], s["detected"], s["missed"], s["false_alarms"]) == (3, 1, 2, 3)
    assert s["mean_delay_s"] == pytest.approx(3.5) and s["max_delay_s"] == pytest.approx(3.5)
    assert [(d["rig"], d["kind"], d["delay"]) for d in s["detections"]] == [
        ("a", "rub", pytest.approx(3.5)), ("b", "blade_loss", None), ("a", "oil_loss", None)]


def test_window_must_be_positive():
    with pytest.raises(ValueError, match=r"window = 0 s; allowed: a number > 0 s"):
        score(EVENTS, [], 0)
