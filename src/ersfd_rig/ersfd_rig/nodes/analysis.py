"""The analysis node: probe blocks in, the amplitude-frequency (Bode) curve and the run views out.

Subscribes
    ``probes`` (ersfd_msgs/ProbeBlock): fed to a :class:`~ersfd_rig.analysis.session.RunUpSession`,
    whose :class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` order-tracks 1X/2X per revolution on a
    speed grid and counts lost blocks from ``sequence`` (``ersfd-rig analyze`` runs the same
    session on a recording, so live and offline results are equal).
    ``speed_setpoint`` (ersfd_msgs/SpeedSetpoint): the run's curve starts at the stamp of the first
    PHASE_RAMP set-point after another phase (the spin-up to the start speed is not part of it).
    ``bearing_forces`` (ersfd_msgs/BearingForces): forces, eccentricity and rub events for the views.
    ``fault_events`` (ersfd_msgs/FaultEvent): injected faults, logged in the views. Probe blocks
    without shaft angles (keyphasor lost) pause the curve (``RunUpSession``) and say so on
    ``/diagnostics`` (status ``analysis``: WARN "keyphasor lost: 1X curve paused").
Publishes
    ``amplitude_frequency_curve`` (ersfd_msgs/AmplitudeFrequencyCurve, reliable, TRANSIENT_LOCAL,
    depth 1): the measured curve with its critical speeds (API 684 half-power AF; separation
    margin against the rig's ``operation.speed_range``) and the harmonic-balance steady-state
    theory curve of every probe station (``physics.steady_state``, computed once at start): every
    root, with the ones a slow run-up / run-down follows marked (``ersfd-rig run-up`` rebuilds
    its per-channel theory from them, ``analysis.theory.theory_from_stations``), and the block
    counts behind it (the ``analysis`` status's, in the same message).
    Published every ``curve_period`` (wall s, default 0.2) when new revolutions arrived, but never
    more often than every 5 times the time one curve takes to compute (a long curve must not
    starve the probe subscription).
    ``header.stamp`` is the simulated time of the newest sample the curve includes.
    ``amplitude_frequency_curve_updates`` (ersfd_msgs/AmplitudeFrequencyCurveUpdate, reliable,
    depth 100): the grid cells the newest revolutions changed, right after the probe blocks that
    completed them are taken (at most every ``update_period`` wall s, default 0.01, and just
    before every full curve), as map_updates is to /map: the fast path for a client that follows
    the curve live. Merging the updates up to a full curve's stamp gives that curve exactly.
    ``probe_progress`` (ersfd_msgs/ConsumerProgress): how far it has taken the probe blocks, for
    the simulator's back-pressure (``ersfd_rig.pacing.back_pressure``), as consumer ``analysis``.
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), with every curve: status ``analysis`` with
    the run's block counts (``blocks_received``, ``blocks_lost``, ``samples_received``,
    ``first_sequence``, ``last_sequence``, ``revolutions``) since the curve started, and
    ``rejected_blocks``: probe or force blocks dropped as malformed (each logged), since start;
    also at once when the keyphasor is lost or back (a paused curve is not published). Also
    every ``diagnostics_period`` wall s (default 1): a status ``probe <channel>`` per probe
    channel with its overall and 1X levels, speed and ISO 7919 / 20816 zone with the API 670
    alarm (``analysis.probe_monitor``, limits from the rig file's ``monitoring``), STALE when no
    probe block came for ``stale_after`` wall s (default 1.5, so STALE within 2.5 s).
    ``order_tracking`` (sensor_msgs/JointState, with ``standard_topics``, default on): the 1X and
    2X amplitude [um pk-pk] and phase lag [deg] of every channel and the speed [rpm] of the last
    completed revolution, as named numbers (``nodes.monitoring``), with each curve update.
Channels
    The session starts with the rig file's probe channels; a probe block with another channel set
    (a replayed recording of another machine, a DAQ import) makes the node follow the stream: a
    new session, probe monitor and ``order_tracking`` names for the block's channels (with its
    sensitivities and gap voltages), the set-points and faults heard so far fed to it again. When
    those probes are not all at the rig's stations (``analysis.channel_set``) the rig's model is
    not the machine's: no theory curve is published, and the separation margins use
    ``operating_speed_min``/``operating_speed_max`` [rad/s] if given, else none (the rig's
    probes: the rig file's ``operation.speed_range`` unless those are given). The zone limits stay
    the rig file's ``monitoring`` section.
Views
    With ``rrd_path`` set, the Rerun views of the run (Bode with theory, polar, orbits, cascade,
    waveforms, forces, contact) are written there as the run goes, and finished on shutdown;
    ``rerun_serve`` also serves them live on 127.0.0.1:``rerun_port`` (the address is logged).
    The views' Rerun calls run on a worker thread (``views.background``): the probe callback
    hands them over and goes on to the curve update, and the worker starts none while a probe
    block is being taken (``caller_first``: both need the interpreter lock, and the simulator's
    back-pressure waits for the blocks, not for the views), so at max pace the views run in the
    callback's gaps and lag it; when the worker falls far behind (``max_pending`` calls), the
    callback waits for it, so the views slow the run (through ``probe_progress``) rather than lose
    anything.
Memory
    ``heap_reserve`` (B, default 0): heap taken at start (:mod:`ersfd_rig.ros.heap_reserve`) for
    the probe blocks in flight to it and those it holds for a curve restart (``run-up`` sizes it
    from the longest blocks of its factor), so that its RSS is flat over hours; 0: the C
    library's defaults. Not taken in a rig host, whose heap is the host's.

Message fields that the analysis library defines differently from the message comments:
``CriticalSpeed.separation_margin`` is the API 684 margin (curve_features) as a fraction, relative
to the nearer edge of the operating range (negative inside the range; -1 when no range is set);
``AmplitudeFrequencyCurve.operating_speed`` is the lower edge N_min of that range (0: none).
"""
from __future__ import annotations

import contextlib
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import JointState
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from ersfd_msgs.msg import (AmplitudeFrequencyCurve, AmplitudeFrequencyCurveUpdate, BearingForces, CriticalSpeed,
                            FaultEvent, ProbeBlock, ProbeCurve, SpeedSetpoint, TheoryCurve)
from ersfd_rig.analysis.channel_set import NO_RIG_MODEL, is_rig_channel_set
from ersfd_rig.analysis import peaks
from ersfd_rig.analysis.order_tracking import compile_kernels
from ersfd_rig.analysis.probe_monitor import ProbeMonitor
from ersfd_rig.analysis.run_up import CurveUpdate, RunUpResult
from ersfd_rig.analysis.samples import FaultEventSample, ForceSample, ProbeBlockData, SetpointSample
from ersfd_rig.analysis.session import RunUpSession
from ersfd_rig.analysis.theory import StationRoots, TheoryCurves, theory_curves
from ersfd_rig.analysis.vibration_zones import ZoneLimits
from ersfd_rig.nodes import monitoring
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.rig_namespace import HARDWARE_ID
from ersfd_rig.ros.draining_subscription import COALESCE, create_draining_subscription
from ersfd_rig.ros.heap_reserve import MAX_RESERVE, keep_heap
from ersfd_rig.ros.lean_node import LeanNode
from ersfd_rig.ros.message_fields import float_array, time_msg
from ersfd_rig.ros.node_process import freeze_startup_objects, run
from ersfd_rig.ros.parameters import declare
from ersfd_rig.ros.progress_reporter import ProgressReporter
from ersfd_rig.ros.qos_profiles import EVENT_QOS, LATCHED_QOS, PROBE_QOS, SETPOINT_QOS, STATE_QOS
from ersfd_rig.ros.rig_parameters import declare_rig
from ersfd_rig.physics import linear
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.views.background import BackgroundViews

SOURCE = "run_up"
COST_FACTOR = 5.0  # a full curve waits at least this many times its own compute time
UPDATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)


def theory_message(roots: StationRoots) -> TheoryCurve:
    """analysis.theory.StationRoots -> ersfd_msgs/TheoryCurve (every root at one probe station)."""
    return TheoryCurve(method=roots.method, station_name=roots.station, speeds=float_array(roots.speeds),
                       amplitudes=float_array(roots.amplitudes), phases=float_array(roots.phases),
                       stable=list(roots.stable), eccentricities=float_array(roots.eccentricities),
                       run_up=list(roots.run_up), run_down=list(roots.run_down))


def critical_speed_message(c) -> CriticalSpeed:
    """curve_features.CriticalSpeed -> ersfd_msgs/CriticalSpeed (see the module docstring)."""
    return CriticalSpeed(channel_name=c.channel, speed=c.speed, peak_amplitude=c.peak_amplitude,
                         amplification_factor=c.amplification_factor or 0.0,
                         half_power_speed_low=c.n1 if c.n1 is not None else 0.0,
                         half_power_speed_high=c.n2 if c.n2 is not None else 0.0,
                         separation_margin=-1.0 if c.separation is None else c.separation.margin_percent / 100.0)


def probe_curves(channels) -> list[ProbeCurve]:
    """analysis.run_up.ChannelCurve -> ersfd_msgs/ProbeCurve, one per channel."""
    return [ProbeCurve(channel_name=c.name, amplitude_1x=float_array(c.amplitude_1x),
                       phase_1x=float_array(c.phase_1x), amplitude_2x=float_array(c.amplitude_2x),
                       phase_2x=float_array(c.phase_2x)) for c in channels]


def curve_message(result: RunUpResult, theory: list[TheoryCurve], source: str = SOURCE,
                  blocks_paused: int = 0) -> AmplitudeFrequencyCurve:
    """The AmplitudeFrequencyCurve message of an analysis result (stamp: its last sample), with
    its block counts and ``blocks_paused``, the analyzer's blocks without shaft angles."""
    msg = AmplitudeFrequencyCurve(source=source, speeds=float_array(result.speeds), theory=theory,
                                  revolutions=result.revolutions, blocks_received=result.blocks_received,
                                  blocks_lost=result.blocks_lost, samples_received=result.samples_received,
                                  blocks_paused=blocks_paused)
    if result.t_end is not None:
        msg.header.stamp = time_msg(round(result.t_end * 1e9))
    msg.channels = probe_curves(result.channels)
    msg.critical_speeds = [critical_speed_message(c) for c in result.critical_speeds]
    msg.operating_speed = result.operating_range[0] if result.operating_range else 0.0
    return msg


def update_message(update: CurveUpdate, source: str = SOURCE) -> AmplitudeFrequencyCurveUpdate:
    """The AmplitudeFrequencyCurveUpdate message of an analyzer's changed cells (stamp: its last sample)."""
    msg = AmplitudeFrequencyCurveUpdate(
        source=source, sequence=update.sequence, speed_resolution=update.speed_resolution,
        cells=update.cells.tolist(), speeds=float_array(update.speeds),
        revolution_counts=update.counts.tolist(), revolutions=update.revolutions,
        channels=probe_curves(update.channels))
    if update.t_end is not None:
        msg.header.stamp = time_msg(round(update.t_end * 1e9))
    return msg


class Analysis(LeanNode):
    """Runs a RunUpSession on the probe stream, publishes the latched curve, writes the views."""

    def __init__(self, hosted: bool = False, **node_kwargs):
        """``hosted``: one of many rigs' analysis nodes in one process (:mod:`ersfd_rig.nodes.rig_host`):
        its subscriptions never sleep to coalesce a burst, since the one executor serves every rig."""
        super().__init__("analysis", **node_kwargs)
        self._coalesce = 0.0 if hosted else COALESCE
        heap_reserve = declare(self, "heap_reserve", 0, "bytes of heap taken at start for the probe blocks "
                               "in flight and held (ros.heap_reserve; glibc); 0: the C library's defaults", 0,
                               MAX_RESERVE, read_only=True)
        if not hosted:   # a rig host's heap is the host's
            keep_heap(heap_reserve)
        self.params = declare_rig(self)
        self.channel_names = self.params.probe_channels()[0]
        w1 = linear.first_critical_speed(RotorModel.from_parameters(self.params))
        settings = self._declare_parameters(w1)
        overlay = self._solve_theory(*settings["theory"])
        self.views = self._open_views(*settings["views"], overlay)
        self._session_settings = dict(speed_resolution=settings["resolution"], min_prominence=settings["prominence"],
                                      views=self.views,
                                      curve_only=self.views is None)   # nothing here reads orbits or spectra
        # the phase changes of the set-points and the faults so far, for a session the stream's channels
        # make: a set-point in the phase of the one before changes nothing in a session, so few are kept
        self._heard: list = []
        self._taken_until: float | None = None   # s: the newest sample of the probe blocks taken
        self._keyphasor_reported = False          # the keyphasor_lost the last status published said
        op = self.params.operation.speed_range
        rig_range = op if op[0] > 0 else None
        probes = self.params.probes
        self._start_session(self.channel_names, settings["operating_range"] or rig_range,
                            gap_voltages=[p.gap_voltage for p in probes for _ in "xy"],
                            sensitivities=[p.sensitivity for p in probes for _ in "xy"])
        compile_kernels()   # before the probe subscription exists, so no block waits for numba
        peaks.compile_kernels()
        self._create_interfaces()
        self._publish_if_new()

    def _declare_parameters(self, w1: float) -> dict:
        """Declare the node's parameters (read-only ones fixed at start); return the start settings."""
        resolution = declare(self, "speed_resolution", 0.1, "speed grid cell of the measured curve, rad/s",
                             1e-4, 100.0, read_only=True)
        prominence = declare(self, "min_prominence", 0.1, "critical-speed peak prominence, fraction of the "
                             "largest amplitude", 1e-3, 0.999, read_only=True)
        self.curve_period = declare(self, "curve_period", 0.2, "wall time between full curves, s",
                                    1e-3, 10.0)
        self.update_period = declare(self, "update_period", 0.01, "least wall time between curve updates "
                                     "(changed cells), s; 0: after every batch of probe blocks", 0.0, 10.0)
        lo = declare(self, "theory_speed_min", 0.5 * w1, "lowest speed of the theory curve, rad/s",
                     0.0, 1e5, read_only=True)
        hi = declare(self, "theory_speed_max", 1.5 * w1, "highest speed of the theory curve, rad/s",
                     0.0, 1e5, read_only=True)
        points = declare(self, "theory_points", 121, "speeds of the theory curve", 0, 100_000, read_only=True)
        rrd_path = declare(self, "rrd_path", "", "Rerun recording (.rrd) of the run views; empty: none",
                           read_only=True)
        serve = declare(self, "rerun_serve", False, "also serve the views live on 127.0.0.1:rerun_port",
                        read_only=True)
        port = declare(self, "rerun_port", 9876, "port of the live Rerun server", 1, 65535, read_only=True)
        self.standard_topics = declare(self, "standard_topics", True, "also publish order_tracking "
                                       "(sensor_msgs/JointState) for tools without ersfd_msgs", read_only=True)
        self.diagnostics_period = declare(self, "diagnostics_period", 1.0, "wall time between probe "
                                          "diagnostics, s", 0.05, 60.0, read_only=True)
        self.stale_after = declare(self, "stale_after", 1.5, "wall time without probe blocks after which a probe "
                                   "is STALE, s", 0.1, 60.0)
        op_min = declare(self, "operating_speed_min", 0.0, "N_min of the separation margins, rad/s; 0 (with "
                         "operating_speed_max 0): the rig file's for its probes, none for others", 0.0, 1e5,
                         read_only=True)
        op_max = declare(self, "operating_speed_max", 0.0, "N_max of the separation margins, rad/s (see "
                         "operating_speed_min)", 0.0, 1e5, read_only=True)
        if (op_min or op_max) and not 0.0 < op_min < op_max:
            raise ValueError(f"parameters operating_speed_min = {op_min:g}, operating_speed_max = {op_max:g} "
                             "rad/s: need 0 < min < max (or both 0: not given)")
        if points and not 0.0 < lo < hi:
            raise ValueError(f"parameters theory_speed_min = {lo:g}, theory_speed_max = {hi:g} rad/s: "
                             "need 0 < min < max")
        self.add_on_set_parameters_callback(self._on_set_parameters)
        return dict(resolution=resolution, prominence=prominence, theory=(lo, hi, points),
                    views=(rrd_path, serve, port), operating_range=(op_min, op_max) if op_max else None)

    def _start_session(self, channel_names, operating_range, gap_voltages=None, sensitivities=None) -> None:
        """A new session, probe monitor and order-tracking names for ``channel_names`` (probe output
        ``gap_voltages`` V and ``sensitivities`` V/m per channel for the OK check; None: no check)."""
        session = RunUpSession(channel_names, operating_range=operating_range, **self._session_settings)
        m = self.params.monitoring
        self.monitor = ProbeMonitor(session.channel_names, ZoneLimits.from_parameters(m), gap_voltages=gap_voltages,
                                    sensitivities=sensitivities,
                                    ok_band=None if gap_voltages is None else (m.probe_ok_min, m.probe_ok_max))
        self.session, self.analyzer = session, session.analyzer
        self.channel_names = session.channel_names
        self._order_names = monitoring.order_tracking_names(self.channel_names)
        for sample in self._heard:
            (session.feed_fault if isinstance(sample, FaultEventSample) else session.feed_setpoint)(sample)

    def _follow_stream(self, block: ProbeBlockData, msg: ProbeBlock) -> None:
        """Take the channel set of ``block`` (module docstring, Channels); ValueError if it has none."""
        rig = is_rig_channel_set(block.station_names, block.axial_positions, self.params)
        given = self.get_parameter("operating_speed_max").value
        op = self.params.operation.speed_range
        operating_range = ((self.get_parameter("operating_speed_min").value, given) if given
                           else (op if rig and op[0] > 0 else None))
        n = len(block.channel_names)
        volts = (list(msg.gap_voltages), list(msg.sensitivities))
        if not all(len(v) == n for v in volts):
            volts = (None, None)
        self._start_session(block.channel_names, operating_range, *volts)
        self.theory = self._rig_theory if rig else []
        self._dirty = True
        self.get_logger().info(
            f"probe channels from the stream: {', '.join(self.channel_names)}"
            + ("" if rig else f" (not at the rig's stations: {NO_RIG_MODEL})")
            + ("; operating range " + ("none" if operating_range is None
                                       else f"{operating_range[0]:g}..{operating_range[1]:g} rad/s")))

    def _solve_theory(self, lo: float, hi: float, points: int) -> TheoryCurves | None:
        """The steady-state theory on ``points`` speeds lo..hi rad/s, solved once: ``self.theory`` (the
        messages: every root per station) and the returned overlay of the views (None: no theory)."""
        started = time.monotonic()
        self.theory, overlay = [], None
        if points:
            _, positions, angles = self.params.probe_channels()
            overlay = theory_curves(self.params, np.linspace(lo, hi, points), self.channel_names, positions, angles)
            self.theory = [theory_message(roots) for roots in overlay.stations]
        self._rig_theory = self.theory   # what a stream of the rig's probes gets back after another machine's
        self.get_logger().info(f"theory curve: {points} speeds {lo:.6g}..{hi:.6g} rad/s in "
                               f"{time.monotonic() - started:.2f} s; channels {', '.join(self.channel_names)}")
        return overlay

    def _open_views(self, rrd_path: str, serve: bool, port: int, overlay):
        """The run's Rerun views (None when neither a file nor a live server is asked for)."""
        if not (rrd_path or serve):
            return None
        from ersfd_rig.views.rerun_views import RunUpViews   # lazy: rerun, only when the views are asked for

        # on a worker thread: the probe callback only hands the views' work over
        views = BackgroundViews(RunUpViews.open(rrd_path or None, serve=serve, port=port, theory=overlay))
        views.prepare(self.channel_names)   # now, not with the first probe block
        self.get_logger().info(f"run views: {rrd_path or '(no file)'}"
                               + (f"; live at {views.address}" if views.address else ""))
        return views

    def _create_interfaces(self) -> None:
        """Publishers, subscriptions and timers (after the session exists: callbacks use it)."""
        self.curve_pub = self.create_publisher(AmplitudeFrequencyCurve, "amplitude_frequency_curve", LATCHED_QOS)
        self.update_pub = self.create_publisher(AmplitudeFrequencyCurveUpdate, "amplitude_frequency_curve_updates",
                                                UPDATE_QOS)
        probes = create_draining_subscription(self, ProbeBlock, "probes", self._on_probes, PROBE_QOS,
                                              on_batch=self._after_probes, coalesce=self._coalesce)
        self.progress = ProgressReporter(self, "analysis", probes)
        self.create_subscription(SpeedSetpoint, "speed_setpoint", self._on_setpoint, SETPOINT_QOS)
        create_draining_subscription(self, BearingForces, "bearing_forces", self._on_forces, PROBE_QOS,
                                     coalesce=self._coalesce)
        self.create_subscription(FaultEvent, "fault_events", self._on_fault, EVENT_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATE_QOS)
        self.order_pub = (self.create_publisher(JointState, "order_tracking", STATE_QOS)
                          if self.standard_topics else None)
        self._probe_diagnostics_timer = self.create_timer(self.diagnostics_period, self._publish_probe_diagnostics,
                                                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._dirty = True
        self._next_publish = 0.0
        self._bad_blocks = 0
        self._next_update = 0.0
        self._warm = False
        self._timer = self.create_timer(self.curve_period, self._publish_if_new)
        # armed only while an update waits for update_period (a 100 Hz timer cost a wake-up each time)
        self._update_timer = self.create_timer(max(self.update_period, 1e-3), self._on_update_due)
        self._update_timer.cancel()

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "curve_period":
                self._timer.timer_period_ns = int(p.value * 1e9)
                self.curve_period = float(p.value)
            elif p.name == "stale_after":
                self.stale_after = float(p.value)
            elif p.name == "update_period":
                self._update_timer.timer_period_ns = int(max(p.value, 1e-3) * 1e9)
                self.update_period = float(p.value)
        return SetParametersResult(successful=True)

    def _on_probes(self, msg: ProbeBlock) -> None:
        # the block's own work first: the simulator's back-pressure waits for it, not for the views
        with self.views.caller_first() if self.views is not None else contextlib.nullcontext():
            self._take_probe_block(msg)

    def _take_probe_block(self, msg: ProbeBlock) -> None:
        self.progress.taken(msg.sequence)   # taken off the queue: the producer may send one more
        try:
            block = ProbeBlockData.from_message(msg)
            self._taken_until = block.t_last
            if block.channel_names != self.session.channel_names:
                self._follow_stream(block, msg)
            done = self.session.track_block(block)
        except ValueError as exc:
            self._reject(str(exc))
            return
        if block.n:
            self.monitor.feed_block(block.t0, block.sample_rate, block.displacements, block.shaft_speeds,
                                    time.monotonic())
        if done:
            self.monitor.feed_revolution(self.analyzer.latest_revolution()[1][:, 0])
            self._dirty = True
            self._publish_update()   # now: the rest of the block (orbits, cascade, views) must not delay it
        if self.session.keyphasor_lost != self._keyphasor_reported:
            # a paused curve publishes no curve, and the loss may end before the next timed
            # status: its WARN (and the OK after it) goes out with the block that changed it
            self._keyphasor_reported = self.session.keyphasor_lost
            self.diagnostics_pub.publish(self._diagnostics())
        self.session.show_block()

    def _on_setpoint(self, msg: SpeedSetpoint) -> None:
        before = self.session.curve_start
        setpoint = SetpointSample.from_message(msg)
        last = next((h for h in reversed(self._heard) if isinstance(h, SetpointSample)), None)
        if last is None or last.phase != setpoint.phase:
            self._heard.append(setpoint)
        self.session.feed_setpoint(setpoint)
        if self.session.curve_start != before:
            start, data = self.session.curve_start, self.session.curve_data_start
            taken = "" if self._taken_until is None else f"; blocks taken up to t = {self._taken_until:.3f} s"
            self.get_logger().info(f"curve starts at t = {start:.3f} s (ramp set-point{taken})")
            if data > start:
                self.get_logger().warning(
                    f"the ramp set-point (t = {start:.3f} s) came after the blocks from it up to t = {data:.3f} s "
                    "were let go: the curve starts at that block, an offline analysis of the recording at the "
                    "set-point")
            self._dirty = True
            self._publish_if_new(force=True)

    def _on_forces(self, msg: BearingForces) -> None:
        try:
            samples = ForceSample.from_message(msg)
        except ValueError as exc:   # a malformed block from a foreign publisher: dropped, logged
            self._reject(str(exc), "bearing-force")
            return
        self.session.feed_force_block(samples)

    def _on_fault(self, msg: FaultEvent) -> None:
        event = FaultEventSample.from_message(msg)
        self._heard.append(event)
        self.session.feed_fault(event)
        self.get_logger().warning(f"fault at t = {event.t:.3f} s: {event.description}")

    def _reject(self, why: str, kind: str = "probe") -> None:
        self._bad_blocks += 1
        self.get_logger().error(f"{kind} block rejected ({self._bad_blocks} so far): {why}",
                                throttle_duration_sec=5.0)

    def close(self) -> None:
        """Finish the views (the .rrd is complete afterwards); called once at shutdown."""
        self.session.finish()
        if self.views is not None:
            self.views.close()

    def _after_probes(self) -> None:
        """The end of a batch of probe blocks: report the progress, publish a due update."""
        self.progress.flush()
        self._publish_update()

    def _on_update_due(self) -> None:
        self._update_timer.cancel()
        self._publish_update()

    def _publish_update(self, force: bool = False) -> None:
        """Publish the cells changed since the last update, if any and ``update_period`` passed
        (else arm the update timer for when it has)."""
        now = time.monotonic()
        if not force and now < self._next_update:
            if self._update_timer.is_canceled():
                self._update_timer.reset()
            return
        update = self.analyzer.take_update()
        if update is None:
            return
        self.update_pub.publish(update_message(update))
        self._next_update = now + self.update_period
        latest = self.analyzer.latest_revolution()
        if self.order_pub is not None and latest is not None:
            self.order_pub.publish(monitoring.order_tracking(self._order_names, round(update.t_end * 1e9), *latest))

    def _publish_probe_diagnostics(self) -> None:
        """One status per probe channel: zone, levels, or STALE (1 Hz of wall time by default)."""
        stale_after = self.stale_after
        statuses = [monitoring.probe_status(ch, stale_after)
                    for ch in self.monitor.status(time.monotonic(), stale_after)]
        self.diagnostics_pub.publish(self._stamped(DiagnosticArray(status=statuses + [self._data_path_status()])))

    def _publish_if_new(self, force: bool = False) -> None:
        now = time.monotonic()
        if not self._dirty or (not force and now < self._next_publish):
            return
        self._dirty = False
        self._publish_update(force=True)   # the updates are never behind the full curve
        result = self.analyzer.result()
        self.diagnostics_pub.publish(self._diagnostics())
        self.curve_pub.publish(curve_message(result, self.theory, blocks_paused=self.analyzer.blocks_paused))
        self._next_publish = now + COST_FACTOR * (time.monotonic() - now)
        if result.revolutions and not self._warm:
            # the first curve ran every lazy path once (numba dispatch, curve features): freeze
            # what that created too, so later full collections stay short (freeze_startup_objects)
            self._warm = True
            freeze_startup_objects()

    def _diagnostics(self) -> DiagnosticArray:
        return self._stamped(DiagnosticArray(status=[self._data_path_status()]))

    def _stamped(self, msg: DiagnosticArray) -> DiagnosticArray:
        """``msg`` stamped now, its statuses named for this node's rig (``rig_a/analysis``)."""
        msg.header.stamp = self.get_clock().now().to_msg()
        monitoring.for_rig(msg.status, rig_namespace.from_node_namespace(self.get_namespace()))
        return msg

    def _data_path_status(self) -> DiagnosticStatus:
        """Status ``analysis``: the run's block counts (the analyzer's, equal to its result's)."""
        a = self.analyzer
        lost = a.blocks_lost
        counts = dict(blocks_received=a.blocks_received, blocks_lost=lost,
                      samples_received=a.samples_received, revolutions=a.revolutions,
                      first_sequence=-1 if a.first_sequence is None else a.first_sequence,
                      last_sequence=-1 if a.last_sequence is None else a.last_sequence,
                      rejected_blocks=self._bad_blocks, blocks_paused=a.blocks_paused,
                      keyphasor_lost=int(self.session.keyphasor_lost))   # counts only: readers parse ints
        message = f"{lost} probe blocks lost" if lost else "no probe blocks lost"
        if self.session.keyphasor_lost:
            message = f"keyphasor lost: 1X curve paused ({a.blocks_paused} blocks without shaft angles); " + message
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if lost or self._bad_blocks or self.session.keyphasor_lost else DiagnosticStatus.OK,
            name="analysis", hardware_id=HARDWARE_ID,
            message=message,
            values=[KeyValue(key=k, value=str(v)) for k, v in counts.items()])
        return status

    @property
    def blocks_lost(self) -> int:
        return self.analyzer.blocks_lost


def main(args=None) -> int:
    return run(Analysis, args)


if __name__ == "__main__":
    raise SystemExit(main())
