"""An rclpy action client that may send from one thread while an executor spins it in another.

rclpy's ``ActionClient`` (7.1 and older, as in the Jazzy wheels) sends a goal, cancel or
result request first and registers its sequence number afterwards, with no lock between
them and the executor's ``take_data``/``execute``. When the spin thread takes the response
in that window, ``execute`` finds no pending request, logs "Ignoring unexpected goal
response. There may be more than one action server ...", and the caller's future never
completes (ros2/rclpy#1123; fixed upstream by ros2/rclpy#1308, which this mirrors). Its rcl
handle is also used from both threads at once. :class:`ThreadSafeActionClient` holds one
lock over each send and its registration, and over every use of the handle by the executor,
so a response is taken only once its request is known.

Use it wherever a goal is sent from a thread other than the one spinning the client (a user's
script beside a spin thread, as :class:`~ersfd_rig.nodes.run_up_client.RunUpClient` runs).
"""
from __future__ import annotations

import threading

from rclpy.action import ActionClient


class ThreadSafeActionClient(ActionClient):
    """``rclpy.action.ActionClient`` whose requests and the executor's takes exclude each other."""

    def __init__(self, *args, **kwargs):
        self._request_lock = threading.Lock()   # before super(): the node may wait on it at once
        super().__init__(*args, **kwargs)

    # --- the executor's side ---------------------------------------------------------------

    def get_num_entities(self):
        with self._request_lock:
            return super().get_num_entities()

    def add_to_wait_set(self, wait_set):
        with self._request_lock:
            super().add_to_wait_set(wait_set)

    def is_ready(self, wait_set):
        with self._request_lock:
            return super().is_ready(wait_set)

    def take_data(self):
        with self._request_lock:
            return super().take_data()

    # --- the caller's side: send and register in one step ---------------------------------

    def send_goal_async(self, goal, feedback_callback=None, goal_uuid=None):
        with self._request_lock:
            return super().send_goal_async(goal, feedback_callback=feedback_callback, goal_uuid=goal_uuid)

    def _cancel_goal_async(self, goal_handle):
        with self._request_lock:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle):
        with self._request_lock:
            return super()._get_result_async(goal_handle)

    def server_is_ready(self) -> bool:
        with self._request_lock:
            return super().server_is_ready()
