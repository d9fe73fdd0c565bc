"""``ersfd-rig fleet`` end to end on this session's domain: two rigs, faults scheduled on one,
wear steps on the other.

The truth is what the rigs published, heard by this test's own subscribers (started before the
command): each rig's ``fault_events`` and the /diagnostics statuses. The command's ground-truth
log must hold exactly those fault events (as ``fault`` lines, wear steps as ``wear`` lines)
under the rig that published them (same kind, spec,
active flag, and the simulated time of the message's stamp to 1 ns), and for every status the
levels it logged must be the level changes this test saw, in order (see :func:`agree` for where
the two may differ: the edges of their listening). No event may sit under
a rig other than the one whose namespace or status name it came from.

Then ``--part K/N``: two fleet processes on the one domain, each running its part of the same
fleet: the rigs of both parts publish on /diagnostics, and each rig's simulator runs once in the
graph.
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from diagnostic_msgs.msg import DiagnosticArray
from ersfd_msgs.msg import FaultEvent
from ersfd_rig.fleet.ground_truth import read_events
from ersfd_rig.ros.launcher import child_environment
from ersfd_rig.ros.qos_profiles import EVENT_QOS, STATE_QOS
from ros_harness import RosHarness, wait_until

DURATION = 10.0         # s simulated
PACE = 4.0              # simulated s per wall s
FAULTS = [{"at": 2.0, "fault": "blade_loss:delta=2e-3,angle=90"}, {"at": 3.0, "fault": "keyphasor_loss:duration=6"}]
PUBLISHED = [("blade_loss", True), ("keyphasor_loss", True), ("keyphasor_loss", False)]   # a timed fault ends
# 6 s simulated = 1.5 s wall at PACE: at least one of the analysis node's 1 s (wall) diagnostics while it lasts
WEAR = {"unbalance_growth": {"rate": 1e-5}, "update_interval": 3.0}   # kg m/s: ra's wear steps at 3, 6, 9 s
COMMAND_TIMEOUT = 150.0  # s wall: start-up of 4 node processes on 2 shared cores, the run, the stop
STAMP_TOLERANCE = 1e-9   # s: the log's time is the message's stamp
SPLIT = 0.5              # s of log time (wall) per recording file: DURATION / PACE = 2.5 s wall, about 5 files


def fleet_command(*args):
    return [sys.executable, "-m", "ersfd_rig.cli", "fleet", *map(str, args), "--json"]


def run_json(command):
    done = subprocess.run(command, capture_output=True, text=True, timeout=COMMAND_TIMEOUT, env=child_environment())
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def levels_by_status(arrays):
    """Per status name, its sequence of levels with repeats dropped (the changes)."""
    seen = {}
    for msg in arrays:
        for status in msg.status:
            levels = seen.setdefault(status.name, [])
            level = status.level[0]
            if not levels or levels[-1] != level:
                levels.append(level)
    return seen


def agree(logged, heard):
    """The two level sequences of one status tell the same story where both listened: a
    subscriber discovers a new publisher some time after it starts (under load either one may
    be the later), missing at most the status's first level, and this test listens on after the
    command stopped, so ``heard`` may go on after ``logged``."""
    return any(len(a) > i and a[i:] == b[:len(a) - i] for a, b in ((logged, heard), (heard, logged)) for i in (0, 1))


@pytest.fixture(scope="module")
def fleet_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fleet")
    fleet = {"seed": 3, "profiles": {"run": [{"ramp": {"to": 100.0, "duration": 2.0}}, {"hold": {"duration": 60.0}}]},
             "profile": "run", "rigs": [{"name": "ra", "wear": WEAR}, {"name": "rb", "faults": FAULTS}]}
    path = tmp / "FLEET.yaml"
    path.write_text(yaml.safe_dump(fleet))
    harness = RosHarness()
    try:
        diagnostics = harness.collect("/diagnostics", DiagnosticArray, STATE_QOS)
        faults = {rig: harness.collect(f"/{rig}/fault_events", FaultEvent, EVENT_QOS) for rig in ("ra", "rb")}
        result = run_json(fleet_command(path, "--duration", DURATION, "--real-time-factor", PACE,
                                        "--record", "--max-bag-duration", SPLIT, "--output", tmp / "out"))
        time.sleep(0.5)
        yield result, read_events(result["ground_truth"]), list(diagnostics.messages), \
            {rig: list(c.messages) for rig, c in faults.items()}
    finally:
        harness.close()


def test_result_names_each_rig_with_no_block_lost(fleet_run):
    result, events, _, _ = fleet_run
    assert [r["name"] for r in result["rigs"]] == ["ra", "rb"]
    for rig in result["rigs"]:
        assert rig["blocks_lost"] == 0
        assert rig["blocks_received"] > 0
        assert rig["first_block_time"] > 0.0, rig   # its analysis took a block, after the launch
        assert 0.0 < rig["real_time_factor"] <= PACE * 1.1, rig   # the simulator caps the pace
        assert rig["sim_time"] >= DURATION
    stops = [e for e in events if e.event == "stop"]
    assert sorted(e.rig for e in stops) == ["ra", "rb"]


def test_each_rig_s_recording_is_its_own_split_bag_read_whole(fleet_run):
    """``--record --max-bag-duration``: per rig a rosbag2 bag of several files (metadata.yaml lists
    them), holding only that rig's topics, whose probe blocks read as one run from sequence 0 with
    none missing."""
    from ersfd_rig.commands.run_up import recorded_blocks
    from ersfd_rig.recording import BagReader

    result, _, _, _ = fleet_run
    for rig in ("ra", "rb"):
        bag = Path(result["output"]) / "recordings" / rig
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert len(info["relative_file_paths"]) >= 3, info["relative_file_paths"]
        assert sorted(info["relative_file_paths"]) == sorted(p.name for p in bag.glob("*.mcap"))
        assert all(topic.startswith(f"/{rig}/") for topic in BagReader(bag).topics), rig
        blocks = recorded_blocks(str(bag))
        assert blocks["first_sequence"] == 0 and blocks["blocks_lost"] == 0 and blocks["corrupt_chunks"] == 0, blocks
        assert blocks["probe_blocks"] == blocks["last_sequence"] + 1


def test_logged_faults_are_the_published_ones_under_their_rig(fleet_run):
    _, events, _, published = fleet_run
    assert [(m.kind, m.active) for m in published["rb"]] == PUBLISHED
    assert {m.kind for m in published["ra"]} == {"wear"} and len(published["ra"]) >= 3
    for rig in ("ra", "rb"):
        faults = [m for m in published[rig] if m.kind != "wear"]
        logged = [e for e in events if e.event == "fault" and e.rig == rig]
        assert [(e.values["kind"], e.values["spec"], e.values["active"]) for e in logged] == \
            [(m.kind, m.spec, m.active) for m in faults]
        wear = [m for m in published[rig] if m.kind == "wear"]
        logged_wear = [e for e in events if e.event == "wear" and e.rig == rig]
        assert [e.values["spec"] for e in logged_wear] == [m.spec for m in wear]
        for e, m in zip(logged + logged_wear, faults + wear):
            assert abs(e.time - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)) <= STAMP_TOLERANCE
    for e in (e for e in events if e.event == "wear"):   # the parameters the step set, as planned
        assert e.values["unbalance.delta"] == pytest.approx(float(e.values["spec"].split("delta=")[1].split(",")[0]))
    acted = [e.time for e in events if e.event == "fault" and e.values["active"]]
    assert all(f["at"] <= t for f, t in zip(FAULTS, acted))   # a fault acts when sent, never before its time


def test_logged_diagnostics_transitions_are_the_published_ones(fleet_run):
    _, events, arrays, _ = fleet_run
    heard = levels_by_status(arrays)
    logged = {}
    for e in (e for e in events if e.event == "diagnostics"):
        assert e.values["status"].startswith(e.rig + "/"), e
        assert e.values["hardware_id"] == f"ersfd_rig/{e.rig}"
        logged.setdefault(e.values["status"], []).append(e.values["level"])
    for rig in ("ra", "rb"):
        for status in ("simulator", "damper", "analysis"):
            assert f"{rig}/{status}" in logged, f"no {rig}/{status} transition logged"
    for status, levels in logged.items():
        assert agree(levels, heard[status]), (status, levels, heard[status])
    assert max(logged["rb/analysis"]) > 0, "the keyphasor loss did not reach rb's analysis status"
    assert max(logged["ra/analysis"]) == 0   # ra's keyphasor never went


def test_profile_and_stop_events_are_in_simulated_time(fleet_run):
    _, events, _, _ = fleet_run
    for rig in ("ra", "rb"):
        mine = [e for e in events if e.rig == rig and e.event != "diagnostics"]   # heard from the nodes start
        start = mine[0]
        assert start.event == "start" and start.time >= 0.0
        ramp = next(e for e in mine if e.event == "ramp")
        hold = next(e for e in mine if e.event == "hold")
        # the timeline begins at the take-over (however late the rig came up): the profile's
        # ramp at once, and its hold 2 s later, so the 2 s ramp to 100 rad/s runs whole
        assert ramp.time == start.time
        assert 2.0 <= hold.time - ramp.time < 3.0
        assert ramp.values["to"] == 100.0


def test_two_parts_on_one_domain_run_every_rig_once(tmp_path):
    harness = RosHarness()
    node = harness.node("part_watcher")
    try:
        diagnostics = harness.collect("/diagnostics", DiagnosticArray, STATE_QOS)
        procs = [subprocess.Popen(fleet_command("--rigs", 2, "--duration", 2.0, "--real-time-factor", 2.0,
                                                "--part", f"{k}/2", "--output", tmp_path / f"host{k}"),
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_environment())
                 for k in (1, 2)]
        simulators = []

        def both_up():
            names = node.get_node_names_and_namespaces()
            simulators[:] = sorted(ns for name, ns in names if name == "simulator")
            return len(simulators) >= 2

        wait_until(both_up, 90.0, "both parts' simulators")
        outputs = [p.communicate(timeout=COMMAND_TIMEOUT) for p in procs]
        for p, (out, err) in zip(procs, outputs):
            assert p.returncode == 0, err[-3000:]
        results = [json.loads(out) for out, _ in outputs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
        harness.close()
    assert simulators == ["/rig00", "/rig01"]
    assert [[r["name"] for r in res["rigs"]] for res in results] == [["rig00"], ["rig01"]]
    heard = {s.name.split("/")[0] for msg in diagnostics.messages for s in msg.status}
    assert {"rig00", "rig01"} <= heard
    for k, res in zip((1, 2), results):
        assert {e.rig for e in read_events(res["ground_truth"])} == {f"rig0{k - 1}"}
