"""The speed-ramp controller node: a ``RunUp`` action server that drives the simulator's speed.

Action ``run_up`` (ersfd_msgs/RunUp). A goal runs, all in simulated time (``use_sim_time``,
/clock from the simulator):

1. *approach*: set-point ``start_speed`` at ``approach_rate`` until the rig runs at it, then
   ``settle_time`` seconds for the transient to decay;
2. *ramp*: set-point ``end_speed`` at ``ramp_rate`` (below ``start_speed``: a run-down), marked
   PHASE_RAMP (the analysis curve of this run starts at its stamp), until the rig reaches it,
3. *dwell*: ``dwell`` seconds at ``end_speed`` (PHASE_DWELL);
4. the result is taken from the first ``amplitude_frequency_curve`` that covers the end time:
   critical speeds, per-channel peak 1X amplitude and amplification factor (of the channel's
   largest critical), the curve, and the recorder's output path when ``record`` is set.

Feedback (every ``feedback_period`` wall seconds): speed, progress (simulated time of ramp plus
dwell done over their total), the 1X amplitude of ``reference_channel`` at the curve point
nearest the current speed, and simulated time since the goal started.

A cancelled goal *holds the speed reached* (a set-point with acceleration 0: the simulator stops
the ramp where the rig is when it arrives): a rig should not coast back through a critical
speed on its own; the next goal starts from there. It returns a partial
result (success false). After a completed goal the rig keeps running at ``end_speed``.

Rejected goals (reason logged): a goal while another runs; non-finite or negative speeds;
``ramp_rate`` <= 0, non-finite or above ``max_ramp_rate``; speeds above ``max_speed``; negative or
non-finite ``dwell``; ``record`` without a running recorder node. :func:`goal_error` is the check.
A recorder the controller has not discovered yet is waited for up to ``RECORDER_DISCOVERY`` s:
under load one participant can see a new one seconds after another does (Fast DDS announces a
participant a few times at start, then every 3 s), so the client that saw the recorder is no
proof that the controller has.

Publishes ``speed_setpoint`` (ersfd_msgs/SpeedSetpoint, reliable, TRANSIENT_LOCAL, the last 100 kept:
a late simulator gets the last set-point, a late analysis node the goal's RAMP one too).
Subscribes ``rig_state`` and ``amplitude_frequency_curve``.

Execution: one thread (a SingleThreadedExecutor). The goal runs as a coroutine that sleeps until
something can change its course: a rig state or curve arrives, a cancel request, the sim-time
timer of a settle or dwell, or a wall-clock tick every ``WAKE_PERIOD`` while a goal runs (for
timeouts and feedback when nothing else arrives). Between goals nothing but the subscriptions and /clock runs.
"""
from __future__ import annotations

import math
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.task import Future

from ersfd_msgs.action import RunUp
from ersfd_msgs.msg import AmplitudeFrequencyCurve, RigState, SpeedSetpoint
from ersfd_rig.ros.lean_node import LeanNode
from ersfd_rig.ros.message_fields import as_numpy, duration_msg, seconds
from ersfd_rig.ros.node_process import run
from ersfd_rig.ros.parameters import declare
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, SETPOINT_QOS, STATE_QOS

DEFAULT_MAX_SPEED = 400.0      # rad/s, about 3.25 w1 of Table 1 (the rig's overspeed limit)
DEFAULT_MAX_RAMP_RATE = 200.0  # rad/s^2


def goal_error(goal, max_speed: float, max_ramp_rate: float) -> str | None:
    """Why a RunUp goal is impossible (one line naming the field, value and range), or None."""
    for name in ("start_speed", "end_speed"):
        v = getattr(goal, name)
        if not math.isfinite(v) or v < 0.0 or v > max_speed:
            return f"{name} = {v:g} rad/s is outside [0, {max_speed:g}] rad/s (max_speed)"
    rate = goal.ramp_rate
    if not math.isfinite(rate) or rate <= 0.0 or rate > max_ramp_rate:
        return f"ramp_rate = {rate:g} rad/s^2 is outside (0, {max_ramp_rate:g}] rad/s^2 (max_ramp_rate)"
    if not math.isfinite(goal.dwell) or goal.dwell < 0.0:
        return f"dwell = {goal.dwell:g} s must be finite and >= 0"
    return None


_NUMERIC_PARAMETERS = ("max_speed", "max_ramp_rate", "approach_rate", "settle_time", "speed_tolerance",
                       "state_timeout", "curve_timeout", "feedback_period")
COVERAGE_SLACK = 0.05  # s (simulated): the final curve may end this much before the goal's end (a block)
WAKE_PERIOD = 0.05     # s (wall): a running goal checks timeouts and feedback at least this often (half the
                       # default feedback period); states, curves and cancels wake it at once, and each
                       # wake-up costs the executor a wait-set rebuild, which at max pace is most of its CPU
RECORDER_DISCOVERY = 10.0  # s (wall) a record goal waits for the recorder node to appear: several 3 s
                           # announcement periods, as a recorder process started beside the goal is slow under load
RECORDER_POLL = 0.1        # s (wall) between looks at the graph meanwhile


class GoalAborted(Exception):
    """The running goal cannot go on (simulator diverged or silent, analysis missing)."""


class RampController(LeanNode):
    def __init__(self, **node_kwargs):
        super().__init__("ramp_controller", **node_kwargs)
        self.max_speed = declare(self, "max_speed", DEFAULT_MAX_SPEED,
                                 "highest speed a goal may ask for, rad/s", 0.0, 1e5)
        self.max_ramp_rate = declare(self, "max_ramp_rate", DEFAULT_MAX_RAMP_RATE,
                                     "highest ramp rate a goal may ask for, rad/s^2", 1e-6, 1e6)
        self.approach_rate = declare(self, "approach_rate", 20.0,
                                     "acceleration to the start speed, rad/s^2", 1e-6, 1e6)
        self.settle_time = declare(self, "settle_time", 2.0,
                                   "simulated time at the start speed before the ramp, s", 0.0, 1e4)
        self.speed_tolerance = declare(self, "speed_tolerance", 1e-6,
                                       "speed counted as reached within this, rad/s", 0.0, 1e3)
        self.state_timeout = declare(self, "state_timeout", 10.0,
                                     "abort when the rig state is silent this long (wall), s", 0.1, 1e4)
        self.curve_timeout = declare(self, "curve_timeout", 10.0,
                                     "wait this long (wall) for the final curve, s", 0.1, 1e4)
        self.feedback_period = declare(self, "feedback_period", 0.1, "wall time between feedbacks, s",
                                       1e-3, 10.0)
        self.reference_channel = declare(self, "reference_channel", "damper_x",
                                         "channel whose 1X amplitude goes in the feedback")
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._state: RigState | None = None
        self._state_wall = 0.0
        self._curve: AmplitudeFrequencyCurve | None = None
        self._busy = False
        self._wakeup: Future | None = None
        self._sleep_group = MutuallyExclusiveCallbackGroup()
        self.setpoint_pub = self.create_publisher(SpeedSetpoint, "speed_setpoint", SETPOINT_QOS)
        self.create_subscription(RigState, "rig_state", self._on_state, STATE_QOS)
        self.create_subscription(AmplitudeFrequencyCurve, "amplitude_frequency_curve", self._on_curve,
                                 LATCHED_QOS)
        self.recorder_params = self.create_client(GetParameters, "recorder/get_parameters")
        self._ticker = self.create_timer(WAKE_PERIOD, self._wake, clock=Clock(clock_type=ClockType.STEADY_TIME),
                                         autostart=False)
        self.server = ActionServer(self, RunUp, "run_up", execute_callback=self._execute,
                                   goal_callback=self._on_goal, cancel_callback=self._on_cancel)

    def close(self) -> None:
        """Destroy the action server and its goal handles before the node (``destroy_node``
        leaves waitables alone, and their handles would otherwise outlive it until collected)."""
        self.server.destroy()

    # --- parameters and inputs ---------------------------------------------------------------

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name in _NUMERIC_PARAMETERS:
                setattr(self, p.name, float(p.value))
            elif p.name == "reference_channel":
                self.reference_channel = str(p.value)
        return SetParametersResult(successful=True)

    def _on_state(self, msg: RigState) -> None:
        self._state, self._state_wall = msg, time.monotonic()
        self._wake()

    def _on_curve(self, msg: AmplitudeFrequencyCurve) -> None:
        self._curve = msg
        self._wake()

    def _on_cancel(self, _goal) -> CancelResponse:
        self._wake()
        return CancelResponse.ACCEPT

    async def _on_goal(self, goal) -> GoalResponse:
        why = goal_error(goal, self.max_speed, self.max_ramp_rate)
        if why is None and self._busy:
            why = "another run-up is running"
        if why is None and goal.record and not await self._recorder_discovered(RECORDER_DISCOVERY):
            why = f"record = true but no recorder node is running (none appeared in {RECORDER_DISCOVERY:g} s)"
        if why is not None:
            self.get_logger().warning(f"run_up goal rejected: {why}")
            return GoalResponse.REJECT
        self._busy = True
        self.get_logger().info(f"run_up goal accepted: {goal.start_speed:g} -> {goal.end_speed:g} rad/s at "
                               f"{goal.ramp_rate:g} rad/s^2")
        return GoalResponse.ACCEPT

    async def _recorder_discovered(self, timeout: float) -> bool:
        """True once a node named ``recorder`` is in this node's namespace (its rig's recorder, not
        another rig's); False after ``timeout`` wall s."""
        deadline = time.monotonic() + timeout
        while ("recorder", self.get_namespace()) not in self.get_node_names_and_namespaces():
            if time.monotonic() >= deadline:
                return False
            await self._wall_sleep(RECORDER_POLL)
        return True

    async def _wall_sleep(self, seconds: float) -> None:
        """Wait ``seconds`` wall seconds in a coroutine of the action server. Its goal requests
        are awaited in the node's default callback group, which stays taken meanwhile (no other
        goal, rig state or curve is taken; no goal runs then): the timer that ends the sleep has
        a group of its own."""
        done = Future()
        timer = self.create_timer(seconds, lambda: done.done() or done.set_result(None),
                                  callback_group=self._sleep_group, clock=Clock(clock_type=ClockType.STEADY_TIME))
        try:
            await done
        finally:
            self.destroy_timer(timer)

    # --- waking the goal coroutine ------------------------------------------------------------

    def _wake(self) -> None:
        """Resume the goal coroutine (if it waits): something it checks may have changed."""
        if self._wakeup is not None and not self._wakeup.done():
            self._wakeup.set_result(None)

    async def _next_wake(self) -> None:
        if self._wakeup is None or self._wakeup.done():
            self._wakeup = Future()
        await self._wakeup

    async def _until(self, condition, timeout: float) -> bool:
        """Wait until ``condition()`` holds (True) or ``timeout`` wall seconds passed (False)."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() >= deadline:
                return False
            await self._next_wake()
        return True

    # --- execution ---------------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _set_speed(self, speed: float, rate: float, phase: int = SpeedSetpoint.PHASE_HOLD) -> None:
        """Publish a set-point stamped with the sim time; ``phase`` tells the analysis what it is for."""
        msg = SpeedSetpoint(speed=float(speed), acceleration=float(rate), phase=phase)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.setpoint_pub.publish(msg)

    def _rig(self) -> RigState:
        """The latest rig state; GoalAborted if it is silent, diverged or in error."""
        state, age = self._state, time.monotonic() - self._state_wall
        if state is None or age > self.state_timeout:
            raise GoalAborted(f"no rig state from the simulator for {self.state_timeout:g} s")
        if state.status in (RigState.STATUS_DIVERGED, RigState.STATUS_ERROR):
            raise GoalAborted(f"simulator status {state.status}: {state.message}")
        return state

    async def _wait(self, handle, done, on_tick) -> bool:
        """Wait until done(state) is true; False if a cancel came first. Feedback every
        ``feedback_period`` wall seconds."""
        last_feedback = -math.inf
        while True:
            state = self._rig()
            if done(state):
                return True
            if handle.is_cancel_requested:
                return False
            if time.monotonic() - last_feedback >= self.feedback_period:
                last_feedback = time.monotonic()
                on_tick(state)
            await self._next_wake()

    async def _wait_sim_time(self, handle, duration: float, on_tick) -> bool:
        """Wait ``duration`` simulated seconds (a sim-time timer wakes the goal when they are up)."""
        t_end = self._now() + duration
        timer = self.create_timer(max(duration, 1e-6), self._wake)   # the node's clock: sim time
        try:
            return await self._wait(handle, lambda s: self._now() >= t_end, on_tick)
        finally:
            self.destroy_timer(timer)

    async def _execute(self, handle):
        self._ticker.reset()
        try:
            return await self._run_goal(handle)
        finally:
            self._ticker.cancel()
            self._busy = False

    async def _run_goal(self, handle):
        goal = handle.request
        t_goal = self._now()
        ramp_time = abs(goal.end_speed - goal.start_speed) / goal.ramp_rate
        total = ramp_time + goal.dwell
        t_ramp = [math.inf]

        def feedback(state: RigState) -> None:
            progress = 0.0 if total == 0 else (self._now() - t_ramp[0]) / total
            fb = RunUp.Feedback(speed=state.speed, progress=float(min(max(progress, 0.0), 1.0)),
                                channel_name=self.reference_channel,
                                sim_time=duration_msg(max(self._now() - t_goal, 0.0) * 1e9))
            fb.amplitude_1x = self._amplitude_near(state.speed)
            handle.publish_feedback(fb)

        def reached(speed):
            return lambda s: abs(s.speed - speed) <= self.speed_tolerance

        try:
            # a goal can come before this node's first rig state (the client may hear the
            # simulator first): wait for it as long as a silent rig is tolerated anyway
            await self._until(lambda: self._state is not None, self.state_timeout)
            state = self._rig()
            completed = True
            if not reached(goal.start_speed)(state):
                self._set_speed(goal.start_speed, self.approach_rate, SpeedSetpoint.PHASE_SPIN_UP)
                completed = await self._wait(handle, reached(goal.start_speed), feedback)
            if completed:
                completed = await self._wait_sim_time(handle, self.settle_time, feedback)
            if completed:
                t_ramp[0] = self._now()
                self._set_speed(goal.end_speed, goal.ramp_rate, SpeedSetpoint.PHASE_RAMP)
                completed = await self._wait(handle, reached(goal.end_speed), feedback)
            if completed:
                self._set_speed(goal.end_speed, goal.ramp_rate, SpeedSetpoint.PHASE_DWELL)
                completed = await self._wait_sim_time(handle, goal.dwell, feedback)
            if not completed:
                await self._hold()
            result = await self._result(goal, self._now() if math.isfinite(t_ramp[0]) else None)
        except GoalAborted as exc:
            self.get_logger().error(f"run_up aborted: {exc}")
            result = RunUp.Result(success=False, message=f"aborted: {exc}")
            handle.abort()
            return result
        if completed:
            result.success, result.message = True, "run-up completed"
            handle.succeed()
        else:
            result.success = False
            result.message = f"cancelled at {self._state.speed:.6g} rad/s; speed held; partial result"
            handle.canceled()
        return result

    async def _hold(self) -> None:
        """Hold the speed reached: a set-point with acceleration 0 (the simulator stops the ramp
        where the rig is when it arrives); wait until the rig reports no acceleration."""
        self._set_speed(self._rig().speed, 0.0)
        await self._until(lambda: self._rig().acceleration == 0.0, self.state_timeout)

    def _amplitude_near(self, speed: float) -> float:
        curve = self._curve
        if curve is None or not len(curve.speeds):
            return 0.0
        for ch in curve.channels:
            if ch.channel_name == self.reference_channel:
                i = int(np.argmin(np.abs(as_numpy(curve.speeds) - speed)))
                return float(ch.amplitude_1x[i])
        return 0.0

    async def _result(self, goal, t_covered: float | None) -> RunUp.Result:
        """Result from the first curve whose stamp reaches t_covered (None: the ramp never started)."""
        result = RunUp.Result()
        if t_covered is None:
            return result
        await self._until(lambda: self._curve is not None
                          and seconds(self._curve.header.stamp) >= t_covered - COVERAGE_SLACK, self.curve_timeout)
        curve = self._curve
        if curve is None:
            raise GoalAborted("no amplitude_frequency_curve from the analysis node")
        if seconds(curve.header.stamp) < t_covered - COVERAGE_SLACK:
            self.get_logger().warning("final curve not received in time; result from the latest curve")
        result.curve = curve
        result.critical_speeds = list(curve.critical_speeds)
        for ch in curve.channels:
            amp = as_numpy(ch.amplitude_1x)
            result.peak_channel_names.append(ch.channel_name)
            result.peak_amplitudes.append(float(amp.max()) if amp.size else 0.0)
            mine = [c for c in curve.critical_speeds if c.channel_name == ch.channel_name]
            top = max(mine, key=lambda c: c.peak_amplitude, default=None)
            result.amplification_factors.append(top.amplification_factor if top else 0.0)
        if goal.record:
            result.recording_paths = await self._recording_paths()
        return result

    async def _recording_paths(self) -> list[str]:
        if not await self._until(self.recorder_params.service_is_ready, 2.0):
            self.get_logger().warning("recorder parameters not reachable; no recording path in the result")
            return []
        future = self.recorder_params.call_async(GetParameters.Request(names=["output"]))
        if not await self._until(future.done, self.curve_timeout) or not future.result().values:
            return []
        return [future.result().values[0].string_value]


def main(args=None) -> int:
    return run(RampController, args)


if __name__ == "__main__":
    raise SystemExit(main())
