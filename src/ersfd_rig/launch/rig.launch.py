"""Launch the rig's node set with an apt install of ROS 2 Jazzy (``ros2 launch ersfd_rig rig.launch.py``).

Starts simulator, ramp_controller and analysis (and, with ``record:=true``, the recorder) with
the same parameters ``ersfd-rig run-up`` gives them; then send a goal, e.g.

    ros2 action send_goal /run_up ersfd_msgs/action/RunUp \
        "{start_speed: 61.5, end_speed: 184.4, ramp_rate: 1.0}" --feedback

Arguments: rig_file ('' = the shipped Table 1 rig), damper_type ('' | ersfd | sfd),
real_time_factor (default 10), record (default false), output (recorder output), namespace
('' = none).

``namespace:=rig_a`` puts the rig where ``run-up --namespace rig_a`` puts it: every node under
/rig_a, its simulated clock on /rig_a/clock (each rig's simulator keeps its own time), its
/diagnostics statuses named rig_a/... (``ersfd_rig.recording.rig_namespace``); the goal then
goes to /rig_a/run_up. Several rigs share a ROS_DOMAIN_ID by launching this once per namespace.
As with ``run-up``, the simulator waits for the analysis node (and the recorder, when
recording) so that no block is lost at any real-time factor, and the nodes take the rig's Fast
DDS settings (``ersfd_rig.ros.launcher.dds_environment``: UDP, and under localhost discovery no
shared-memory port), unless the environment sets its own. The simulator, the analysis node and
the recorder get the heap reserves ``run-up`` gives them for the real_time_factor (``heap_reserve``,
``ersfd_rig.commands.run_up.heap_reserves``: flat memory over long runs at max pace).
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch_ros.actions import Node

from ersfd_rig.commands.run_up import BLOCK_WALL_PERIOD, heap_reserves
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.recording import rig_namespace
from ersfd_rig.ros.launcher import dds_environment


def real_time_factor(text: str) -> float:
    """The ``real_time_factor`` argument as a float (the simulator checks its range)."""
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"real_time_factor = {text!r}; must be a number of simulated s per wall s "
                         "(0 = as fast as the consumers allow)") from None


def flag(name: str, text: str) -> bool:
    """A true/false argument as launch's conditions read one (true, false, 1, 0; any case)."""
    value = text.strip().lower()
    if value not in ("true", "false", "1", "0"):
        raise ValueError(f"{name} = {text!r}; must be true or false")
    return value in ("true", "1")


def rig_nodes(context):
    """The node set for the arguments as given (the namespace checked as ``run-up`` checks it)."""
    arg = {name: context.launch_configurations[name] for name in
           ("rig_file", "damper_type", "real_time_factor", "record", "output", "namespace")}
    namespace = rig_namespace.check_namespace(arg["namespace"])
    record = flag("record", arg["record"])
    where = {"ros_arguments": rig_namespace.ros_arguments(namespace) or None,   # as run-up's nodes get them,
             "additional_env": dds_environment(os.environ)}                     # with their Fast DDS settings
    rig = {"rig_file": arg["rig_file"], "damper_type": arg["damper_type"]}
    factor = real_time_factor(arg["real_time_factor"])
    params = load_parameters(arg["rig_file"] or None,
                             {"damper.type": arg["damper_type"]} if arg["damper_type"] else None)
    simulator = {"real_time_factor": factor, "block_wall_period": BLOCK_WALL_PERIOD,   # run-up's blocks
                 "required_consumers": ["analysis"] + (["recorder"] if record else [])}
    heap = heap_reserves(params, factor, simulator)   # the blocks in flight, as run-up sizes them
    simulator["heap_reserve"] = heap["simulator"]
    nodes = [Node(package="ersfd_rig", executable="simulator", name="simulator", output="screen",
                  parameters=[rig, simulator], **where),
             Node(package="ersfd_rig", executable="ramp_controller", name="ramp_controller", output="screen",
                  parameters=[{"use_sim_time": True}], **where),
             Node(package="ersfd_rig", executable="analysis", name="analysis", output="screen",
                  parameters=[rig, {"heap_reserve": heap["analysis"]}], **where)]
    if record:
        nodes.append(Node(package="ersfd_rig", executable="recorder", name="recorder", output="screen",
                          parameters=[{"output": arg["output"], "heap_reserve": heap["recorder"]}], **where))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("rig_file", default_value="", description="rig parameter YAML ('' = Table 1)"),
        DeclareLaunchArgument("damper_type", default_value="", description="'' (as the rig file), ersfd or sfd"),
        DeclareLaunchArgument("real_time_factor", default_value="10.0",
                              description="simulated s per wall s (0 = as fast as the consumers allow)"),
        DeclareLaunchArgument("record", default_value="false", description="start the MCAP recorder"),
        DeclareLaunchArgument("output", default_value="recordings/rig", description="recorder output"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="the rig's ROS namespace ('' = none): its topics, action and "
                                          "services under /NAME/, its clock on /NAME/clock"),
        OpaqueFunction(function=rig_nodes),
    ])
