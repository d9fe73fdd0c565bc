"""rig.launch.py under launch_ros, as an apt ROS 2 Jazzy user runs it: two rigs on one domain,
``namespace:=rig_a`` (recording) and ``namespace:=rig_b``.

A goal to /rig_a/run_up ramps rig_a alone: rig_b's speed set-points (kept by their writer, so a
late reader gets them) carry no RAMP; the statuses on /diagnostics name their rig; rig_a's
recording holds rig_a's topics only, read back by ``ersfd-rig info``; Ctrl-C (SIGINT to the
launch's process group) stops both launches and every node.

launch and launch_ros are not on PyPI (docs: ros2-from-pypi), so this runs only where they are
importable and the ersfd_rig package is in the ament index (``colcon build`` and its setup
sourced); elsewhere it is skipped.
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytest.importorskip("launch_ros", reason="launch_ros (with launch) is not installed: apt ROS 2 Jazzy only")
ament = pytest.importorskip("ament_index_python.packages")
try:
    ament.get_package_prefix("ersfd_rig")
except ament.PackageNotFoundError:
    pytest.skip("ersfd_rig is not in the ament index (colcon build, then source its setup)",
                allow_module_level=True)

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
from ersfd_msgs.msg import SpeedSetpoint  # noqa: E402
from ersfd_rig.nodes.run_up_client import RunUpClient  # noqa: E402
from ersfd_rig.ros.qos_profiles import SETPOINT_QOS  # noqa: E402

LAUNCH = textwrap.dedent("""
    import sys
    from launch import LaunchService
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from ament_index_python.packages import get_package_share_directory
    arguments = [a.split(":=", 1) for a in sys.argv[1:]]
    service = LaunchService(argv=sys.argv[1:])
    service.include_launch_description(IncludeLaunchDescription(PythonLaunchDescriptionSource(
        get_package_share_directory("ersfd_rig") + "/launch/rig.launch.py"), launch_arguments=arguments))
    sys.exit(service.run())
""")
UP_TIMEOUT = 90.0     # s (wall): two launches of three or four node processes each, 2 cores
# B: run-up's heap reserves at 20x: blocks of 20 ms wall = 0.4 s = 4000 samples of 6 probe
# channels plus the shaft angle and speed, float64; a window of 50 of them is 12.8 MB: 1.5
# windows for the simulator, 3 for the recorder and 3 for the analysis node with its recent blocks
# for a curve restart, 2^19 samples of 8 rows (tests/ros/test_heap_reserve.py)
HEAP_AT_20X = {"simulator": 19_200_000, "analysis": 38_400_000 + 33_554_432, "recorder": 38_400_000}
STOP_TIMEOUT = 30.0   # s (wall): SIGINT to every node exited


def launch(log_path, *arguments, env=None):
    """``ros2 launch ersfd_rig rig.launch.py ARGUMENTS`` (its LaunchService), in a process group of its own."""
    with open(log_path, "w") as log:
        return subprocess.Popen([sys.executable, "-c", LAUNCH, *arguments], stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True, env=env)


def shared_memory_ports(group: int) -> dict[int, list[str]]:
    """The Fast DDS shared-memory ports (``/dev/shm/fastrtps_port<N>``) each process of the process
    group maps, the launch process itself excepted (launch_ros's own node is not the rig's)."""
    ports = {}
    for pid in (int(p) for p in os.listdir("/proc") if p.isdigit()):
        try:
            if pid == group or os.getpgid(pid) != group:
                continue
            with open(f"/proc/{pid}/maps") as maps:
                ports[pid] = sorted({line.split()[-1] for line in maps if "/dev/shm/fastrtps_port" in line})
        except (ProcessLookupError, FileNotFoundError, PermissionError):
            continue
    return ports


def parameter(node, fqn: str, name: str, timeout: float = 10.0):
    """Parameter ``name`` of node ``fqn`` (``/rig_a/simulator``), from its get_parameters service
    (an rcl_interfaces ParameterValue)."""
    client = node.create_client(GetParameters, f"{fqn}/get_parameters")
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"{fqn}/get_parameters"
        future = client.call_async(GetParameters.Request(names=[name]))
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert future.done(), f"{fqn}: no answer for {name}"
        return future.result().values[0]
    finally:
        node.destroy_client(client)


def stop(process) -> int:
    """Ctrl-C: SIGINT to the launch's process group; its exit code."""
    os.killpg(process.pid, signal.SIGINT)
    try:
        return process.wait(STOP_TIMEOUT)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def test_two_launched_rigs_share_a_domain_and_never_see_each_other(tmp_path):
    output = tmp_path / "rig_a_bag"
    # rig_a as from a shell without the rig's Fast DDS settings: the launch file gives them
    bare = {k: v for k, v in os.environ.items()
            if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS")}
    rig_a = launch(tmp_path / "rig_a.log", "namespace:=rig_a", "real_time_factor:=20.0", "record:=true",
                   f"output:={output}", env=bare)
    rig_b = launch(tmp_path / "rig_b.log", "namespace:=rig_b", "real_time_factor:=20.0")
    try:
        with RunUpClient(namespace="rig_a") as client:
            statuses, b_phases = set(), []
            client.node.create_subscription(
                DiagnosticArray, "/diagnostics",
                lambda m: statuses.update((s.name, s.hardware_id) for s in m.status), 10)
            client.node.create_subscription(SpeedSetpoint, "/rig_b/speed_setpoint",
                                            lambda m: b_phases.append(m.phase), SETPOINT_QOS)
            client.wait_until_ready(timeout=UP_TIMEOUT, recorder=True)
            assert client.run_up(120.0, 121.0, 1.0)
            client.wait_for(client.is_task_complete, UP_TIMEOUT, "rig_a's run-up")
            result = client.get_result()
            assert result.success, result.message
            client.wait_until_caught_up("recorder", timeout=STOP_TIMEOUT)
            # statuses grows in the spin thread: copy it (one C call) before iterating
            client.wait_for(lambda: {"rig_a/analysis", "rig_b/analysis"} <= {n for n, _ in statuses.copy()},
                            STOP_TIMEOUT, "both rigs' analysis statuses")
            time.sleep(1.0)   # rig_b's set-points, had any come, are delivered by now
            names = set(client.node.get_node_names_and_namespaces())
            heaps = {node: parameter(client.node, f"/{rig}/{node}", "heap_reserve").integer_value
                     for rig, node in (("rig_a", "simulator"), ("rig_a", "analysis"), ("rig_a", "recorder"))}
            heap_b = parameter(client.node, "/rig_b/simulator", "heap_reserve").integer_value
            wall_period = parameter(client.node, "/rig_a/simulator", "block_wall_period").double_value
            ports = shared_memory_ports(rig_a.pid)
    finally:
        codes = [stop(rig_a), stop(rig_b)]
    logs = "\n".join(p.read_text() for p in sorted(tmp_path.glob("*.log")))
    assert codes == [0, 0], logs[-3000:]

    assert {("simulator", "/rig_a"), ("recorder", "/rig_a"), ("simulator", "/rig_b")} <= names
    assert SpeedSetpoint.PHASE_RAMP not in b_phases, b_phases
    assert heaps == HEAP_AT_20X and heap_b == HEAP_AT_20X["simulator"], (heaps, heap_b)
    assert wall_period == 0.02   # run-up's blocks of 20 ms wall, which those reserves are sized for
    assert len(ports) >= 4 and not any(ports.values()), ports   # simulator, ramp, analysis, recorder
    assert ("rig_a/simulator", "ersfd_rig/rig_a") in statuses and ("rig_b/simulator", "ersfd_rig/rig_b") in statuses
    assert all(name.startswith(("rig_a/", "rig_b/")) for name, _ in statuses), sorted(statuses)

    info = json.loads(subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "info", str(output), "--json"],
                                     capture_output=True, text=True, check=True, timeout=120).stdout)
    assert info["namespaces"] == ["rig_a"] and info["messages_lost"] == 0 and info["complete"]
    topics = [t["name"] for t in info["topics"]]
    assert "/rig_a/probes" in topics and all(t.startswith("/rig_a/") for t in topics), topics
