"""``ersfd-rig fleet`` on rig hosts (its default layout), end to end on this session's domain.

A fleet of three rigs (one in a nested namespace) with a fault on one: while it runs, the ROS
graph must show each rig's own simulator and analysis node under its namespace, and the
command's processes must be two rig hosts, not a pair per rig (the truth: /proc's process tree
and the graph, seen by this test). The ground-truth log must hold exactly the fault events the
faulted rig published (heard by this test's own subscribers) and none for the others. Then a
host killed mid-run: the command fails naming it and the rigs it hosted, and stops the rest.
"""
import contextlib
import json
import os
import signal
import subprocess
import sys

import yaml

from ersfd_msgs.msg import FaultEvent
from ersfd_rig.fleet.ground_truth import read_events
from ersfd_rig.ros.launcher import child_environment
from ersfd_rig.ros.qos_profiles import EVENT_QOS
from process_tree import live_children, process_name, running
from ros_harness import RosHarness, wait_until

RIGS = ("ra", "rb", "site/rc")
FAULT = {"at": 2.0, "fault": "blade_loss:delta=2e-3,angle=90"}
DURATION = 6.0          # s simulated
PACE = 3.0              # simulated s per wall s
UP_TIMEOUT = 120.0      # s wall: two hosts' imports and discovery on 2 shared cores
COMMAND_TIMEOUT = 150.0  # s wall: start-up, the run, the stop
STOP_TIMEOUT = 30.0     # s wall: SIGINT grace (10 s) and SIGTERM/SIGKILL (3 + 3 s) with a margin
STAMP_TOLERANCE = 1e-9  # s: the log's time is the message's stamp


def fleet_command(*args):
    return [sys.executable, "-m", "ersfd_rig.cli", "fleet", *map(str, args), "--json"]


@contextlib.contextmanager
def fleet_process(harness, *args):
    """The fleet command running with ``args``; killed if the test leaves it running, and the
    test's ``harness`` closed."""
    proc = subprocess.Popen(fleet_command(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=child_environment())
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        harness.close()


def hosts_of(pid):
    """The command's rig-host processes: {kind: pid}, by their process names (a host forked from
    the command is named ``<kind>_host``, fleet_launch's name for it) or, started as interpreters
    of their own, their command lines; and every process the command started."""
    children = live_children(pid)
    hosts = {}
    for child, cmd in children:
        name = process_name(child) or ""
        if name.endswith("_host"):
            hosts[name[:-len("_host")]] = child
        elif "ersfd_rig.nodes.rig_host" in cmd:
            hosts[cmd.split("--node ")[1].split()[0]] = child
    return hosts, children


def graph(node):
    return sorted((ns, name) for name, ns in node.get_node_names_and_namespaces() if name in ("simulator", "analysis"))


def test_three_rigs_run_on_two_hosts_and_the_log_holds_what_they_published(tmp_path):
    path = tmp_path / "FLEET.yaml"
    path.write_text(yaml.safe_dump({"seed": 5, "rigs": [{"name": "ra"}, {"name": "rb", "faults": [FAULT]},
                                                         {"name": "site/rc"}]}))
    harness = RosHarness()
    node = harness.node("host_watcher")
    faults = {rig: harness.collect(f"/{rig}/fault_events", FaultEvent, EVENT_QOS) for rig in RIGS}
    with fleet_process(harness, path, "--duration", DURATION, "--real-time-factor", PACE,
                       "--output", tmp_path / "out") as proc:
        expected = sorted((f"/{rig}", kind) for rig in RIGS for kind in ("analysis", "simulator"))
        wait_until(lambda: graph(node) == expected, UP_TIMEOUT, "every rig's simulator and analysis node")
        hosts, children = hosts_of(proc.pid)
        out, err = proc.communicate(timeout=COMMAND_TIMEOUT)
    assert proc.returncode == 0, err[-3000:]
    assert sorted(hosts) == ["analysis", "simulator"]
    assert len(children) == 2, children   # 2 processes for 3 rigs, not 6
    result = json.loads(out)
    assert result["layout"] == "hosts"
    assert [r["name"] for r in result["rigs"]] == list(RIGS)
    for rig in result["rigs"]:
        assert rig["blocks_lost"] == 0 and rig["blocks_received"] > 0 and rig["sim_time"] >= DURATION, rig
        assert 0.0 < rig["start_time"] < UP_TIMEOUT
    events = read_events(result["ground_truth"])
    published = {rig: list(c.messages) for rig, c in faults.items()}
    assert [(m.kind, m.active) for m in published["rb"]] == [("blade_loss", True)]
    assert published["ra"] == [] and published["site/rc"] == []
    logged = [e for e in events if e.event == "fault"]
    assert [(e.rig, e.values["spec"]) for e in logged] == [("rb", published["rb"][0].spec)]
    stamp = published["rb"][0].header.stamp
    assert abs(logged[0].time - (stamp.sec + stamp.nanosec * 1e-9)) <= STAMP_TOLERANCE
    assert logged[0].time >= FAULT["at"]
    assert [r["faults"] for r in result["rigs"]] == [0, 1, 0]
    statuses = {e.values["status"] for e in events if e.event == "diagnostics"}
    for rig in RIGS:
        assert {f"{rig}/simulator", f"{rig}/analysis"} <= statuses, (rig, sorted(statuses))


def test_a_dying_host_is_named_with_its_rigs_and_the_rest_stopped(tmp_path):
    harness = RosHarness()
    node = harness.node("host_killer")
    with fleet_process(harness, "--rigs", 2, "--duration", 600, "--output", tmp_path) as proc:
        expected = [("/rig00", "analysis"), ("/rig00", "simulator"), ("/rig01", "analysis"), ("/rig01", "simulator")]
        wait_until(lambda: graph(node) == expected, UP_TIMEOUT, "both rigs' nodes")
        hosts, _ = hosts_of(proc.pid)
        os.kill(hosts["simulator"], signal.SIGKILL)
        out, err = proc.communicate(timeout=STOP_TIMEOUT)
    assert proc.returncode != 0 and out == ""
    assert "simulator_host was killed by signal 9" in err, err[-3000:]
    assert "the simulator host of rigs rig00, rig01" in err, err[-3000:]
    assert not running(hosts["analysis"])
