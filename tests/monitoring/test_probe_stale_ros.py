"""The analysis node's per-probe diagnostics: a probe whose blocks stop goes STALE within 3 s."""
import time

import numpy as np

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.ros.launcher import NodeSet, NodeSpec
from ersfd_rig.ros.message_fields import float_array
from ersfd_rig.ros.qos_profiles import PROBE_QOS, STATE_QOS
from ersfd_rig.physics import load_parameters
from ros_harness import wait_until

STALE = DiagnosticStatus.STALE[0]


def _block(sequence, names, n=200, fs=10_000.0, omega=120.0):
    t0 = sequence * n / fs
    t = t0 + np.arange(n) / fs
    msg = ProbeBlock(sequence=sequence, sample_rate=fs, samples_per_channel=n, channel_names=names,
                     station_names=[c.rsplit("_", 1)[0] for c in names], keyphasor_angle=0.0,
                     axial_positions=float_array(np.zeros(len(names))),
                     orientations=float_array(np.zeros(len(names))),
                     sensitivities=float_array(np.full(len(names), 7874.0)),
                     gap_voltages=float_array(np.full(len(names), -10.0)))
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t0), int(round((t0 % 1) * 1e9))
    msg.displacements = float_array(np.tile(20e-6 * np.cos(omega * t), len(names)))
    msg.shaft_angles = float_array(omega * t)
    msg.shaft_speeds = float_array(np.full(n, omega))
    return msg


def test_probe_goes_stale_within_3_s_after_its_blocks_stop(ros, tmp_path):
    """Default parameters: diagnostics every 1 s, STALE after 1.5 s without a block."""
    names = load_parameters().probe_channels()[0]
    nodes = NodeSet([NodeSpec("analysis", "analysis", {"theory_points": 0})], tmp_path)
    nodes.start()
    try:
        node = ros.node("probe_source")
        pub = node.create_publisher(ProbeBlock, "probes", PROBE_QOS)
        diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
        wait_until(lambda: pub.get_subscription_count() > 0, 60.0, "the analysis node's subscription")
        sequence = 0

        def probe_levels():
            out = {}
            for msg in diagnostics.messages[-3:]:
                out.update({s.name: s for s in msg.status if s.name.startswith("probe ")})
            return out

        deadline = time.monotonic() + 30.0
        while not any(s.level[0] != STALE for s in probe_levels().values()):   # fresh data judged
            pub.publish(_block(sequence, names))
            sequence += 1
            time.sleep(0.02)
            assert time.monotonic() < deadline, "no live probe status"
        nodes.check()
        stopped = time.monotonic()
        count = len(diagnostics.messages)
        wait_until(lambda: any(all(s.level[0] == STALE for s in m.status if s.name.startswith("probe "))
                               and any(s.name.startswith("probe ") for s in m.status)
                               for m in diagnostics.messages[count:]), 10.0, "STALE probe statuses")
        assert time.monotonic() - stopped < 3.0
        status = probe_levels()[f"probe {names[0]}"]
        assert "no probe data for" in status.message
    finally:
        nodes.stop()
