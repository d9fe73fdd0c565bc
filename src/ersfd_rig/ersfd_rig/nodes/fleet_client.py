"""A client of a fleet's rigs: one rclpy node (own context, spun in a thread) that commands and
follows every rig of the part it drives, in the manner of :class:`~ersfd_rig.nodes.run_up_client.RunUpClient`.

Per rig ``NAME`` it sets the simulator's pace (``real_time_factor`` through
``/NAME/simulator/set_parameters``), publishes ``/NAME/speed_setpoint`` (ersfd_msgs/SpeedSetpoint, latched as the
ramp controller's: a simulator that comes up later still gets the last one), calls
``/NAME/inject_fault``, and follows ``/NAME/rig_state`` (the rig's simulated time, speed and
achieved real-time factor) and ``/NAME/fault_events``. On the one ``/diagnostics`` topic it keeps,
a FaultEvent of kind ``wear`` (a wear step acting) is queued as a ``wear`` event, every other as
a ``fault``; per status named ``NAME/...`` of one of its rigs, the last level, and queues every change of
level (the first status heard included) with the rig's simulated time then; statuses of other
rigs (another host's part) are not its to log.

What it hears is queued as :class:`Heard` items and taken by the caller with :meth:`take`, so
the ground-truth log is written from one thread. Speeds rad/s, accelerations rad/s^2, times s.
"""
from __future__ import annotations

import collections
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters

from ersfd_msgs.msg import ConsumerProgress, FaultEvent, RigState, SpeedSetpoint
from ersfd_msgs.srv import InjectFault
from ersfd_rig.recording import rig_namespace
from ersfd_rig.ros.message_fields import seconds
from ersfd_rig.ros.qos_profiles import EVENT_QOS, PROGRESS_SUBSCRIPTION_QOS, SETPOINT_QOS, STATE_QOS
from ersfd_rig.ros.spin_thread import SpinThread

LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
"""diagnostic_msgs/DiagnosticStatus levels by byte value."""


class Heard(collections.namedtuple("Heard", "time rig event values")):
    """An event a rig published: ``time`` [s simulated], ``rig``, ``event`` (fault | wear |
    diagnostics), ``values``."""


class FleetClient:
    """Commands and follows the rigs named ``rigs`` (their namespaces); module docstring."""

    def __init__(self, rigs, node_name: str = "fleet_client"):
        self.rigs = [rig_namespace.check_namespace(r, "rig") for r in rigs]
        self._spin = SpinThread(node_name)
        self.context, self.node, self.executor = self._spin.context, self._spin.node, self._spin.executor
        self.states: dict[str, RigState] = {}        # the last rig_state of each rig
        self.levels: dict[str, int] = {}             # status name -> its last level
        self.diagnostics: dict[str, dict] = {}       # status name -> its last values (str)
        self.consumers: dict[tuple, int] = {}     # (rig, consumer) -> next_sequence (blocks before it taken)
        self.first_taken: dict[str, float] = {}   # rig -> time.monotonic() when its analysis had taken a block
        self._heard: collections.deque = collections.deque()
        self._faults: collections.Counter = collections.Counter()   # rig -> fault events heard (begin or end)
        self._setpoints, self._inject, self._parameters = {}, {}, {}
        for rig in self.rigs:
            name = lambda topic: rig_namespace.topic(rig, topic)
            self._setpoints[rig] = self.node.create_publisher(SpeedSetpoint, name("speed_setpoint"), SETPOINT_QOS)
            self._inject[rig] = self.node.create_client(InjectFault, name("inject_fault"))
            self._parameters[rig] = self.node.create_client(SetParameters, name("simulator/set_parameters"))
            self.node.create_subscription(RigState, name("rig_state"),
                                          lambda msg, rig=rig: self.states.__setitem__(rig, msg), STATE_QOS)
            self.node.create_subscription(FaultEvent, name("fault_events"),
                                          lambda msg, rig=rig: self._on_fault(rig, msg), EVENT_QOS)
            self.node.create_subscription(ConsumerProgress, name("probe_progress"),
                                          lambda msg, rig=rig: self._on_progress(rig, msg), PROGRESS_SUBSCRIPTION_QOS)
        self.node.create_subscription(DiagnosticArray, rig_namespace.DIAGNOSTICS_TOPIC, self._on_diagnostics,
                                      STATE_QOS)
        self._spin.start()

    # --- the rigs ----------------------------------------------------------------------------

    def sim_time(self, rig: str) -> float | None:
        """The rig's simulated time [s] of its last rig_state; None before the first."""
        state = self.states.get(rig)
        return None if state is None else seconds(state.sim_time)

    def is_ready(self, rig: str) -> bool:
        """The rig's simulator runs (a rig_state heard) and its inject_fault service is up."""
        return rig in self.states and self._inject[rig].service_is_ready() and self._parameters[rig].service_is_ready()

    def achieved_pace(self, rig: str) -> float:
        """The real-time factor the rig's simulator achieved over its last second (RigState), 0 before."""
        state = self.states.get(rig)
        return 0.0 if state is None else float(state.real_time_factor)

    def stopped(self, rig: str) -> bool:
        """The rig's simulator has stopped integrating (diverged or failed; RigState's message says why)."""
        state = self.states.get(rig)
        return state is not None and state.status in (RigState.STATUS_DIVERGED, RigState.STATUS_ERROR)

    def set_speed(self, rig: str, speed: float, acceleration: float) -> None:
        """omega ramps at ``acceleration`` [rad/s^2] towards ``speed`` [rad/s]; 0: hold."""
        msg = SpeedSetpoint(speed=float(speed), acceleration=float(acceleration), phase=SpeedSetpoint.PHASE_HOLD)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._setpoints[rig].publish(msg)

    def inject(self, rig: str, spec: str) -> None:
        """Send ``spec`` to the rig's inject_fault; a refusal is a warning on stderr (the log
        holds faults as the simulator announces them, so a refused one is never logged)."""
        future = self._inject[rig].call_async(InjectFault.Request(spec=spec))
        future.add_done_callback(lambda f, rig=rig, spec=spec: self._on_injected(rig, spec, f))

    def set_pace(self, rig: str, real_time_factor: float) -> None:
        """Set the rig's simulator ``real_time_factor`` (simulated s per wall s; 0: max)."""
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(real_time_factor))
        future = self._parameters[rig].call_async(SetParameters.Request(
            parameters=[Parameter(name="real_time_factor", value=value)]))
        future.add_done_callback(lambda f, rig=rig: self._on_pace(rig, f))

    def take(self) -> list[Heard]:
        """The events heard since the last call, in arrival order."""
        out = []
        while self._heard:
            out.append(self._heard.popleft())
        return out

    def caught_up(self, rig: str, consumer: str, reference: str = "analysis") -> bool:
        """``consumer`` (the recorder) has taken every probe block ``reference`` has (probe_progress)."""
        return self.consumers.get((rig, consumer), 0) >= self.consumers.get((rig, reference), 0)

    def rig_of_status(self, name: str) -> str | None:
        """The rig of this client a status ``NAME/...`` belongs to (the longest match), else None."""
        matches = [r for r in self.rigs if name.startswith(r + "/")]
        return max(matches, key=len) if matches else None

    # --- callbacks ---------------------------------------------------------------------------

    def fault_count(self, rig: str) -> int:
        """FaultEvents the rig published but wear steps (a timed fault's end counts too)."""
        return self._faults[rig]

    def _on_fault(self, rig: str, msg: FaultEvent) -> None:
        if msg.kind == "wear":   # the rig's slow degradation, not a fault to detect: its own event
            self._heard.append(Heard(seconds(msg.header.stamp), rig, "wear", {
                "spec": msg.spec, "speed": float(msg.speed), "description": msg.description}))
            return
        self._faults[rig] += 1
        self._heard.append(Heard(seconds(msg.header.stamp), rig, "fault", {
            "kind": msg.kind, "spec": msg.spec, "active": bool(msg.active), "speed": float(msg.speed),
            "description": msg.description}))

    def _on_progress(self, rig: str, msg: ConsumerProgress) -> None:
        key = (rig, msg.consumer)
        self.consumers[key] = max(self.consumers.get(key, 0), int(msg.next_sequence))
        if msg.consumer == "analysis" and msg.next_sequence > 0:
            self.first_taken.setdefault(rig, time.monotonic())

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            rig = self.rig_of_status(status.name)
            if rig is None:
                continue
            self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
            level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
            previous = self.levels.get(status.name)
            if level != previous:
                self.levels[status.name] = level
                self._heard.append(Heard(self.sim_time(rig) or 0.0, rig, "diagnostics", {
                    "status": status.name, "level": level, "level_name": LEVELS.get(level, str(level)),
                    "previous": previous, "message": status.message, "hardware_id": status.hardware_id}))

    def _on_pace(self, rig: str, future) -> None:
        response = future.result()
        if response is not None and not all(r.successful for r in response.results):
            print(f"ersfd-rig fleet: warning: {rig} refused its real_time_factor: "
                  f"{'; '.join(r.reason for r in response.results)}", file=sys.stderr)

    def _on_injected(self, rig: str, spec: str, future) -> None:
        response = future.result()
        if response is not None and not response.accepted:
            print(f"ersfd-rig fleet: warning: {rig} refused {spec!r}: {response.message}", file=sys.stderr)

    # --- lifetime ----------------------------------------------------------------------------

    def close(self) -> None:
        """Stop spinning and destroy the node and its context; a callback that hangs leaves them
        to the process's exit with a warning (:meth:`~ersfd_rig.ros.spin_thread.SpinThread.close`)."""
        self._spin.close()

    def __enter__(self) -> "FleetClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
