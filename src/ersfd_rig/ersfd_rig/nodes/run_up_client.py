"""A client of a running rig, in the manner of nav2_simple_commander's BasicNavigator.

:class:`RunUpClient` is a small rclpy node of its own (own context, spun in a thread) that
follows ``rig_state``, the latched ``amplitude_frequency_curve``, the analysis node's
``/diagnostics`` and the injected faults (``fault_events``, kept in ``faults``), and sends
``RunUp`` goals to the ramp controller's ``run_up`` action. From a
user's script, with the rig running (``ros2 launch ersfd_rig rig.launch.py`` or
:class:`~ersfd_rig.ros.launcher.NodeSet`) on the same ROS_DOMAIN_ID::

    from ersfd_rig.nodes.run_up_client import RunUpClient

    with RunUpClient() as rig:
        rig.wait_until_ready(timeout=90.0)
        if rig.run_up(start_speed=100.0, end_speed=140.0, ramp_rate=2.0):
            while not rig.is_task_complete():
                fb = rig.get_feedback()        # RunUp.Feedback or None: speed rad/s, progress, 1X
                time.sleep(0.1)
            result = rig.get_result()          # RunUp.Result: success, message, the curve

``RunUpClient(namespace="rig_a")`` talks to the rig launched under ``/rig_a`` (its topics and
action ``/rig_a/run_up``) and reads only that rig's statuses (``rig_a/analysis``) and its ramp
controller's log lines (logger ``rig_a.ramp_controller``): another rig on the same domain is
never heard. The default, ``""``, is the rig without a namespace.

``cancel()`` stops the ramp (the rig holds its speed) and the result is then the partial one.
A rejected goal (``run_up`` returns False, e.g. another run-up is running) leaves the controller's
reason in ``rejection``, read from its /rosout line.
Speeds rad/s, ramp rate rad/s^2, dwell and timeouts s.
"""
from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log

from ersfd_msgs.action import RunUp
from ersfd_msgs.msg import AmplitudeFrequencyCurve, ConsumerProgress, FaultEvent, RigState
from ersfd_rig.analysis.samples import FaultEventSample
from ersfd_rig.recording import rig_namespace
from ersfd_rig.ros.qos_profiles import EVENT_QOS, LATCHED_QOS, PROGRESS_SUBSCRIPTION_QOS, STATE_QOS
from ersfd_rig.ros.spin_thread import SpinThread
from ersfd_rig.nodes.action_client import ThreadSafeActionClient

POLL_PERIOD = 0.02   # s (wall) between checks while waiting for a condition
REJECTION_WAIT = 2.0  # s (wall) a rejected goal waits for the controller's logged reason
REJECTED = "run_up goal rejected: "   # the ramp controller's log line of a rejection


class RunUpClient:
    """Sends run-ups to the rig and follows it; see the module docstring."""

    def __init__(self, node_name: str = "run_up_client", namespace: str = ""):
        self.namespace = rig_namespace.check_namespace(namespace)
        self._status_names = {rig_namespace.status_name(self.namespace, n): n for n in ("analysis", "simulator")}
        self._controller_logger = rig_namespace.logger_name(self.namespace, "ramp_controller")
        self._spin = SpinThread(node_name, namespace=rig_namespace.node_namespace(self.namespace))
        self.context, self.node, self.executor = self._spin.context, self._spin.node, self._spin.executor
        # goals go from the caller's thread; destroy_node leaves an action client alone
        self.action = self._spin.own(ThreadSafeActionClient(self.node, RunUp, "run_up"))
        self.state: RigState | None = None       # the last rig_state
        self.curve: AmplitudeFrequencyCurve | None = None   # the last amplitude_frequency_curve
        self.diagnostics: dict = {}              # the analysis node's last status values (str)
        self.simulator_diagnostics: dict = {}    # the simulator's last status values (str): pace, waits
        self.node.create_subscription(RigState, "rig_state", self._on_state, STATE_QOS)
        self.node.create_subscription(AmplitudeFrequencyCurve, "amplitude_frequency_curve",
                                      self._on_curve, LATCHED_QOS)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, STATE_QOS)
        self.consumers: dict[str, int] = {}      # probe_progress: consumer -> next_sequence (blocks before it taken)
        self.node.create_subscription(ConsumerProgress, "probe_progress", self._on_progress,
                                      PROGRESS_SUBSCRIPTION_QOS)
        self.faults: list[FaultEventSample] = []   # fault_events the simulator announced, in arrival order
        self.node.create_subscription(FaultEvent, "fault_events", self._on_fault, EVENT_QOS)
        self.rejection: str | None = None        # why the ramp controller rejected the last goal (its /rosout)
        self.node.create_subscription(Log, "/rosout", self._on_log, STATE_QOS)
        self._goal_handle = None
        self._result_future = None
        self._feedback: RunUp.Feedback | None = None
        self._feedback_callback = None
        self._spin.start()

    # --- the rig ---------------------------------------------------------------------------

    def is_ready(self, recorder: bool = False) -> bool:
        """True once the simulator (rig_state), the analysis node (its latched curve) and the ramp
        controller (action server) are up, and with ``recorder`` the recorder node too."""
        return (self.state is not None and self.curve is not None and self.action.server_is_ready()
                and (not recorder or ("recorder", self.node.get_namespace())
                     in self.node.get_node_names_and_namespaces()))

    def wait_until_ready(self, timeout: float = math.inf, recorder: bool = False, check=None) -> None:
        """Wait until :meth:`is_ready`; TimeoutError after ``timeout`` s. ``check()``, if given, is
        called while waiting and may raise (e.g. ``NodeSet.check`` when a node died)."""
        self.wait_for(lambda: self.is_ready(recorder), timeout, "the rig's nodes to come up", check)

    def wait_for(self, condition, timeout: float, what: str, check=None) -> None:
        """Wait until ``condition()`` is true; TimeoutError naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not condition():
            if check is not None:
                check()
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:g} s waiting for {what}")
            time.sleep(POLL_PERIOD)

    def wait_until_caught_up(self, consumer: str, reference: str = "analysis", timeout: float = math.inf,
                             check=None) -> int:
        """Wait until ``consumer`` (e.g. the recorder) has taken every probe block that ``reference``
        (the analysis node, whose curve a result is) had taken when this was called, by their
        ``probe_progress`` reports; return that count of blocks (the next sequence). TimeoutError
        after ``timeout`` s. A recorder lags the analysis node by up to the back-pressure window:
        stopping the rig before it caught up lost the blocks still on their way to it."""
        target = self.consumers.get(reference, 0)
        self.wait_for(lambda: self.consumers.get(consumer, 0) >= target, timeout,
                      f"{consumer} to take the probe blocks {reference} took (sequences before {target})", check)
        return target

    def sim_time(self) -> float:
        """Simulated time of the last rig_state (s; 0 before the first)."""
        return 0.0 if self.state is None else self.state.sim_time.sec + self.state.sim_time.nanosec * 1e-9

    # --- a run-up --------------------------------------------------------------------------

    def run_up(self, start_speed: float, end_speed: float, ramp_rate: float, dwell: float = 0.0,
               record: bool = False, feedback_callback=None, timeout: float = 30.0, check=None) -> bool:
        """Send one RunUp goal (rad/s, rad/s^2, s); True if the ramp controller accepted it.

        ``feedback_callback(feedback)`` gets each ``RunUp.Feedback`` (in the spin thread);
        ``record`` needs a recorder node. TimeoutError if the controller does not answer in
        ``timeout`` s.
        """
        goal = RunUp.Goal(start_speed=float(start_speed), end_speed=float(end_speed),
                          ramp_rate=float(ramp_rate), dwell=float(dwell), record=bool(record))
        self.rejection = None
        sent = self.action.send_goal_async(goal, feedback_callback=self._on_feedback)
        self.wait_for(sent.done, timeout, "the ramp controller to answer the goal", check)
        handle = sent.result()
        if not handle.accepted:   # actions carry no reason: the controller logs it on /rosout
            deadline = time.monotonic() + REJECTION_WAIT
            while self.rejection is None and time.monotonic() < deadline:
                time.sleep(POLL_PERIOD)
            return False   # a run-up already under way stays the current one
        self._feedback, self._feedback_callback = None, feedback_callback
        self._goal_handle = handle
        self._result_future = handle.get_result_async()
        return True

    def is_task_complete(self) -> bool:
        """True when the last accepted run-up has its result (or none was accepted)."""
        return self._result_future is None or self._result_future.done()

    def get_feedback(self) -> RunUp.Feedback | None:
        """The newest feedback of the current run-up (None before the first)."""
        return self._feedback

    def get_result(self) -> RunUp.Result | None:
        """The result of the last run-up once complete, else None."""
        if self._result_future is None or not self._result_future.done():
            return None
        return self._result_future.result().result

    def cancel(self) -> None:
        """Cancel the current run-up: the rig holds its speed, the result is the partial one."""
        if self._goal_handle is not None and not self.is_task_complete():
            self._goal_handle.cancel_goal_async()

    # --- lifetime --------------------------------------------------------------------------

    def close(self) -> None:
        """Stop spinning and destroy the node and its context; a callback that hangs leaves them
        to the process's exit with a warning (:meth:`~ersfd_rig.ros.spin_thread.SpinThread.close`)."""
        self._spin.close()

    def __enter__(self) -> "RunUpClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- callbacks -------------------------------------------------------------------------

    def _on_state(self, msg: RigState) -> None:
        self.state = msg

    def _on_curve(self, msg: AmplitudeFrequencyCurve) -> None:
        self.curve = msg

    def _on_progress(self, msg: ConsumerProgress) -> None:
        self.consumers[msg.consumer] = max(self.consumers.get(msg.consumer, 0), int(msg.next_sequence))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            which = self._status_names.get(status.name)
            if which == "analysis":
                self.diagnostics = {kv.key: kv.value for kv in status.values}
            elif which == "simulator":
                self.simulator_diagnostics = {kv.key: kv.value for kv in status.values}

    def _on_fault(self, msg: FaultEvent) -> None:
        self.faults.append(FaultEventSample.from_message(msg))

    def _on_log(self, msg: Log) -> None:
        if msg.name == self._controller_logger and REJECTED in msg.msg:
            self.rejection = msg.msg.split(REJECTED, 1)[1]

    def _on_feedback(self, feedback) -> None:
        self._feedback = feedback.feedback
        if self._feedback_callback is not None:
            self._feedback_callback(feedback.feedback)
