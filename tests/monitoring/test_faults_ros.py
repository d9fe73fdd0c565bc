"""Faults over ROS: a real run-up with every kind of fault injected by `run-up --fault`, the
analysis surviving all of them, each recorded as an event in the MCAP and shown by the offline
analysis and the report; a stuck probe goes to ERROR on /diagnostics and a keyphasor loss pauses
the curve and says why. And the simulator's inject_fault service."""
import json
from pathlib import Path

import numpy as np
import pytest

from diagnostic_msgs.msg import DiagnosticArray
from ersfd_msgs.msg import FaultEvent
from ersfd_msgs.srv import InjectFault
from ersfd_rig.commands.run_up import RunUpOptions, execute
from ersfd_rig.ros.launcher import NodeSet, rig_nodes
from ersfd_rig.ros.qos_profiles import EVENT_QOS, STATE_QOS
from ersfd_rig.recording import BagReader
from ersfd_rig.views.report import run_up_text, summary_text
from ros_harness import wait_until

W_START, W_END, RATE = 110.0, 131.0, 1.0     # rad/s, rad/s^2: through w1 = 122.9 rad/s and the last fault at 128
KEYPHASOR_AT, KEYPHASOR_FOR = 6.0, 3.0       # s after the ramp begins: 116 .. 119 rad/s
FAULTS = ["oil_loss:duration=1@time=1",
          "probe:channel=support3_y,mode=stuck@time=2",
          f"keyphasor_loss:duration={KEYPHASOR_FOR:g}@time={KEYPHASOR_AT:g}",
          "rub:clearance=2.0e-4@speed=121",
          "blade_loss:delta=1e-3,angle=45@speed=128"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from ros_harness import RosHarness

    ros = RosHarness()
    try:
        node = ros.node("fault_watcher")
        diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
        report = execute(RunUpOptions(start=W_START, end=W_END, rate=RATE, real_time_factor=5.0,
                                      output=str(tmp_path_factory.mktemp("faults")), faults=FAULTS,
                                      views=True, report=True))
        statuses = [s for m in diagnostics.messages for s in m.status]
    finally:
        ros.close()
    return report, statuses


def test_the_run_completes_with_every_node_alive(run):
    report, _ = run
    assert report.success, report.message
    assert set(report.exit_codes.values()) == {0}, report.exit_codes
    assert report.report_path and report.views_path


def recorded_blocks_between(recording, t_begin: float, t_end: float) -> int:
    """Probe blocks in ``recording`` whose first sample's stamp (s, sim time) is in [t_begin, t_end)."""
    reader = BagReader(recording)
    [topic] = [t for t, info in reader.topics.items() if info.type == "ersfd_msgs/msg/ProbeBlock"]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in reader.decoded([topic])])
    return int(np.count_nonzero((stamps >= t_begin - 1e-9) & (stamps < t_end - 1e-9)))


def test_every_fault_is_an_event_in_the_recording_at_its_trigger(run):
    """The report's summary.json is the offline analysis of the run's MCAP (ersfd-rig report)."""
    report, _ = run
    summary = json.loads((Path(report.report_path).parent / "summary.json").read_text())
    events = summary["faults"]
    began = {e["kind"]: e for e in events if e["active"]}
    assert set(began) == {"oil_loss", "probe", "keyphasor_loss", "rub", "blade_loss"}
    block = 0.02 * (1 + 1e-9)   # s: a fault takes effect before the block in which its trigger is met
    # time triggers count from the ramp's set-point: their spacing is exact to a block, and the
    # speed then is the ramp's, less its start delay: the set-point is stamped on the controller's
    # sim time (/clock steps of 0.1 s) and reaches the simulator some wall ms later (x5 at this rate)
    assert began["probe"]["t_s"] - began["oil_loss"]["t_s"] == pytest.approx(1.0, abs=block)
    assert began["keyphasor_loss"]["t_s"] - began["oil_loss"]["t_s"] == pytest.approx(KEYPHASOR_AT - 1.0, abs=block)
    assert began["oil_loss"]["speed_rad_s"] == pytest.approx(W_START + RATE * 1.0, abs=RATE * 0.3)
    assert began["rub"]["speed_rad_s"] == pytest.approx(121.0, abs=RATE * block)
    assert began["blade_loss"]["speed_rad_s"] == pytest.approx(128.0, abs=RATE * block)
    [ended] = [e for e in events if not e["active"]]
    assert ended["kind"] == "keyphasor_loss"
    assert ended["t_s"] - began["keyphasor_loss"]["t_s"] == pytest.approx(KEYPHASOR_FOR, abs=block)
    # the probe blocks the recording holds inside the loss window (block lengths follow the pace)
    window = recorded_blocks_between(report.recording_paths[0], began["keyphasor_loss"]["t_s"], ended["t_s"])
    assert window > 0 and summary["keyphasor_lost_blocks"] == pytest.approx(window, abs=1)
    text = summary_text(summary)
    assert "fault at" in text and "blade loss: unbalance 0.001 kg m added at 45 deg" in text
    assert "keyphasor lost for" in text
    assert "probe fault: support3_y stuck" in Path(report.report_path).read_text()


def test_run_up_prints_the_faults_the_report_lists(run):
    """One summary of a run: the run-up's own text (from the fault events it heard live) lists
    the faults with the times and speeds the report read from the recording."""
    report, _ = run
    summary = json.loads((Path(report.report_path).parent / "summary.json").read_text())
    key = lambda e: (e["t_s"], e["kind"], e["active"])
    assert sorted(report.summary["faults"], key=key) == sorted(summary["faults"], key=key)
    assert len(report.summary["faults"]) == len(FAULTS) + 1   # and the keyphasor loss's end
    lines = lambda text: sorted(l for l in text.splitlines() if l.startswith("fault"))
    assert lines(run_up_text(report)) == lines(summary_text(summary))
    assert report.summary["keyphasor_lost_blocks"] == pytest.approx(summary["keyphasor_lost_blocks"], abs=1)


def test_keyphasor_loss_pauses_the_curve_and_says_why(run):
    report, statuses = run
    speeds = np.asarray(report.curve["speeds"])
    lost_from, lost_to = W_START + RATE * KEYPHASOR_AT, W_START + RATE * (KEYPHASOR_AT + KEYPHASOR_FOR)
    assert not np.any((speeds > lost_from + 0.2) & (speeds < lost_to - 0.2)), "curve points while the keyphasor was lost"
    assert np.any(speeds > lost_to + 1.0), "the curve goes on once the keyphasor is back"
    analysis = [s for s in statuses if s.name == "analysis"]
    assert any("keyphasor lost: 1X curve paused" in s.message and s.level[0] == 1 for s in analysis)


def test_a_stuck_probe_goes_to_error(run):
    _, statuses = run
    stuck = [s for s in statuses if s.name == "probe support3_y"]
    assert any(s.level[0] == 2 and "probe stuck" in s.message for s in stuck), [s.message for s in stuck][-3:]
    assert not any(s.level[0] == 2 and "probe" in s.message and "not OK" in s.message
                   for s in statuses if s.name == "probe support3_x")


def test_inject_fault_service_accepts_refuses_and_publishes_the_event(ros, tmp_path):
    nodes = NodeSet(rig_nodes(None, [], simulator={"real_time_factor": 2.0, "initial_speed": 60.0})[:1], tmp_path)
    nodes.start()
    try:
        node = ros.node("fault_client")
        events = ros.collect("fault_events", FaultEvent, qos=EVENT_QOS, node=node)
        client = node.create_client(InjectFault, "inject_fault")
        assert client.wait_for_service(timeout_sec=60.0)
        bad = ros.wait_future(client.call_async(InjectFault.Request(spec="rub:clearance=-1")), 10.0)
        assert not bad.accepted and "clearance = '-1' m; allowed: a number in [0, 0.1] m" in bad.message
        good = ros.wait_future(client.call_async(InjectFault.Request(spec="blade_loss:delta=1e-3,angle=30")), 10.0)
        assert good.accepted and "now" in good.message
        [event] = events.wait(1, 20.0)
        assert (event.kind, event.active) == ("blade_loss", True) and event.speed == pytest.approx(60.0, rel=1e-6)
        nodes.check()
    finally:
        nodes.stop()
