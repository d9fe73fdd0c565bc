"""``ersfd-rig play`` into a subscriber in another process: order, the player's timing, /clock,
and topics of types that are not installed skipped with a warning."""
import json
import signal

import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray

from conftest import HERE, start
from ersfd_rig.recording import BagWriter, DefinitionSource, QosProfile, TopicMetadata
from ersfd_rig.recording.definitions import MessageDefinition

RATE = 2.0
TIMING_TOLERANCE_S = 0.025  # s: the player's wakeups on a shared 2-core machine
CLOCK_PERIOD = 0.01         # s (wall) between /clock ticks: --clock 100 Hz


def _recording(path):
    gaps_ms = np.random.default_rng(3).integers(10, 90, size=39)
    log_times = 1_700_000_000_000_000_000 + np.concatenate([[0], np.cumsum(gaps_ms)]) * 1_000_000
    bag = BagWriter(path, fsync=False)
    probes = TopicMetadata("/rig/probes", "std_msgs/msg/Float64MultiArray",
                           offered_qos_profiles=(QosProfile(reliability="reliable"),))
    bag.create_topic(probes, DefinitionSource().definition(probes.type))
    bag.create_topic(TopicMetadata("/ghost", "ghost_msgs/msg/Rotor"),
                     MessageDefinition("ghost_msgs/msg/Rotor", "ros2msg", "float64 omega\n"))
    for i, t in enumerate(log_times.tolist()):
        bag.write("/rig/probes", serialize_message(Float64MultiArray(data=[float(i), 2.0 * i])), t, t)
        bag.write("/ghost", b"\x00\x01\x00\x00" + bytes(8), t, t)
    bag.close()
    return log_times


def test_play_reproduces_order_timing_and_clock(tmp_path):
    """The player loops so that a pass after discovery completed is whole; SIGINT ends it."""
    path = tmp_path / "run.mcap"
    log_times = _recording(path)
    span = (log_times[-1] - log_times[0]) / 1e9 / RATE
    out = tmp_path / "received.json"
    subscriber = start(HERE / "_subscriber.py", "/rig/probes", len(log_times), 60.0, out)
    line = subscriber.stdout.readline()
    while line and line.strip() != "ready":   # the middleware may log to stdout first (Fast DDS)
        line = subscriber.stdout.readline()
    assert line.strip() == "ready"
    player = start("-m", "ersfd_rig.cli", "play", path, "--rate", RATE, "--clock", 1 / CLOCK_PERIOD, "--loop",
                   "--json")
    subscriber.communicate(timeout=90)
    player.send_signal(signal.SIGINT)
    stdout, stderr = player.communicate(timeout=30)
    assert player.returncode == 0, stderr
    played = json.loads(stdout)
    assert played["loops"] >= 1 and played["replayed_topics"] == ["/rig/probes"]
    assert "ghost_msgs/msg/Rotor is not installed" in played["skipped_topics"]["/ghost"]
    assert "not replaying /ghost" in stderr

    data = json.loads(out.read_text())
    one_pass = data["received"][-len(log_times):]  # the subscriber stops on a whole, ordered pass
    assert [int(i) for _, i, _ in one_pass] == list(range(len(log_times)))
    # The player's timing is the contract: when it published each message, as the DDS source
    # timestamp says, not when the subscriber process was next given the CPU to take it.
    sent = np.array([s for _, _, s in one_pass])
    expected = (log_times - log_times[0]) / 1e9 / RATE
    # Against the pass's median latency, so that one late first message does not shift them all.
    latency = sent - expected
    assert np.max(np.abs(latency - np.median(latency))) < TIMING_TOLERANCE_S
    # The player's own record of its worst lateness (every pass) covers what the stamps show of
    # this pass, against its first message (released at once), within the publish path's 5 ms.
    assert np.max(latency - latency[0]) <= played["max_lateness_s"] + 0.005
    assert isinstance(played["realtime_scheduling"], bool)
    clock = np.array(data["clock"]).reshape(-1, 3)[:, [2, 1]]   # (source time s, bag time ns)
    assert log_times[0] <= clock[:, 1].min() and clock[:, 1].max() <= log_times[-1] + 0.05e9
    # Within a pass the clock only moves forward; it jumps back once per loop.
    assert np.count_nonzero(np.diff(clock[:, 1]) < 0) <= played["loops"]
    # The ticks of the whole pass: the player publishes one each CLOCK_PERIOD of wall time and
    # each goes out within the timing tolerance of its schedule, so the pass holds at least its
    # length over (period + tolerance) of them and no two consecutive ones are further apart
    # than a period plus twice the tolerance (a clock that stalls, or ticks lost in a row,
    # fail); the clock moves forward throughout, and each tick reads the bag time at which it
    # was published (the pass's own timing, at rate RATE).
    inside = clock[(clock[:, 0] >= sent[0]) & (clock[:, 0] <= sent[-1])]
    published_s, bag_s = inside[:, 0] - sent[0], (inside[:, 1] - log_times[0]) / 1e9 / RATE
    assert inside.shape[0] >= span / (CLOCK_PERIOD + TIMING_TOLERANCE_S)
    assert np.all(np.diff(inside[:, 1]) > 0)
    gaps = np.diff(np.concatenate([[0.0], published_s, [sent[-1] - sent[0]]]))
    assert gaps.max() < CLOCK_PERIOD + 2 * TIMING_TOLERANCE_S, f"clock gap of {gaps.max():.3f} s in the pass"
    assert np.max(np.abs(bag_s - published_s - np.median(bag_s - published_s))) < TIMING_TOLERANCE_S + CLOCK_PERIOD
