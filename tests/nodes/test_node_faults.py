"""Faults of the node set: SIGKILL of each node in turn during a run-up, and a second goal.

``ersfd-rig run-up`` runs as a user runs it (a child process); once the ramp is under way (the
analysis node logs the curve start) one node process is SIGKILLed. The command must name that
node on stderr within 2 s, stop the others, print the partial result (exit code 1) and leave a
recording that ``info`` and ``analyze`` read, ending mid-ramp, with no process left behind. And the command
itself SIGKILLed: its nodes must not outlive it.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from ersfd_rig.ros.launcher import child_environment
from process_tree import live_children as _live_children, process_name as _process_name, running as _running

NODES = ("simulator", "ramp_controller", "analysis", "recorder")
START, END = 100.0, 124.0   # rad/s: the ramp of 12 s simulated outlasts the kill (asserted)
ARGS = ("--from", f"{START:g}", "--to", f"{END:g}", "--rate", "2", "--real-time-factor", "4", "--no-views", "--no-report")
NAMED_WITHIN = 2.0   # s
ORPHANS_GONE_WITHIN = 15.0   # s: SIGTERM's clean shutdown of every node, the recorder closing its file


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "ersfd_rig.cli", *map(str, args)], env=child_environment(),
                          capture_output=True, text=True, timeout=timeout)


def _bag_size(run_dir) -> int:
    """Bytes of the run's MCAP files so far (0 before the recorder opened one)."""
    return sum(f.stat().st_size for f in run_dir.glob("run_up_*/recording/*.mcap"))


def _wait_for_the_ramp(run, run_dir, lines) -> None:
    """Until the ramp is under way (the analysis node logs the curve start) and two more chunks of
    the recording are on disk: the recorder writes whole chunks, so the ramp's first seconds are
    in the file whichever node dies (a recorder killed earlier leaves none)."""
    deadline = time.monotonic() + 150.0
    while True:
        logs = list(run_dir.glob("run_up_*/logs/analysis.log"))
        if logs and "curve starts at" in logs[0].read_text(errors="replace"):
            break
        assert run.poll() is None, f"run-up ended before the ramp: {[l for _, l in lines]}"
        assert time.monotonic() < deadline, "the ramp did not start"
        time.sleep(0.1)
    for _ in range(2):
        size = _bag_size(run_dir)
        while _bag_size(run_dir) <= size:
            assert run.poll() is None, f"run-up ended during the ramp: {[l for _, l in lines]}"
            assert time.monotonic() < deadline, "the recording did not grow"
            time.sleep(0.05)


def _assert_cut_mid_ramp(summary) -> None:
    """The recording holds revolutions of the ramp and ends before its end speed: the kill came
    while the rig was ramping, not before the ramp or after it."""
    assert summary["revolutions"] > 0
    low, high = summary["speed_range_rad_s"]
    assert START < high < END, (low, high)


def _log_tail(run_dir, node: str, lines: int = 40) -> str:
    [log] = run_dir.glob(f"run_up_*/logs/{node}.log")
    return "\n".join(log.read_text(errors="replace").splitlines()[-lines:])


def _node_pid(parent: int, module: str):
    """The command's node process of ``module``: by its process name (a node forked from the command
    is named after its node) or, started as an interpreter of its own, by its command line."""
    for pid, cmd in _live_children(parent):
        if _process_name(pid) == module or f"ersfd_rig.nodes.{module} " in cmd + " ":
            return pid
    return None


@pytest.mark.parametrize("victim", NODES)
def test_a_killed_node_is_named_the_others_stop_and_the_recording_reads(victim, tmp_path):
    run = subprocess.Popen([sys.executable, "-m", "ersfd_rig.cli", "run-up", *ARGS, "--output", str(tmp_path),
                            "--json"], env=child_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    lines = []   # (wall time, stderr line)
    reader = threading.Thread(target=lambda: lines.extend((time.monotonic(), l) for l in run.stderr), daemon=True)
    reader.start()
    try:
        _wait_for_the_ramp(run, tmp_path, lines)
        pid = _node_pid(run.pid, victim)
        assert pid is not None
        os.kill(pid, signal.SIGKILL)
        killed = time.monotonic()
        stdout = run.stdout.read()   # stderr is the reader thread's alone: its lines keep their times
        run.wait(timeout=120)
        reader.join(timeout=5)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    named = [t for t, line in lines if f"node {victim} was killed by signal 9" in line]
    assert named and named[0] - killed < NAMED_WITHIN, [l for _, l in lines]
    assert run.returncode == 1, [l for _, l in lines]
    result = json.loads(stdout)
    assert result["failed_node"] == victim and not result["success"]
    assert victim in result["message"]
    assert result["exit_codes"][victim] == -signal.SIGKILL
    assert not _live_children(run.pid)
    [recording] = result["recording_paths"]
    info = _cli("info", recording, "--json")
    assert info.returncode == 0, info.stderr
    assert json.loads(info.stdout)["complete"]
    analyzed = _cli("analyze", recording, "--json", "--no-rrd", "--no-theory")
    assert analyzed.returncode == 0, analyzed.stderr
    _assert_cut_mid_ramp(json.loads(analyzed.stdout)["summary"])
    assert result["blocks"]["recording"]["blocks_lost"] == 0
    others = {name: code for name, code in result["exit_codes"].items() if name != victim}
    assert all(code == 0 for code in others.values()), result["exit_codes"]


def test_a_second_goal_while_one_runs_is_rejected_with_its_reason(tmp_path):
    from ersfd_rig.ros.launcher import NodeSet, rig_nodes
    from ersfd_rig.nodes.run_up_client import RunUpClient

    specs = rig_nodes(None, [], simulator={"real_time_factor": 2.0, "initial_speed": 100.0,
                                           "required_consumers": ["analysis"]},
                      analysis={"theory_points": 0})
    with NodeSet(specs, tmp_path / "logs") as nodes, RunUpClient("second_goal_check") as client:
        client.wait_until_ready(90.0, check=nodes.check)
        assert client.run_up(100.0, 130.0, 1.0, check=nodes.check)
        assert not client.run_up(100.0, 120.0, 1.0, check=nodes.check)
        assert client.rejection == "another run-up is running"
        assert not client.is_task_complete()     # the first run-up goes on
        client.cancel()
        client.wait_for(client.is_task_complete, 30.0, "the cancelled run-up", nodes.check)


def test_the_nodes_of_a_killed_command_stop_and_leave_a_whole_recording(tmp_path):
    """SIGKILL of ``run-up`` itself (an OOM kill, a crash): nothing can stop its nodes in order, and
    they run in their own sessions, so each must end on its own when its parent goes, the recorder
    closing its file; left running they would go on publishing on the domain."""
    run = subprocess.Popen([sys.executable, "-m", "ersfd_rig.cli", "run-up", *ARGS, "--output", str(tmp_path),
                            "--json"], env=child_environment(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    lines, nodes = [], {}
    reader = threading.Thread(target=lambda: lines.extend((time.monotonic(), l) for l in run.stderr), daemon=True)
    reader.start()
    try:
        _wait_for_the_ramp(run, tmp_path, lines)
        nodes = {_node_pid(run.pid, name): name for name in NODES}
        assert None not in nodes, nodes
        run.kill()
        run.wait()
        deadline = time.monotonic() + ORPHANS_GONE_WITHIN
        while (left := [name for pid, name in nodes.items() if _running(pid)]) and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:   # nothing left to disturb the tests after this one
        run.kill()
        stuck = {pid: name for pid, name in nodes.items() if _running(pid)}
        for pid in stuck:
            os.kill(pid, signal.SIGABRT)   # faulthandler writes the node's Python stacks to its log
        time.sleep(1.0 if stuck else 0.0)
        for pid in stuck:
            if _running(pid):
                os.kill(pid, signal.SIGKILL)
    logs = {name: _log_tail(tmp_path, name) for name in stuck.values()}
    assert not left, f"still running {ORPHANS_GONE_WITHIN} s after the command was killed: {logs}"
    [bag] = tmp_path.glob("run_up_*/recording")
    info = _cli("info", bag, "--json")
    assert info.returncode == 0, info.stderr
    info = json.loads(info.stdout)
    assert info["complete"], info
    analyzed = _cli("analyze", bag, "--json", "--no-rrd", "--no-theory")
    assert analyzed.returncode == 0, analyzed.stderr
    _assert_cut_mid_ramp(json.loads(analyzed.stdout)["summary"])
