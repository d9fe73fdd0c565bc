"""A replayed sample recording gives the live analysis node the curve ``ersfd-rig analyze`` computes.

A real analysis node process (the launcher's NodeSpec) listens on the test's ROS domain; ``ersfd-rig
play`` republishes the sample's probes, set-points and bearing forces in another process. The curve
the node ends with must equal the offline curve of the same file: the same speed grid and 1X
amplitudes to 1e-9 of the peak, with no probe block lost on the way.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray

from ersfd_msgs.msg import AmplitudeFrequencyCurve, BearingForces
from ersfd_rig.ros.launcher import NodeSet, NodeSpec, child_environment
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, PROBE_QOS, STATE_QOS
from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.recording import BagReader
from ros_harness import CpuBurner, analysis_status, wait_until

# The Table 1 ERSFD sample: the rig the node loads by default.
SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"
TOPICS = ("/probes", "/speed_setpoint", "/bearing_forces")
RATE = 2.0            # x the recorded pace (~10x real time): 20x real time at 2 kHz, well within the node's reach
DISCOVERY_DELAY = 4.0  # s the player waits after creating its publishers (see below)
RELATIVE = 1e-9       # amplitude agreement, relative to the largest 1X amplitude


def _seen(nodes, statuses, curves) -> str:
    """What the test saw of the node, for a failure message."""
    return (f"last analysis status {statuses[-1] if statuses else None}; {len(curves.messages)} curve "
            f"message(s); tail of {nodes.process('analysis').log_path}:\n{nodes.process('analysis').log_tail()}")


# Discovery: the player waits for the node to match (after a module that ran node processes on
# this domain, the first announcements can be lost and the next periodic one finds the node), and
# it is paced by the node's progress (--paced-by analysis, ersfd_rig.pacing.back_pressure): never
# more than a window of blocks ahead of what the node has taken, so no queue can overflow and a
# CPU-starved node makes the replay slower, not lossy. The test runs with a CPU burner beside it.
def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _last_probe_sample_s(path) -> float:
    """Simulated time [s] of the last probe sample in the recording (its last block's last sample)."""
    from rclpy.serialization import deserialize_message

    from ersfd_msgs.msg import ProbeBlock

    block = deserialize_message(BagReader(path).last_message("/probes").data, ProbeBlock)
    return _stamp_s(block) + (block.samples_per_channel - 1) / block.sample_rate


def test_replayed_sample_reproduces_the_offline_curve(ros, tmp_path):
    offline = analyze_recording(SAMPLE, rrd=False, theory=False).result
    last_sample = _last_probe_sample_s(SAMPLE)
    assert offline.revolutions > 0 and offline.blocks_lost == 0
    recorded = sum(BagReader(SAMPLE).topics[t].message_count for t in TOPICS)

    node = ros.node("replay_check")
    curves = ros.collect("amplitude_frequency_curve", AmplitudeFrequencyCurve, qos=LATCHED_QOS, node=node)
    diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
    forces = ros.collect("bearing_forces", BearingForces, qos=PROBE_QOS, node=node)
    with NodeSet([NodeSpec("analysis", "analysis", {"theory_points": 0})], tmp_path / "logs") as nodes:
        def up():
            nodes.check()
            return bool(curves.messages)
        wait_until(up, 60.0, "the analysis node's first (empty) curve", poll=0.05)
        assert not len(curves.messages[-1].speeds)

        with CpuBurner(60.0):
            player = subprocess.run(
                [sys.executable, "-m", "ersfd_rig.cli", "play", str(SAMPLE), "--topics", *TOPICS, "--rate",
                 str(RATE), "--delay", str(DISCOVERY_DELAY), "--paced-by", "analysis", "--json"],
                env=child_environment(), capture_output=True, text=True, timeout=90)
        assert player.returncode == 0, player.stderr
        played = json.loads(player.stdout)
        assert played["published"] == recorded and sorted(played["replayed_topics"]) == sorted(TOPICS)
        # the sample predates BearingForces' displacements and per-sample seepage: sent as the installed type
        assert set(played["converted_topics"]) == {"/bearing_forces"}

        def statuses():
            return [s for s in map(analysis_status, list(diagnostics.messages)) if s is not None]

        def all_revolutions():
            nodes.check()
            return any(int(s["revolutions"]) >= offline.revolutions for s in statuses())
        try:
            wait_until(all_revolutions, 30.0, f"the node to complete {offline.revolutions} revolutions", poll=0.05)
        except AssertionError as exc:
            raise AssertionError(f"{exc}; player: {played['subscribers_at_start']} subscriber(s) matched at "
                                 f"start; {_seen(nodes, statuses(), curves)}") from None
        # the curve published with the last revolution: stamped at the sample's last probe sample
        wait_until(lambda: curves.messages and _stamp_s(curves.messages[-1]) >= last_sample - 1e-6, 10.0,
                   f"a curve stamped at the last probe sample ({last_sample:.3f} s)", poll=0.05)
        final = statuses()[-1]
        live = curves.messages[-1]
        seen = _seen(nodes, statuses(), curves)

    assert int(final["revolutions"]) == offline.revolutions, seen
    assert final["blocks_lost"] == "0" and final["rejected_blocks"] == "0", seen
    assert len(forces.messages) == BagReader(SAMPLE).topics["/bearing_forces"].message_count
    assert all(len(m.contact_state) == m.samples > 0 for m in forces.messages)
    np.testing.assert_array_equal(np.asarray(live.speeds), offline.speeds)
    mine = {c.name: c.amplitude_1x for c in offline.channels}
    assert {c.channel_name for c in live.channels} == set(mine)
    peak = max(float(np.max(a)) for a in mine.values())
    for c in live.channels:
        np.testing.assert_allclose(np.asarray(c.amplitude_1x), mine[c.channel_name], rtol=0, atol=RELATIVE * peak,
                                   err_msg=c.channel_name)
