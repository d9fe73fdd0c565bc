"""Back-pressure over real DDS: a slow extra subscriber does not slow the rig.

The simulator runs as fast as its one required consumer (the analysis node) allows, beside a
monitoring process that takes 50 ms per probe block with a reliable keep_last 10 subscription.
Had the simulator waited for it, it could have published at most what the monitor took plus the
queues in between (its 10, the writer's 1000, the window of 50); it publishes far more, the
analysis node loses nothing, and only the monitor misses blocks. The rig runs until that is
decided: until the monitor has taken a block (its subscription may match the simulator only after
the simulator's first thousand blocks) and the simulator has published more than the monitor
could take at its fastest.
"""
import json
import sys
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray

from ersfd_rig.ros.launcher import NodeSet, NodeSpec, child_environment
from ersfd_msgs.msg import SpeedSetpoint
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, STATE_QOS
from ros_harness import analysis_status, wait_until

HERE = Path(__file__).resolve().parent
QUEUES = 10 + 1000 + 50
TAKE_TIME = 0.05    # s (wall) the monitor spends per block: it takes at most 1 / TAKE_TIME blocks/s
AFTER = 10.0        # s (wall) the monitor may still take blocks once the test has its figures
MONITOR_GUARD = 150.0   # s: the monitor stops on its own only if the test hangs before telling it


def simulator_status(msg):
    for status in msg.status:
        if status.name == "simulator":
            return {kv.key: kv.value for kv in status.values}
    return None


def test_a_slow_subscriber_does_not_slow_the_rig(ros, tmp_path):
    import subprocess

    node = ros.node("back_pressure_check")
    diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
    # a ramp from the first block on: the analysis node counts every block from there
    setpoints = node.create_publisher(SpeedSetpoint, "speed_setpoint", LATCHED_QOS)
    setpoints.publish(SpeedSetpoint(speed=200.0, acceleration=2.0, phase=SpeedSetpoint.PHASE_RAMP))
    out = tmp_path / "monitor.json"
    first_taken = tmp_path / "monitor.json.first"
    monitor = subprocess.Popen([sys.executable, str(HERE / "_slow_subscriber.py"), str(MONITOR_GUARD), str(out),
                                str(TAKE_TIME)],
                               env=child_environment(), stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    started = time.monotonic()
    try:
        assert monitor.stdout.readline().strip() == "ready"
        specs = [NodeSpec("simulator", "simulator", {"real_time_factor": 0.0, "initial_speed": 50.0,
                                                          "required_consumers": ["analysis"]}),
                 NodeSpec("analysis", "analysis", {"theory_points": 0})]
        with NodeSet(specs, tmp_path / "logs") as nodes:
            def decided():
                """The monitor has taken a block, the simulator has published more than the monitor can
                take in all its life (its rate bound from its start to AFTER s from now) plus the
                queues, and the analysis node has received more than the queues hold."""
                nodes.check()
                sims = [s for s in map(simulator_status, list(diagnostics.messages)) if s]
                analyses = [s for s in map(analysis_status, list(diagnostics.messages)) if s]
                most_taken = (time.monotonic() - started + AFTER) / TAKE_TIME
                return (sims and analyses and int(sims[-1]["blocks_published"]) > most_taken + QUEUES
                        and int(analyses[-1]["blocks_received"]) > QUEUES and first_taken.exists())
            wait_until(decided, 90.0, "the simulator running ahead of the slow monitor", poll=0.1)
            sim = [s for s in map(simulator_status, list(diagnostics.messages)) if s][-1]
            analysis = [s for s in map(analysis_status, list(diagnostics.messages)) if s][-1]
        monitor.stdin.close()   # the simulator is gone: the monitor takes what is left in its queue
        monitor.wait(timeout=60)
    finally:
        if monitor.poll() is None:
            monitor.kill()
            monitor.wait()
    taken = json.loads(out.read_text())["sequences"]
    published = int(sim["blocks_published"])
    assert published > len(taken) + QUEUES, (published, len(taken))
    assert set(k for k in sim if k.startswith("waited_s.")) == {"waited_s.analysis"}
    assert analysis["blocks_lost"] == "0" and int(analysis["blocks_received"]) > QUEUES
    assert len(taken) < max(taken) + 1     # the monitor alone missed blocks
