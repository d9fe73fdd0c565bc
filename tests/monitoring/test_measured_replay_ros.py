"""A physical machine's run-up replayed into monitoring: ``play`` of a recording with a non-rig
channel set drives a live analysis node started with the default rig file, and the rig's own
probes afterwards get the rig's theory back.

The recording (tests/measured_run.py) holds only probe blocks of three pairs brg1..brg3 on a
single-mass rotor with a closed-form 1X response, no rig parameters. The node must follow the
stream's channels: its curve starts at the recorded RAMP set-point, has those six channels and no theory (the rig's model is not this
machine's), equals the offline analysis of the same file, puts the critical speed where the
closed form does (0.3 %) with the separation margin against the operating range it was given, and
/diagnostics carries a status per imported probe whose overall level lies within the closed
form's pk-pk over the monitor's level window (1 %): the window holds a few revolutions while the
speed ramps, so the level at the reported (newest) speed alone is not the truth near the peak.
"""
import json
import subprocess
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import JointState

import measured_run as run
from ersfd_msgs.msg import AmplitudeFrequencyCurve, ProbeBlock
from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.analysis.probe_monitor import DEFAULT_LEVEL_WINDOW
from ersfd_rig.ros.launcher import NodeSet, NodeSpec, child_environment
from ersfd_rig.ros.message_fields import float_array
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, PROBE_QOS, STATE_QOS
from ersfd_rig.physics import load_parameters
from ersfd_rig.physics.units import RAD_S_PER_RPM, UM_PER_M
from ros_harness import analysis_status, wait_until

RATE = 10.0            # x the recorded pace: the 20 s ramp in about 2 s
DISCOVERY_DELAY = 4.0  # s the player waits for discovery (see tests/nodes/test_replay.py)
RELATIVE = 1e-9        # live against offline 1X amplitude, relative to the largest
OPERATING = (170.0, 190.0)   # rad/s, given to the node as a user replaying a DAQ file would
STALE = DiagnosticStatus.STALE[0]
LEVEL_TOLERANCE = 0.01  # overall pk-pk against the window's closed-form envelope: noise (0.05 um rms
                        # on >= 97 um pk-pk) and 80 samples a revolution (peaks 0.08 % low)
RAMP_FROM = 4.0        # s into the run (120 rad/s): the RAMP set-point, heard before the first block,
                       # must carry over to the session the stream's channels make


def _rig_block(names, z, angles, n=200, fs=10_000.0, omega=120.0) -> ProbeBlock:
    """One block of the rig's own probe channels (a few revolutions' worth of a 1X signal)."""
    t = np.arange(n) / fs
    msg = ProbeBlock(sequence=0, sample_rate=fs, samples_per_channel=n, channel_names=names,
                     station_names=[c.rsplit("_", 1)[0] for c in names], keyphasor_angle=0.0,
                     axial_positions=float_array(z), orientations=float_array(angles),
                     sensitivities=float_array(np.full(len(names), 7874.0)),
                     gap_voltages=float_array(np.full(len(names), -10.0)))
    msg.displacements = float_array(np.tile(20e-6 * np.cos(omega * t), len(names)))
    msg.shaft_angles = float_array(omega * t)
    msg.shaft_speeds = float_array(np.full(n, omega))
    return msg


def _window_envelope_pp(speed: float, mode: float) -> tuple[float, float]:
    """um pk-pk: twice the smallest and the largest closed-form 1X amplitude over the monitor's
    level window that ends at ``speed`` [rad/s] (the newest sample's): its revolutions span the
    speeds ``speed - RAMP_RATE * window`` to ``speed``, so the window's pk-pk lies between them.
    Near the peak the amplitude moves by about 5 % across that window."""
    speeds = np.linspace(speed - run.RAMP_RATE * DEFAULT_LEVEL_WINDOW, speed, 101)
    amplitudes = 2 * UM_PER_M * mode * np.abs(run.response(speeds))
    return float(amplitudes.min()), float(amplitudes.max())


def _probe_statuses(msg) -> dict:
    return {s.name[len("probe "):]: s for s in msg.status if s.name.startswith("probe ")}


def test_replayed_measured_run_drives_the_analysis_and_the_probe_monitor(ros, tmp_path):
    path = run.write_recording(tmp_path / "measured.mcap", operating_range=OPERATING, ramp_from=RAMP_FROM)["path"]
    offline = analyze_recording(path, rrd=False).result
    assert offline.speeds[0] > run.W_FROM + RAMP_FROM * run.RAMP_RATE - 1.0   # the curve starts at the set-point
    node = ros.node("measured_replay_check")
    curves = ros.collect("amplitude_frequency_curve", AmplitudeFrequencyCurve, qos=LATCHED_QOS, node=node)
    diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
    orders = ros.collect("order_tracking", JointState, qos=STATE_QOS, node=node)
    settings = {"theory_points": 5, "diagnostics_period": 0.1,
                "operating_speed_min": OPERATING[0], "operating_speed_max": OPERATING[1]}
    with NodeSet([NodeSpec("analysis", "analysis", settings)], tmp_path / "logs") as nodes:
        def up():
            nodes.check()
            return bool(curves.messages)
        wait_until(up, 60.0, "the analysis node's first (empty) curve", poll=0.05)
        assert curves.messages[-1].theory, "the node solves the rig's theory for the rig's own probes"
        player = subprocess.run(
            [sys.executable, "-m", "ersfd_rig.cli", "play", str(path), "--rate", str(RATE),
             "--delay", str(DISCOVERY_DELAY), "--paced-by", "analysis", "--json"],
            env=child_environment(), capture_output=True, text=True, timeout=90)
        assert player.returncode == 0, player.stderr
        assert sorted(json.loads(player.stdout)["replayed_topics"]) == ["/probes", "/speed_setpoint"]

        def all_revolutions():
            nodes.check()
            return any(int(s["revolutions"]) >= offline.revolutions
                       for s in map(analysis_status, list(diagnostics.messages)) if s is not None)
        wait_until(all_revolutions, 30.0, f"the node to complete {offline.revolutions} revolutions", poll=0.05)
        time.sleep(0.5)   # the curve published with the last revolution is in
        live = curves.messages[-1]
        order_names = list(orders.messages[-1].name) if orders.messages else []
        replayed = list(diagnostics.messages)
        log = nodes.process("analysis").log_tail()

        # the rig's own probes again (a rig run after the replay): the node takes them and its theory back
        pub = node.create_publisher(ProbeBlock, "probes", PROBE_QOS)
        rig_names, rig_z, rig_angles = load_parameters().probe_channels()
        wait_until(lambda: pub.get_subscription_count() > 0, 30.0, "the analysis node's subscription")
        count = len(curves.messages)
        pub.publish(_rig_block(rig_names, rig_z, rig_angles))
        wait_until(lambda: any([c.channel_name for c in m.channels] == rig_names
                               for m in curves.messages[count:]), 30.0, "a curve of the rig's channels")
        back = next(m for m in curves.messages[count:] if [c.channel_name for c in m.channels] == rig_names)
        assert len(back.theory) == len(curves.messages[0].theory) > 0

    names = run.channels()
    assert [c.channel_name for c in live.channels] == names, log
    assert len(live.theory) == 0, "no theory of the rig's model for another machine's probes"
    np.testing.assert_array_equal(np.asarray(live.speeds), offline.speeds, err_msg=log + player.stdout)
    peak = max(float(np.max(c.amplitude_1x)) for c in offline.channels)
    for c in live.channels:
        np.testing.assert_allclose(np.asarray(c.amplitude_1x), offline.channel(c.channel_name).amplitude_1x,
                                   rtol=0, atol=RELATIVE * peak, err_msg=c.channel_name)
    assert sorted(c.channel_name for c in live.critical_speeds) == sorted(names)
    margin = (OPERATING[0] - run.peak_speed()) / OPERATING[0]     # API 684, below the range (fraction)
    for c in live.critical_speeds:
        assert abs(c.speed / run.peak_speed() - 1.0) < 3e-3, c
        assert abs(c.separation_margin - margin) < 3e-3, c
    assert live.operating_speed == OPERATING[0]

    judged = 0
    for msg in replayed:
        statuses = _probe_statuses(msg)
        if not statuses or any(s.level[0] == STALE for s in statuses.values()):
            continue
        assert sorted(statuses) == sorted(names), sorted(statuses)
        for name, status in statuses.items():
            values = {kv.key: kv.value for kv in status.values}
            assert values["zone"] in "ABCD" and values["zone"], values
            speed = float(values["speed_rpm"]) * RAD_S_PER_RPM
            if not run.W_FROM + 5.0 < speed < run.W_TO:
                continue
            mode = run.MODE[run.PAIRS.index(name[:-2])]
            low, high = _window_envelope_pp(speed, mode)
            overall = float(values["overall_um_pp"])
            assert low * (1.0 - LEVEL_TOLERANCE) <= overall <= high * (1.0 + LEVEL_TOLERANCE), \
                (name, speed, low, high, values)
            judged += 1
    assert judged >= 6, f"only {judged} fresh per-probe statuses during the replay"
    assert order_names[:2] == ["brg1_x/amplitude_1x_um_pp", "brg1_x/phase_1x_deg"]
    assert len(order_names) == 4 * len(names) + 1
