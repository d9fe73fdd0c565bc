"""RunUpClient as a user's script drives it (README): real nodes started with the launcher's
NodeSet on this session's isolated domain, a run-up sent, followed by its feedback, cancelled,
and the partial result read back."""

import pytest

from ersfd_rig.ros.launcher import NodeSet, rig_nodes
from ersfd_rig.nodes.run_up_client import RunUpClient

W_START, W_END, RATE = 100.0, 140.0, 2.0   # rad/s, rad/s^2: a 20 s ramp, cancelled well before its end


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    nodes = NodeSet(rig_nodes(None, [], simulator={"real_time_factor": 10.0},
                              analysis={"theory_points": 0}), tmp_path_factory.mktemp("client") / "logs")
    nodes.start()
    client = None
    try:
        client = RunUpClient("test_run_up_client")
        client.wait_until_ready(timeout=90.0, check=nodes.check)
        yield client, nodes
    finally:
        if client is not None:
            client.close()
        nodes.stop()


def test_a_cancelled_run_up_returns_its_partial_result(rig):
    client, nodes = rig
    assert client.is_task_complete() and client.get_result() is None   # nothing sent yet
    seen = []
    assert client.run_up(W_START, W_END, RATE, feedback_callback=seen.append, check=nodes.check)
    client.wait_for(lambda: client.get_feedback() is not None and client.get_feedback().speed > W_START + 2.0,
                    60.0, "feedback past the start speed", nodes.check)
    assert not client.is_task_complete()
    client.cancel()
    client.wait_for(client.is_task_complete, 60.0, "the cancelled run-up's result", nodes.check)
    result = client.get_result()
    assert not result.success and result.message.startswith("cancelled at"), result.message
    reached = float(result.message.split()[2])
    assert W_START < reached < W_END
    assert seen and seen[-1].speed <= reached + 1.0           # feedback followed the ramp up to the cancel
    assert all(0.0 <= fb.progress <= 1.0 for fb in seen)
    assert len(result.curve.speeds) > 0 and result.curve.speeds[-1] <= reached + 1.0
    # the rig holds its speed: a state from 2 s of simulated time after the cancel still shows it
    cancelled_at = client.sim_time()
    client.wait_for(lambda: client.sim_time() >= cancelled_at + 2.0, 30.0, "2 s more of simulated time", nodes.check)
    assert client.state is not None and abs(client.state.speed - reached) < 2.0


def test_waiting_for_a_consumer_to_catch_up_follows_its_progress_reports(rig):
    """wait_until_caught_up (what run-up does before it stops a recorded rig): it returns once the
    consumer has reported the reference's next sequence, and names both when it times out. The
    reports come from a publisher of this test, as a consumer would send them on probe_progress."""
    from ersfd_msgs.msg import ConsumerProgress
    from ersfd_rig.ros.qos_profiles import PROGRESS_QOS

    client, nodes = rig
    # the client's node, spun by its own thread: the publisher is left to the client's close, as
    # destroying it mid-spin races that thread's wait (rclpy raises InvalidHandle there)
    pub = client.node.create_publisher(ConsumerProgress, "probe_progress", PROGRESS_QOS)
    target = client.consumers.get("analysis", 0) + 10**9   # beyond any real report of this run
    pub.publish(ConsumerProgress(consumer="test_reference", next_sequence=target))
    client.wait_for(lambda: client.consumers.get("test_reference") == target, 10.0, "the reference's report")
    pub.publish(ConsumerProgress(consumer="test_consumer", next_sequence=target - 3))
    with pytest.raises(TimeoutError, match=rf"test_consumer to take the probe blocks test_reference took "
                                           rf"\(sequences before {target}\)"):
        client.wait_until_caught_up("test_consumer", "test_reference", timeout=0.5)
    pub.publish(ConsumerProgress(consumer="test_consumer", next_sequence=target))
    assert client.wait_until_caught_up("test_consumer", "test_reference", timeout=10.0, check=nodes.check) == target
