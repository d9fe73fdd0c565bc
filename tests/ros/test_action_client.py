"""ThreadSafeActionClient: a goal, cancel or result request sent from the test's thread, while
the harness spins the client in another, completes even when the spin thread could take the
response before the request is registered (ros2/rclpy#1123). The window is widened to PAUSE s
after each send: rclpy's own ActionClient then loses the goal response ("Ignoring unexpected
goal response") and its future never completes."""
import time

from rclpy.action import ActionServer, CancelResponse

from ersfd_msgs.action import RunUp
from ersfd_rig.nodes.action_client import ThreadSafeActionClient

PAUSE = 0.3   # s between sending a request and registering it; a local response takes ~1 ms


class _SlowToRegister:
    """The client's rcl action-client handle, pausing PAUSE s after each request it sends."""

    def __init__(self, handle):
        self._handle = handle

    def __getattr__(self, name):
        return getattr(self._handle, name)

    def __enter__(self):
        return self._handle.__enter__()

    def __exit__(self, *exc):
        return self._handle.__exit__(*exc)

    def _sent(self, send, request):
        sequence = send(request)
        time.sleep(PAUSE)
        return sequence

    def send_goal_request(self, request):
        return self._sent(self._handle.send_goal_request, request)

    def send_cancel_request(self, request):
        return self._sent(self._handle.send_cancel_request, request)

    def send_result_request(self, request):
        return self._sent(self._handle.send_result_request, request)


def _server(node):
    def execute(goal_handle):
        while not goal_handle.is_cancel_requested:
            time.sleep(0.01)
        goal_handle.canceled()
        return RunUp.Result(success=False, message='cancelled')
    return ActionServer(node, RunUp, 'run_up', execute, cancel_callback=lambda _: CancelResponse.ACCEPT)


def test_goal_cancel_and_result_responses_reach_a_client_that_registers_late(ros):
    server = ros.own(_server(ros.node('run_up_server')))
    client = ros.own(ThreadSafeActionClient(ros.node('run_up_client'), RunUp, 'run_up'))
    handle = client._client_handle
    try:
        assert client.wait_for_server(timeout_sec=10.0), 'RunUp server not discovered'
        client._client_handle = _SlowToRegister(handle)
        goal = ros.wait_future(client.send_goal_async(RunUp.Goal(start_speed=50.0, end_speed=60.0, ramp_rate=1.0)),
                               10.0, 'goal response')
        assert goal.accepted
        cancel = ros.wait_future(goal.cancel_goal_async(), 10.0, 'cancel response')
        assert len(cancel.goals_canceling) == 1
        result = ros.wait_future(goal.get_result_async(), 10.0, 'result response')
        assert result.result.message == 'cancelled'
    finally:
        client._client_handle = handle
