"""The simulator node: the rig integrated in simulated time (``physics.integrator.Simulation``).

Publishes, per block of ``block_duration`` simulated seconds (with ``block_wall_period`` > 0, of
a whole number of them that spans about that wall time at the pace the rig runs, so fast runs
send fewer, longer blocks):
    ``probes`` (ersfd_msgs/ProbeBlock): an X/Y proximity-probe pair at each ``probes:`` station of
    the rig file, sampled at ``sample_rate``: reading = projection of the station displacement on
    the probe axis (``angle_x_deg``/``angle_y_deg`` from +x towards +y) + slow-roll runout
    ``runout cos(phi - angle)`` (a 1X pattern fixed to the shaft, keyphasor at phi = 0 mod 2 pi)
    + white noise of rms ``noise``; with the per-sample unwrapped spin angle phi and speed omega.
    ``/clock`` (rosgraph_msgs/Clock, the block's end time) and ``rig_state`` (ersfd_msgs/RigState)
    after the block that ends at or after each ``clock_period`` / ``state_period`` simulated
    seconds (default 0.1 s each: every 5th block of 20 ms), RigState also at least every 0.1 wall
    seconds (a slow run still reports). Every other node runs on sim time from /clock. Each
    message costs every subscriber a Python callback, so the sim time that the nodes see
    advances in steps of ``clock_period`` rather than per block (docs/design.md, Message rates).
    ``bearing_forces`` (ersfd_msgs/BearingForces): a block of force samples, one sample every
    ``1 / force_rate`` simulated seconds (default 50 Hz) on one grid across blocks, published
    after the probe block that ends at or after each ``force_period`` (default 0.1 s: 5 samples
    per message, so forces cost the subscribers far fewer wake-ups than the probe blocks do):
    forces on the shaft (the negated support reactions and film force), F_r,
    F_t (eq. 10-11), eccentricity, whirl rate, ring contact state, rub and the running count of
    rub events (rising edges of the 10 kHz contact flag).

With ``standard_topics`` (default on), the same data in standard types for tools without
ersfd_msgs (``nodes.monitoring``): ``forces/support1`` .. ``forces/support3`` and
``forces/damper_film`` (geometry_msgs/WrenchStamped, N, the last sample of each BearingForces
block, frame ids ``support1`` .. ``support3``, ``damper``) and ``probe_voltages``
(sensor_msgs/JointState: per channel the probe output gap_voltage - sensitivity x displacement
[V], mean over the block, with every RigState). ``/diagnostics`` (diagnostic_msgs/DiagnosticArray)
every ``diagnostics_period`` wall s (default 1): ``simulator`` (integrator status, achieved vs
requested real-time factor, lag behind the pace) and ``damper`` (eccentricity ratio, ring contact
state, rub events; WARN while rubbing or after a new rub event).

Faults (``physics.faults``): the ``faults`` parameter (specs, e.g. from ``run-up --fault``) and
the ``inject_fault`` service (ersfd_msgs/srv/InjectFault) schedule them; each is applied before
the block in which its trigger is met and published on ``fault_events`` (ersfd_msgs/FaultEvent,
reliable, transient local, depth 100, so the recorder has every one). Blade loss, rub and oil
loss change the integrated rig (``Simulation.change_parameters``); a probe fault changes that
channel's readings; during a keyphasor loss ``shaft_angles`` and ``shaft_speeds`` are empty.

Subscribes ``speed_setpoint`` (ersfd_msgs/SpeedSetpoint): omega ramps at ``acceleration`` towards
``speed`` and holds it. ``acceleration = 0`` (beyond the message's "> 0") means *hold the speed
the rig has when the set-point arrives* (the ramp controller's cancel). Invalid set-points
(non-finite or negative) are ignored with a warning.

Back-pressure (:mod:`ersfd_rig.pacing.back_pressure`): with ``required_consumers`` set (the run-up sets the
analysis node and, when recording, the recorder), the simulator starts when each of them has
reported on ``probe_progress`` and never integrates block ``s`` before each has taken every block
before ``s - window_blocks``: no block is lost on the way to them, at any pace. Other subscribers
are not waited for. ``/diagnostics`` status ``simulator`` (every 0.5 s wall) says the pace asked
and achieved and how long it waited for each required consumer (``held_back_by``: the longest).

Pacing (:mod:`ersfd_rig.pacing.simulator_pacing`: block lengths, cadences, the real-time pace):
simulated time runs at most ``real_time_factor`` times faster than the wall clock (0: as fast as
the integrator and the required consumers go). A simulator starved of CPU for more than 0.1 s
runs on from where it is rather than bursting to catch up (which would flood the subscribers).
RigState.real_time_factor reports the factor achieved over the last second.

Namespaces (:mod:`ersfd_rig.recording.rig_namespace`): every name above but ``/clock`` and
``/diagnostics`` is relative and moves with ``-r __ns:=/NAME``; ``/clock`` is remapped per rig
(``-r /clock:=/NAME/clock``, what the launcher does: each rig keeps its own simulated time), and
the statuses on ``/diagnostics`` become ``NAME/simulator`` and ``NAME/damper`` with hardware_id
``ersfd_rig/NAME``.

On a DivergenceError the node stops publishing probes, publishes RigState STATUS_DIVERGED with
the reason, logs an error and stays alive (parameters and the last state remain inspectable).
Nothing published is NaN.

Parameters (every one with a described range; rig_file, rig_overrides, damper_type, sample_rate,
block_duration, initial_speed, start, rtol and seed are read-only): see :meth:`Simulator.__init__`.
"""
from __future__ import annotations

import array
import math
import threading
import traceback

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as SteadyClock, ClockType
from rosgraph_msgs.msg import Clock

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from ersfd_msgs.msg import BearingForces, ConsumerProgress, FaultEvent, ProbeBlock, RigState, SpeedSetpoint
from ersfd_msgs.srv import InjectFault
from ersfd_rig.nodes import monitoring
from ersfd_rig.pacing.back_pressure import DEFAULT_WINDOW_BLOCKS, ConsumerWindow
from ersfd_rig.pacing.force_sampling import ForceSampler
from ersfd_rig.pacing.simulator_pacing import AchievedRate, BlockSizer, Cadence, RealTimePace, samples_per_block
from ersfd_rig.physics.integrator import DEFAULT_RTOL, MAX_SAMPLE_RATE, DivergenceError, Simulation
from ersfd_rig.physics.faults import FaultSchedule
from ersfd_rig.physics.parameters import ParameterError
from ersfd_rig.physics.probes import ProbeModel
from ersfd_rig.recording import rig_namespace
from ersfd_rig.ros.draining_subscription import create_draining_subscription
from ersfd_rig.ros.heap_reserve import MAX_RESERVE, keep_heap
from ersfd_rig.ros.lean_node import LeanNode
from ersfd_rig.ros.message_fields import duration_msg, finite, finite_array, float_array, time_msg
from ersfd_rig.ros.node_process import run
from ersfd_rig.ros.parameters import declare
from ersfd_rig.ros.qos_profiles import (EVENT_QOS, LATCHED_QOS, PROBE_QOS, PROBE_QUEUE_DEPTH, PROGRESS_SUBSCRIPTION_QOS,
                                         STATE_QOS)
from ersfd_rig.ros.rig_parameters import declare_rig

FRAME_ID = "rig"
STATE_MAX_WALL = 0.1  # s (wall): below real time RigState still comes this often (a block permitting)
WRENCH_TOPICS = ("support1", "support2", "support3", "damper_film")   # forces/<name>
WRENCH_FRAMES = ("support1", "support2", "support3", "damper")
MAX_WINDOW = PROBE_QUEUE_DEPTH - 100   # blocks: below the probes' queue depth, so no block in flight is overwritten
SAMPLE_RATE = 10_000.0   # Hz: the probes' default sample rate
BLOCK_DURATION = 0.02    # s (simulated): the default block
MAX_BLOCK_FACTOR = 100    # block_durations: the default longest block (2 s, reached from 100x on)


class Simulator(LeanNode):
    """Integrates the rig block by block in a worker thread and publishes its signals."""

    def __init__(self, hosted: bool = False, **node_kwargs):
        """``hosted``: a rig host (:mod:`ersfd_rig.nodes.rig_host`) steps this rig with others in
        one batch and calls the node's per-block steps; the node starts no integration thread of
        its own."""
        super().__init__("simulator", **node_kwargs)
        self.hosted = hosted
        self.params = declare_rig(self)
        start = self._declare_parameters()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._build_rig(**start)
        self._create_interfaces()
        self.get_logger().info(f"rig: damper {self.params.damper.type}, {len(self.probe_model.channel_names)} "
                               f"probe channels at {self.sample_rate:g} Hz, blocks of {self.samples_per_block}, "
                               f"real-time factor {self.real_time_factor:g}")
        if not hosted:
            self._worker.start()

    def _declare_parameters(self) -> dict:
        """Declare the node's parameters; return the read-only start settings (see the module docstring)."""
        self.sample_rate = declare(self, "sample_rate", SAMPLE_RATE, "probe sample rate, Hz", 100.0,
                                   MAX_SAMPLE_RATE, read_only=True)
        self.block_duration = declare(self, "block_duration", BLOCK_DURATION, "simulated time per probe block, s",
                                      1e-3, 1.0, read_only=True)
        self.force_rate = declare(self, "force_rate", 50.0, "bearing-force samples per simulated second, Hz",
                                  0.1, MAX_SAMPLE_RATE)
        periods = {name: declare(self, name, 0.1, f"simulated time between {what}, s (at least one probe block)",
                                 0.0, 10.0)
                   for name, what in (("force_period", "BearingForces blocks"), ("state_period", "RigState messages"),
                                      ("clock_period", "/clock messages"))}
        self.real_time_factor = declare(self, "real_time_factor", 1.0, "simulated seconds per wall second, "
                                        "at most; 0 = as fast as the required consumers allow", 0.0, 10_000.0)
        required = declare(self, "required_consumers", [""], "consumers (ConsumerProgress.consumer) the "
                           "simulator waits for, never more than window_blocks ahead; empty: none", read_only=True)
        window = declare(self, "window_blocks", DEFAULT_WINDOW_BLOCKS, "probe blocks (of whatever length) the "
                         "simulator may run ahead of the slowest required consumer", 1, MAX_WINDOW, read_only=True)
        self.gate = ConsumerWindow(tuple(required), window)
        block_wall_period = declare(self, "block_wall_period", 0.0, "wall time one probe block should "
                                    "span, s: the block grows with the pace (whole block_durations, at most "
                                    "max_block_factor of them); 0: always block_duration", 0.0, 1.0)
        max_block_factor = declare(self, "max_block_factor", MAX_BLOCK_FACTOR, "longest probe block, in block_durations",
                                   1, 100, read_only=True)
        heap_reserve = declare(self, "heap_reserve", 0, "bytes of heap taken at start for the probe blocks "
                               "in flight (ros.heap_reserve; glibc); 0: the C library's defaults", 0,
                               MAX_RESERVE, read_only=True)
        if not self.hosted:   # a rig host's heap is the host's
            keep_heap(heap_reserve)
        initial_speed = declare(self, "initial_speed", 0.0, "spin speed at start, rad/s", 0.0, 1e5, read_only=True)
        start = declare(self, "start", "orbit", "initial state: rest | orbit (steady linear orbit at "
                        "initial_speed)", read_only=True)
        rtol = declare(self, "rtol", DEFAULT_RTOL, "integrator relative tolerance", 1e-12, 1e-3, read_only=True)
        seed = declare(self, "seed", 0, "seed of the probe noise", 0, 2**31 - 1, read_only=True)
        self.standard_topics = declare(self, "standard_topics", True, "also publish forces/* (WrenchStamped) and "
                                  "probe_voltages (JointState) for tools without ersfd_msgs", read_only=True)
        self.diagnostics_period = declare(self, "diagnostics_period", 1.0, "wall time between diagnostics, s",
                                          0.05, 60.0, read_only=True)
        self._fault_specs = [f for f in declare(self, "faults", [""], "faults to inject, physics.faults specs, "
                                                "e.g. blade_loss:delta=2e-3,angle=60@speed=115", read_only=True) if f]
        self.samples_per_block = samples_per_block(self.sample_rate, self.block_duration)
        self.block_sizer = BlockSizer(self.samples_per_block, self.block_duration, max_block_factor, block_wall_period)
        if start not in ("rest", "orbit"):
            raise ValueError(f"parameter start = {start!r}; allowed: rest, orbit")
        return dict(start=start, initial_speed=initial_speed, rtol=rtol, seed=seed, **periods)

    def _build_rig(self, start: str, initial_speed: float, rtol: float, seed: int, force_period: float,
                   state_period: float, clock_period: float) -> None:
        """The simulation, the probes and the per-run state of the published streams."""
        self.probe_model = ProbeModel(self.params, seed)
        self.sim = Simulation(self.params, start=start, omega0=initial_speed, rtol=rtol)
        self.start_settings = (start, initial_speed, rtol)   # a rig host builds its batch from these
        self.faults = FaultSchedule(self.params, self.probe_model.channel_names)
        for spec in self._fault_specs:
            self.faults.add(spec)
        self.damper_type = RigState.DAMPER_SFD if self.params.damper.type == "sfd" else RigState.DAMPER_ERSFD
        self._command = (initial_speed, 0.0)   # (target speed rad/s, acceleration rad/s^2)
        self._forces = ForceSampler()          # force samples not yet published, rub events so far
        self._sequence = 0
        self._diverged: str | None = None
        self._achieved = AchievedRate()
        self.blocks_published = 0
        half_sample = 0.5 / self.sample_rate
        self._state_cadence = Cadence(state_period, half_sample, STATE_MAX_WALL)
        self._clock_cadence = Cadence(clock_period, half_sample)
        self._force_cadence = Cadence(force_period, half_sample)

    def _create_interfaces(self) -> None:
        """The reusable probe message, publishers, the set-point subscription and the worker thread."""
        pm = self.probe_model
        # The per-block message: the channel description is set once, the signals per block
        # (publish() serializes synchronously, so the one object can be refilled).
        self._probe_msg = ProbeBlock(sample_rate=self.sample_rate, station_names=pm.station_names,
                                     channel_names=pm.channel_names, axial_positions=pm.axial_positions,
                                     orientations=pm.orientations.tolist(), sensitivities=pm.sensitivities,
                                     gap_voltages=pm.gap_voltages, keyphasor_angle=0.0)
        self._probe_msg.header.frame_id = FRAME_ID
        self.probe_pub = self.create_publisher(ProbeBlock, "probes", PROBE_QOS)
        self.force_pub = self.create_publisher(BearingForces, "bearing_forces", PROBE_QOS)
        self.state_pub = self.create_publisher(RigState, "rig_state", STATE_QOS)
        self.clock_pub = self.create_publisher(Clock, "/clock", STATE_QOS)
        self.wrench_pubs = self.voltage_pub = None
        if self.standard_topics:
            self.wrench_pubs = [self.create_publisher(WrenchStamped, f"forces/{name}", STATE_QOS)
                                for name in WRENCH_TOPICS]
            self.voltage_pub = self.create_publisher(JointState, "probe_voltages", STATE_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATE_QOS)
        self.fault_pub = self.create_publisher(FaultEvent, "fault_events", EVENT_QOS)
        self.create_service(InjectFault, "inject_fault", self._on_inject_fault)
        self._health = dict(status=RigState.STATUS_IDLE, message="", eps=0.0, contact=0, events=0, lag=0.0)
        self._reported_events = 0
        self.create_timer(self.diagnostics_period, self._publish_diagnostics,
                          clock=SteadyClock(clock_type=ClockType.STEADY_TIME))
        self.create_subscription(SpeedSetpoint, "speed_setpoint", self._on_setpoint, LATCHED_QOS)
        # the reports of all consumers in one wake-up (no coalescing wait: set-points share the thread)
        create_draining_subscription(self, ConsumerProgress, "probe_progress", self._on_progress,
                                     PROGRESS_SUBSCRIPTION_QOS, coalesce=0.0)
        self._stop = threading.Event()
        self._pace_reset = threading.Event()
        self._worker = threading.Thread(target=self._loop, name="simulator", daemon=True)

    # --- inputs ------------------------------------------------------------------------------

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "force_rate" and p.value > self.sample_rate:
                return SetParametersResult(successful=False, reason=(
                    f"force_rate = {p.value:g} Hz exceeds sample_rate = {self.sample_rate:g} Hz"))
        for p in params:
            if p.name == "force_rate":
                self.force_rate = float(p.value)
            elif p.name == "force_period":
                self._force_cadence.period = float(p.value)
            elif p.name == "state_period":
                self._state_cadence.period = float(p.value)
            elif p.name == "clock_period":
                self._clock_cadence.period = float(p.value)
            elif p.name == "block_wall_period":
                self.block_sizer.wall_period = float(p.value)
            elif p.name == "real_time_factor":
                self.real_time_factor = float(p.value)
                self._pace_reset.set()
        return SetParametersResult(successful=True)

    def _on_progress(self, msg: ConsumerProgress) -> None:
        self.gate.update(msg.consumer, msg.next_sequence, msg.blocks_taken)

    def _pace_values(self) -> dict:
        """The back-pressure's part of status ``simulator``: whom it waits for and how long it did."""
        values = {"required_consumers": ",".join(self.gate.required), "held_back_by": self.gate.most_waited_for()}
        for state in self.gate.consumers.values():
            values[f"waited_s.{state.name}"] = round(state.waited, 3)
            values[f"next_sequence.{state.name}"] = -1 if state.next_sequence is None else state.next_sequence
        return values

    def _wait_for_consumers(self) -> bool:
        """Hold the next block until the required consumers allow it (False: the node is stopping)."""
        if not self.gate.required:
            return True
        if self._sequence == 0:   # the first block: every required consumer there and matched
            self.get_logger().info(f"waiting for the required consumers: {', '.join(self.gate.required)}")
            while not (self.gate.all_heard() and
                       self.probe_pub.get_subscription_count() >= len(self.gate.required)):
                if self._stop.wait(0.02) or not self.context.ok():
                    return False
            self.get_logger().info("required consumers ready; the simulation starts")
        held = self.gate.wait_for(self._sequence, self._stop)
        if held is not None:
            self._pace_reset.set()   # the wait is not lag to catch up on
        return not self._stop.is_set()

    def _on_setpoint(self, msg: SpeedSetpoint) -> None:
        if not (math.isfinite(msg.speed) and msg.speed >= 0 and math.isfinite(msg.acceleration)
                and msg.acceleration >= 0):
            self.get_logger().warning(f"ignored speed set-point: speed = {msg.speed!r} rad/s must be finite "
                                      f">= 0 and acceleration = {msg.acceleration!r} rad/s^2 finite >= 0")
            return
        if msg.acceleration == 0.0:   # hold: stop the ramp where the rig is when the set-point lands
            self._command = (0.0, 0.0)
        else:
            self._command = (float(msg.speed), float(msg.acceleration))
        if msg.phase == SpeedSetpoint.PHASE_RAMP:
            self.faults.ramp_started(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)

    def _on_inject_fault(self, request, response):
        try:
            fault = self.faults.add(request.spec)
        except ParameterError as exc:
            response.accepted, response.message = False, str(exc)
            return response
        when = {"": "now", "time": f"at {fault.trigger_value:g} s after the ramp begins",
                "speed": f"at {fault.trigger_value:g} rad/s"}[fault.trigger]
        response.accepted, response.message = True, f"{fault.describe()}, {when}"
        self.get_logger().info(f"fault scheduled: {response.message}")
        return response

    def _apply_faults(self) -> None:
        """Fire the faults due before the next block: publish their events, switch the rig."""
        events, params = self.faults.step(self.sim.time, self.sim.speed[0])
        for event in events:
            msg = FaultEvent(kind=event.fault.kind, spec=event.fault.spec, speed=finite(event.speed),
                             active=event.active,
                             description=event.fault.describe() + ("" if event.active else " (ended)"))
            msg.header.stamp = time_msg(round(event.t * 1e9))
            self.fault_pub.publish(msg)
            self.get_logger().warning(f"fault at t = {event.t:.3f} s, {event.speed:.2f} rad/s: {msg.description}")
        if params is not None:
            self.sim.change_parameters(params)

    # --- the integration loop ----------------------------------------------------------------

    def _loop(self) -> None:
        try:
            self._integrate()
        except Exception as exc:  # a bug, not a rig state: report it as STATUS_ERROR and stay inspectable
            if not self.context.ok():
                return
            self._failure = (RigState.STATUS_ERROR, f"{type(exc).__name__}: {exc}")
            self.get_logger().error(f"simulation stopped:\n{traceback.format_exc()}")
            while not self._stop.wait(0.5) and self.context.ok():
                self._publish_state(*self._failure)

    def _integrate(self) -> None:
        pace = RealTimePace(self.sim.time)
        while not self._stop.is_set():
            if self._diverged is not None:
                self._stop.wait(0.5)
                if self.context.ok():
                    self._publish_state(RigState.STATUS_DIVERGED, self._diverged)
                continue
            if not self._wait_for_consumers():
                return
            if self._pace_reset.is_set():
                self._pace_reset.clear()
                pace.restart(self.sim.time)
            target, accel = self._command
            self._apply_faults()
            samples = self.block_sizer.samples(self.real_time_factor, self.sim.time, lambda: self.faults.next_change(
                self.sim.time, self.sim.speed[0], target, accel))
            try:
                chunk = self.sim.advance(samples / self.sample_rate, target, accel,
                                         self.sample_rate, stations=self.probe_model.stations)
            except DivergenceError as exc:
                self._diverged = str(exc)
                self.get_logger().error(f"integration diverged; probes stopped: {exc}")
                continue
            if not self.context.ok():
                return  # SIGINT shut the context down: the node is closing
            self._publish_block(chunk)
            rtf = self.real_time_factor
            if rtf > 0:
                delay = pace.delay(self.sim.time, rtf)
                self._health["lag"] = pace.lag
                if delay > 0:
                    self._stop.wait(delay)
            self.block_sizer.turn_ended(samples / self.sample_rate)   # a whole turn, waits included

    def _publish_block(self, chunk) -> None:
        pm = self.probe_model
        x = self.faults.probe_readings(pm.readings(chunk.stations, chunk.phi), pm.gap_voltages, pm.sensitivities)
        if not (np.isfinite(x).all() and np.isfinite(chunk.phi).all() and np.isfinite(chunk.omega).all()):
            self._diverged = f"non-finite probe signal at t = {chunk.t[0]:.6g} s"
            self.get_logger().error(self._diverged)
            return
        msg = self._probe_msg
        msg.sequence = self._sequence
        msg.samples_per_channel = x.shape[1]
        msg.header.stamp = time_msg(round(chunk.t[0] * 1e9))
        msg.displacements = float_array(x)
        lost = self.faults.keyphasor_lost   # no once-per-turn reference: no angle, no speed
        msg.shaft_angles = float_array(() if lost else chunk.phi)
        msg.shaft_speeds = float_array(() if lost else chunk.omega)
        self.probe_pub.publish(msg)
        self._sequence += 1
        self.blocks_published += 1
        t_end = float(chunk.t[-1])
        self._publish_forces(chunk, t_end)
        if self._clock_cadence.due(t_end):
            self.clock_pub.publish(Clock(clock=time_msg(round(t_end * 1e9))))
        if self._state_cadence.due(t_end):
            self._publish_state(RigState.STATUS_RUNNING, "", chunk)
            if self.voltage_pub is not None:
                pm = self.probe_model
                volts = np.asarray(pm.gap_voltages) - np.asarray(pm.sensitivities) * x.mean(axis=1)
                self.voltage_pub.publish(monitoring.named_values(pm.channel_names, volts, round(t_end * 1e9), FRAME_ID))

    def _publish_forces(self, chunk, t_end: float) -> None:
        """Sample this chunk's forces every ``1 / force_rate`` s of simulated time (one grid across
        chunks) and publish the samples gathered so far as one BearingForces block at the end of
        every ``force_period``."""
        self._forces.add(chunk, max(1, int(round(self.sample_rate / self.force_rate))))
        if self._forces.parts and self._force_cadence.due(t_end):
            last = self._forces.parts[-1]
            self.force_pub.publish(self._force_message(self._forces.take()))
            if self.wrench_pubs is not None:
                self._publish_wrenches(last)

    def _publish_wrenches(self, last: dict) -> None:
        """The last force sample of a block as one WrenchStamped per support and for the film."""
        stamp = round(float(last["t"][-1]) * 1e9)
        forces = [tuple(last["support"][-1, i]) for i in range(3)] + [(last["fx"][-1], last["fy"][-1])]
        for pub, frame, (fx, fy) in zip(self.wrench_pubs, WRENCH_FRAMES, forces):
            pub.publish(monitoring.wrench(frame, stamp, fx, fy))

    def _force_message(self, cat: dict) -> BearingForces:
        """The BearingForces block of the samples gathered since the last one (``ForceSampler.take``)."""
        support = finite_array(cat["support"])                        # (n, 3, 2) N
        msg = BearingForces(
            sample_rate=self.force_rate, samples=cat["t"].size,
            support_force_x=float_array(support[:, :, 0]), support_force_y=float_array(support[:, :, 1]),
            damper_force_radial=float_array(finite_array(cat["fr"])),
            damper_force_tangential=float_array(finite_array(cat["ft"])),
            damper_force_x=float_array(finite_array(cat["fx"])), damper_force_y=float_array(finite_array(cat["fy"])),
            eccentricity=float_array(finite_array(cat["e"])),
            eccentricity_ratio=float_array(finite_array(cat["eps"])),
            whirl_rate=float_array(finite_array(cat["whirl"])),
            damper_displacement_x=float_array(finite_array(cat["journal"][:, 0])),
            damper_displacement_y=float_array(finite_array(cat["journal"][:, 1])),
            ring_displacement_x=float_array(finite_array(cat["ring"][:, 0])),
            ring_displacement_y=float_array(finite_array(cat["ring"][:, 1])),
            seepage_velocity=float_array(finite_array(cat["vd"])),
            contact_state=array.array("B", cat["state"].astype(np.uint8).tobytes()),
            rub=cat["rub"].tolist(), rub_force=float_array(finite_array(cat["rub_force"])),
            contact_event_count=array.array("Q", cat["events"].astype(np.uint64).tobytes()))
        msg.header.stamp = time_msg(round(float(cat["t"][0]) * 1e9))
        msg.header.frame_id = FRAME_ID
        return msg

    def _publish_state(self, status: int, message: str, chunk=None) -> None:
        omega, alpha, phi = self.sim.speed
        msg = RigState(sim_time=duration_msg(round(self.sim.time * 1e9)), speed=finite(omega),
                       acceleration=finite(alpha), shaft_angle=finite(phi),
                       real_time_factor=finite(self._achieved.update(self.sim.time)), damper_type=self.damper_type,
                       contact_event_count=self._forces.contact_events, status=status, message=message)
        if chunk is not None:
            msg.contact_state = int(chunk.film_state[-1])
            msg.eccentricity_ratio = finite(chunk.film_eps[-1])
        self._health.update(status=status, message=message, eps=msg.eccentricity_ratio, contact=msg.contact_state,
                            events=self._forces.contact_events, rtf=msg.real_time_factor, sim_time=self.sim.time)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.state_pub.publish(msg)

    def _publish_diagnostics(self) -> None:
        """``simulator`` and ``damper`` statuses (every ``diagnostics_period`` of wall time)."""
        h = dict(self._health)
        names = {v: k.removeprefix("STATUS_").lower() for k, v in vars(RigState).items() if k.startswith("STATUS_")}
        simulator = monitoring.simulator_status(
            names.get(h["status"], h["status"]), h["message"],
            stopped=h["status"] in (RigState.STATUS_DIVERGED, RigState.STATUS_ERROR),
            running=h["status"] == RigState.STATUS_RUNNING, achieved=h.get("rtf", 0.0),
            requested=self.real_time_factor, lag=h["lag"], sim_time=h.get("sim_time", 0.0),
            values={"blocks_published": self.blocks_published, **self._pace_values()})
        new_events = h["events"] - self._reported_events
        self._reported_events = h["events"]
        damper = monitoring.damper_status(self.params.damper.type, h["eps"], h["contact"], self._forces.last_contact,
                                          h["events"], new_events)
        rig = rig_namespace.from_node_namespace(self.get_namespace())
        msg = DiagnosticArray(status=monitoring.for_rig([simulator, damper], rig))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)

    def close(self) -> None:
        """Stop the integration thread (called before the node is destroyed)."""
        self._stop.set()
        if self._worker.is_alive():
            self._worker.join(timeout=5.0)
        try:
            self._publish_state(RigState.STATUS_STOPPED, "shut down")
        except Exception:  # the context may already be shut down by SIGINT; nothing left to tell
            pass


def main(args=None) -> int:
    return run(Simulator, args)


if __name__ == "__main__":
    raise SystemExit(main())
