"""ersfd_msgs over real DDS: a ProbeBlock crosses a process boundary, and a RunUp goal sent
to a small in-test action server returns feedback and a result."""
import subprocess
import sys
import textwrap
import time

from rclpy.action import ActionServer

from ersfd_msgs.action import RunUp
from ersfd_msgs.msg import CriticalSpeed, ProbeBlock
from ersfd_rig.nodes.action_client import ThreadSafeActionClient

TOPIC = 'test_probe_blocks'
N = 5  # samples per channel

PUBLISHER = textwrap.dedent(f"""
    import sys, time
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from ersfd_msgs.msg import ProbeBlock
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # SIGTERM ends the process
    node = rclpy.create_node('probe_block_publisher')
    pub = node.create_publisher(ProbeBlock, '{TOPIC}', 10)
    deadline = time.monotonic() + float(sys.argv[1])
    seq = 0
    while time.monotonic() < deadline:
        pub.publish(ProbeBlock(
            sequence=seq, sample_rate=2000.0, samples_per_channel={N},
            station_names=['disk', 'damper'], channel_names=['disk_x', 'damper_y'],
            axial_positions=[0.0, 0.12], orientations=[0.0, 1.5707963267948966],
            sensitivities=[7870.0, 7870.0], gap_voltages=[-10.0, -9.5],
            displacements=[1e-6 * (seq + k) for k in range(2 * {N})],
            shaft_angles=[0.1 * k for k in range({N})], shaft_speeds=[100.0 + seq] * {N}))
        seq += 1
        time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()
""")


def test_probe_block_crosses_processes(ros):
    collector = ros.collect(TOPIC, ProbeBlock)
    proc = subprocess.Popen([sys.executable, '-c', PUBLISHER, '20'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        blocks = collector.wait(count=3, timeout=20.0, what=TOPIC)
    finally:
        proc.terminate()
        output, _ = proc.communicate(timeout=10)
    assert proc.returncode in (0, -15), output

    seqs = [b.sequence for b in blocks]
    assert seqs == sorted(seqs) and len(set(seqs)) == 3
    for block in blocks:
        seq = block.sequence
        assert list(block.channel_names) == ['disk_x', 'damper_y']
        assert block.samples_per_channel == N
        assert list(block.displacements) == [1e-6 * (seq + k) for k in range(2 * N)]
        assert list(block.shaft_speeds) == [100.0 + seq] * N
        assert list(block.axial_positions) == [0.0, 0.12]


def _run_up_server(node, feedback_steps):
    """A minimal RunUp server: ramps a fake speed in feedback_steps, reports one critical."""
    def execute(goal_handle):
        goal = goal_handle.request
        for i in range(1, feedback_steps + 1):
            progress = i / feedback_steps
            goal_handle.publish_feedback(RunUp.Feedback(
                speed=goal.start_speed + progress * (goal.end_speed - goal.start_speed),
                progress=progress, amplitude_1x=1e-5 * i, channel_name='disk_x'))
            time.sleep(0.05)
        goal_handle.succeed()
        middle = 0.5 * (goal.start_speed + goal.end_speed)
        return RunUp.Result(
            success=True, message='done',
            critical_speeds=[CriticalSpeed(channel_name='disk_x', speed=middle,
                                           peak_amplitude=2e-4, amplification_factor=8.5)],
            peak_channel_names=['disk_x'], peak_amplitudes=[2e-4], amplification_factors=[8.5],
            recording_paths=['/tmp/run.mcap'])
    return ActionServer(node, RunUp, 'run_up', execute)


def test_run_up_action_returns_feedback_and_result(ros):
    server = ros.own(_run_up_server(ros.node('run_up_server'), feedback_steps=5))
    client = ros.own(ThreadSafeActionClient(ros.node('run_up_client'), RunUp, 'run_up'))
    assert client.wait_for_server(timeout_sec=10.0), 'RunUp server not discovered'
    feedback = []
    goal = RunUp.Goal(start_speed=50.0, end_speed=200.0, ramp_rate=10.0, dwell=1.0)
    handle = ros.wait_future(client.send_goal_async(goal, feedback_callback=lambda f: feedback.append(f.feedback)),
                             what='goal acceptance')
    assert handle.accepted
    response = ros.wait_future(handle.get_result_async(), timeout=15.0, what='RunUp result')

    result = response.result
    assert result.success and result.message == 'done'
    assert [c.speed for c in result.critical_speeds] == [125.0]
    assert list(result.amplification_factors) == [8.5]
    assert list(result.recording_paths) == ['/tmp/run.mcap']
    assert feedback, 'no feedback received'
    progresses = [f.progress for f in feedback]
    assert progresses == sorted(progresses) and 0.0 < progresses[-1] <= 1.0
    assert all(50.0 <= f.speed <= 200.0 for f in feedback)
