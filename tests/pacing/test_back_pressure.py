"""The back-pressure gate and the CDR sequence reader, without a ROS graph.

The sequence reader is checked against rclpy's own serializer (the independent side); the gate
against a slow consumer thread: never more than ``window`` blocks in flight, the waiting charged
to the consumer that caused it.
"""
import threading
import time

import pytest
from rclpy.serialization import serialize_message

from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.pacing.back_pressure import ConsumerWindow, probe_sequence


@pytest.mark.parametrize("frame_id", ["", "r", "rig", "rigX", "a longer frame id of 29 chars"])
@pytest.mark.parametrize("sequence", [0, 1, 6224, 2**40 + 3])
def test_probe_sequence_reads_what_rclpy_serialized(frame_id, sequence):
    msg = ProbeBlock(sequence=sequence, sample_rate=1e4, samples_per_channel=2, displacements=[1.0, 2.0])
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    assert probe_sequence(serialize_message(msg)) == sequence


def test_probe_sequence_refuses_short_data():
    with pytest.raises(ValueError, match="too short"):
        probe_sequence(b"\x00\x01\x00\x00")


def test_window_must_be_a_positive_integer():
    with pytest.raises(ValueError, match="window = 0 blocks"):
        ConsumerWindow(("analysis",), 0)


def test_a_producer_never_runs_more_than_the_window_ahead_of_the_slowest_consumer():
    """The analysis consumer takes each block as it is released (never behind); the recorder, a
    thread taking one every 2 ms, is the slow one."""
    window, blocks = 8, 120
    gate = ConsumerWindow(("analysis", "recorder"), window)
    sent = []            # sequences released by the gate, in order
    taken = {"recorder": 0}
    worst = []           # in flight to the recorder (released, not yet taken) at each release
    lock = threading.Lock()

    def recorder():
        gate.update("recorder", 0)
        while taken["recorder"] < blocks:
            time.sleep(0.002)
            with lock:
                if taken["recorder"] < len(sent):
                    taken["recorder"] += 1
                    gate.update("recorder", taken["recorder"], taken["recorder"])

    thread = threading.Thread(target=recorder)
    gate.update("analysis", 0)
    thread.start()
    holders = set()
    for s in range(blocks):
        held = gate.wait_for(s)
        if held:
            holders.add(held)
        with lock:
            sent.append(s)
            worst.append(len(sent) - taken["recorder"])
        gate.update("analysis", s + 1, s + 1)
    thread.join(timeout=30)
    assert max(worst) <= window
    assert holders == {"recorder"}
    assert gate.most_waited_for() == "recorder"
    assert gate.consumers["recorder"].waited > 0.1 and gate.consumers["analysis"].waited == 0.0


def test_an_unrequired_consumer_is_never_waited_for_and_a_silent_required_one_always_is():
    gate = ConsumerWindow(("analysis",), 4)
    gate.update("monitor", 0)                  # not required: ignored
    assert gate.holding(0) == "analysis"       # never heard from: wait
    gate.update("analysis", 0)
    assert [gate.wait_for(s) for s in range(4)] == [None] * 4
    assert gate.holding(4) == "analysis"
    stop = threading.Event()
    stop.set()
    assert gate.wait_for(4, stop) == "analysis"   # a stopping producer is let go


def test_a_replay_starting_at_a_later_sequence_is_paced_from_its_first_block():
    gate = ConsumerWindow(("analysis",), 3)
    gate.update("analysis", 0)                 # a fresh consumer: nothing taken
    assert [gate.wait_for(s) for s in (500, 501, 502)] == [None] * 3
    assert gate.holding(503) == "analysis"
    gate.update("analysis", 501)               # took block 500
    assert gate.holding(503) is None
