"""Influence-coefficient balancing over the node set, in the manner of nav2_simple_commander.

:class:`BalancingClient` runs the field procedure of
:mod:`ersfd_rig.analysis.balancing.procedure` on a running rig: a :class:`RosBalancingRig` fits
the run's plane masses through the simulator's ``inject_fault`` service (``plane_mass`` specs,
recorded on ``fault_events``), visits each balance speed with a ``RunUp`` goal (start = end =
the speed: the controller's approach and settle, then a dwell) and reads the 1X from the
``probes`` topic by the dwell rule of :mod:`~ersfd_rig.analysis.balancing.one_x`; once settled
the goal is cancelled (the rig holds its speed) and the next speed follows. With ``run_up=(start,
end)`` every run is instead one ``RunUp`` goal over that span at ``ramp_rate``, analysed from
the ``probes`` topic by :class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` (the analysis node's
core), and the balance points are read off the measured curves
(:mod:`~ersfd_rig.analysis.balancing.run_up_rig`); without ``speeds`` they are the reference
run-up's measured critical speeds and the top of the operating range. From a script, with
the rig running::

    from ersfd_rig.nodes.balancing_client import BalancingClient

    with BalancingClient(params, planes=["disk"], speeds=[110.0, 150.0]) as bal:
        bal.wait_until_ready(timeout=90.0)
        bal.reference()
        bal.trial(0, 2e-3 + 0j)          # trial m r [kg m] at 0 deg in plane 1
        correction = bal.solve()        # (N,) complex [kg m]
        check = bal.verify(correction)  # the verification run with it installed
        result = bal.run()              # or the whole procedure with its iteration at once

Speeds rad/s, masses kg m (complex: m r e^{i angle}), timeouts s.
"""
from __future__ import annotations

import math
import threading
import time

import numpy as np

from ersfd_msgs.msg import ProbeBlock
from ersfd_msgs.srv import InjectFault
from ersfd_rig.analysis.balancing.notation import angle_deg
from ersfd_rig.analysis.balancing.one_x import DwellRule, settle
from ersfd_rig.analysis.balancing.procedure import BalancingSession, suggest_trial
from ersfd_rig.analysis.balancing.run_up_rig import RunUpRig, balance_speeds
from ersfd_rig.analysis.run_up import RunUpAnalyzer
from ersfd_rig.nodes.run_up_client import RunUpClient
from ersfd_rig.ros.qos_profiles import PROBE_QOS
from ersfd_rig.ros.spin_thread import SpinThread

SPEED_MATCH = 1e-6       # relative: a sample belongs to a balance speed within this of it
SERVICE_TIMEOUT = 30.0   # s (wall) for inject_fault to answer
READ_TIMEOUT = 600.0     # s (wall) for one window of probe samples at a speed
DWELL_MARGIN = 5.0       # s (simulated) of goal dwell beyond the rule's longest


def _check_contiguous(blocks) -> None:
    """A run-up's probe blocks must have consecutive sequence numbers: a missing block would
    leave a hole in the 1X curve the correction is read from."""
    sequences = [b[2] for b in blocks]
    gaps = [(a, b) for a, b in zip(sequences, sequences[1:]) if b != a + 1]
    if gaps:
        raise RuntimeError(f"the balancing client lost probe blocks of the run-up (sequences after/before: {gaps[:5]})")


def ramp_start(blocks, start: float) -> int:
    """Index of the run-up's last block with a sample at or below ``start`` [rad/s] (its ramp
    begins there), -1 if none has come in yet. ``blocks``: (t0, sample rate, sequence, x, phi,
    omega) as received, omega [rad/s] per sample."""
    return max((i for i, b in enumerate(blocks) if np.any(b[5] <= start * (1 + SPEED_MATCH))), default=-1)


def ramp_reached(blocks, start: float, end: float) -> bool:
    """Whether a block of the ramp (from :func:`ramp_start` on) has reached ``end`` [rad/s].

    The first blocks a run-up's subscriber takes can be the previous run's last ones, still at
    that run's end speed: the subscriber is no back-pressure consumer and lags at full pace. They
    must not count, or the wait ends while this ramp is still on its way and its curve is cut."""
    first = ramp_start(blocks, start)
    return first >= 0 and any(b[5].size and b[5][-1] >= end * (1 - SPEED_MATCH) for b in blocks[first:])


class RosBalancingRig:
    """``measure(label, masses, speeds)`` over ROS (module docstring)."""

    def __init__(self, client: RunUpClient, params, rule: DwellRule = DwellRule(), ramp_rate: float = 5.0,
                 record: bool = True, check=None):
        self.client, self.params, self.rule = client, params, rule
        self.ramp_rate, self.record, self.check = float(ramp_rate), bool(record), check
        self.channel_names = params.probe_channels()[0]
        # in the client's namespace: the probes and inject_fault of the same rig
        self._spin = SpinThread("balancing_probes", namespace=client.node.get_namespace())
        self.context, self.node, self.executor = self._spin.context, self._spin.node, self._spin.executor
        self.node.create_subscription(ProbeBlock, "probes", self._on_probes, PROBE_QOS)
        self.inject = self.node.create_client(InjectFault, "inject_fault")
        self._lock = threading.Lock()
        self._samples: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []   # (x (C, n), phi, omega)
        self._blocks: list | None = None   # during a run-up: (t0, sample rate, sequence, x, phi, omega)
        self._installed: dict[float, complex] = {}
        self._spin.start()

    def _on_probes(self, msg) -> None:
        n = int(msg.samples_per_channel)
        if n == 0 or len(msg.shaft_angles) != n:   # keyphasor lost: no angle, no 1X
            return
        x = np.asarray(msg.displacements, dtype=float).reshape(-1, n)
        phi = np.asarray(msg.shaft_angles, dtype=float) - float(msg.keyphasor_angle)
        omega = np.asarray(msg.shaft_speeds, dtype=float)
        with self._lock:
            self._samples.append((x, phi, omega))
            if self._blocks is not None:
                t0 = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                self._blocks.append((t0, float(msg.sample_rate), int(msg.sequence), x, phi, omega))

    # --- plane masses ------------------------------------------------------------------------

    def _base(self, z: float) -> complex:
        """The rig file's own mass at plane z (a fitted mass there adds to it)."""
        return sum((m.mass_radius * np.exp(1j * math.radians(m.angle_deg)) for m in self.params.unbalance.masses
                    if self.params.station_z(m.plane) == z), 0j)

    def install(self, masses) -> None:
        """Fit ``masses`` ((plane, complex m r [kg m]), ...) and remove the last run's others."""
        wanted = {self.params.station_z(p): (p, m) for p, m in masses}
        for z in set(self._installed) | set(wanted):
            plane, m = wanted.get(z, (z, 0j))
            total = self._base(z) + m
            if self._installed.get(z) == total:
                continue
            self._call(f"plane_mass:plane={plane},mass_radius={abs(total):.12g},angle={angle_deg(total):.12g}")
            self._installed[z] = total

    def _call(self, spec: str) -> None:
        if not self.inject.wait_for_service(timeout_sec=SERVICE_TIMEOUT):
            raise TimeoutError("the simulator's inject_fault service did not appear")
        future = self.inject.call_async(InjectFault.Request(spec=spec))
        self.client.wait_for(future.done, SERVICE_TIMEOUT, f"inject_fault {spec!r}", self.check)
        if not future.result().accepted:
            raise RuntimeError(f"the simulator refused {spec!r}: {future.result().message}")

    # --- reading the 1X ------------------------------------------------------------------------

    def _read_window(self, omega: float, duration: float):
        """The next ``duration`` [s] of probe samples at ``omega``: (x (C, n), phi (n,))."""
        with self._lock:
            self._samples.clear()
        deadline = time.monotonic() + READ_TIMEOUT
        while True:
            with self._lock:
                blocks = list(self._samples)
            at = [(x[:, np.abs(w - omega) <= SPEED_MATCH * omega], phi[np.abs(w - omega) <= SPEED_MATCH * omega])
                  for x, phi, w in blocks]
            phis = np.concatenate([p for _, p in at]) if at else np.zeros(0)
            if phis.size > 1 and (phis.max() - phis.min()) / omega >= duration:
                return np.concatenate([x for x, _ in at], axis=1), phis
            if self.check is not None:
                self.check()
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {duration:g} s of probe samples at {omega:g} rad/s within {READ_TIMEOUT:g} s")
            time.sleep(0.02)

    def measure(self, label, masses, speeds):
        self.install(masses)
        readings, recordings = [], []
        for w in speeds:
            dwell = self.rule.max_dwell + DWELL_MARGIN
            if not self.client.run_up(w, w, self.ramp_rate, dwell, self.record, check=self.check):
                raise RuntimeError(f"the ramp controller rejected the {label} goal at {w:g} rad/s: "
                                   f"{self.client.rejection or 'no reason given'}")
            self.client.wait_for(lambda: self._at_speed(w), READ_TIMEOUT, f"the rig to reach {w:g} rad/s", self.check)
            readings.append(settle(lambda d: self._read_window(w, d), w, self.rule))
            self.client.cancel()
            self.client.wait_for(self.client.is_task_complete, READ_TIMEOUT, "the dwell goal to end", self.check)
            result = self.client.get_result()
            recordings += [p for p in (result.recording_paths if result is not None else []) if p not in recordings]
        return readings, ", ".join(recordings)

    def run_up(self, masses, start: float, end: float):
        """One run-up with ``masses`` fitted: a ``RunUp`` goal ``start`` -> ``end`` [rad/s] at the
        ramp rate; returns its measured curve (RunUpResult) and recording. Only the ramp is
        analysed: the samples after the last one at ``start`` (the approach and settle come first)."""
        self.install(masses)
        with self._lock:
            self._blocks = []
        try:
            if not self.client.run_up(start, end, self.ramp_rate, 0.0, self.record, check=self.check):
                raise RuntimeError(f"the ramp controller rejected the run-up {start:g} -> {end:g} rad/s: "
                                   f"{self.client.rejection or 'no reason given'}")
            self.client.wait_for(self.client.is_task_complete, READ_TIMEOUT, "the run-up to end", self.check)
            # this subscriber is no back-pressure consumer: when the goal ends, the ramp's last
            # blocks may still be on their way to it
            self.client.wait_for(lambda: self._reached(start, end), READ_TIMEOUT,
                                 f"the probe blocks up to {end:g} rad/s", self.check)
        finally:
            with self._lock:
                blocks, self._blocks = self._blocks, None
        _check_contiguous(blocks)
        result = self.client.get_result()
        return self._analysed(blocks, start), ", ".join(result.recording_paths if result is not None else [])

    def _reached(self, start: float, end: float) -> bool:
        """Whether this run-up's ramp has come in up to ``end`` [rad/s] (:func:`ramp_reached`)."""
        with self._lock:
            return ramp_reached(list(self._blocks or ()), start, end)

    def _analysed(self, blocks, start: float):
        analyzer = RunUpAnalyzer(self.channel_names, operating_range=tuple(self.params.operation.speed_range))
        held = [(b, np.flatnonzero(b[5] <= start * (1 + SPEED_MATCH))) for b in blocks]
        first = max(ramp_start(blocks, start), 0)
        for i, ((t0, fs, seq, x, phi, omega), at) in enumerate(held[first:], start=first):
            k = int(at[-1]) if i == first and at.size else 0
            analyzer.feed(t0 + k / fs, fs, x[:, k:], phi[k:], omega[k:], sequence=seq)
        return analyzer.result()

    def _at_speed(self, omega: float) -> bool:
        s = self.client.state
        return s is not None and abs(s.speed - omega) <= SPEED_MATCH * omega

    def close(self) -> None:
        """Stop spinning and destroy the probe node (:meth:`~ersfd_rig.ros.spin_thread.SpinThread.close`)."""
        self._spin.close()


class BalancingClient:
    """The procedure's steps over ROS: reference, trial, solve, verify, run (module docstring).

    ``planes``: station names or z [m]; ``speeds`` [rad/s]; keyword options as
    :class:`~ersfd_rig.analysis.balancing.procedure.BalancingSession` (trials, method,
    target_reduction, grade, max_corrections, slow_roll_speed, max_mass) and the rig's
    (``rule``, ``ramp_rate``, ``record``)."""

    def __init__(self, params, planes, speeds=None, *, rule: DwellRule = DwellRule(), ramp_rate: float = 5.0,
                 record: bool = True, check=None, namespace: str = "", run_up: tuple | None = None, **session):
        if speeds is None and run_up is None:   # before any node exists: nothing to close
            raise ValueError("speeds: give the balance speeds [rad/s], or run_up=(start, end) [rad/s]")
        self.params, self.planes, self._options = params, list(planes), session
        self.client = RunUpClient("balancing_client", namespace=namespace)   # the rig under /namespace
        try:
            self.rig = RosBalancingRig(self.client, params, rule, ramp_rate, record, check)
        except BaseException:   # the caller gets no object to close: the client's node must not outlive this
            self.client.close()
            raise
        self.check = check
        self.measuring = self.rig if run_up is None else RunUpRig(lambda m: self.rig.run_up(m, *run_up),
                                                                  self.rig.channel_names)
        try:
            self._session = None if speeds is None else self._new_session(speeds)
        except BaseException:
            self.close()
            raise

    def _new_session(self, speeds) -> BalancingSession:
        params, n = self.params, len(self.rig.channel_names)
        return BalancingSession(
            self.measuring, self.planes, list(speeds), rotor_mass=params.rotor.mass,
            service_speed=params.operation.speed_range[1], plane_z=[params.station_z(p) for p in self.planes],
            suggest=lambda plane, sp, ref: suggest_trial(params, plane, sp, ref, n), **self._options)

    @property
    def session(self) -> BalancingSession:
        """The procedure; in a run-up session without speeds, made once the reference run-up has
        given them (:meth:`balance_speeds`)."""
        if self._session is None:
            self.balance_speeds()
        return self._session

    def balance_speeds(self) -> list[float]:
        """The balance speeds [rad/s]: given, or read off the measured reference run-up (its
        critical speeds and the top of operation.speed_range; runs the reference run-up)."""
        if self._session is None:
            top = float(self.params.operation.speed_range[1])
            self._session = self._new_session(balance_speeds(self.measuring.reference(), top))
        return list(self._session.speeds)

    def wait_until_ready(self, timeout: float = math.inf) -> None:
        self.client.wait_until_ready(timeout, recorder=self.rig.record, check=self.check)

    def reference(self):
        return self.session.reference()

    def trial(self, plane: int, mass: complex | None = None):
        if mass is not None:
            trials = list(self.session.trials or [0j] * len(self.session.planes))
            trials[plane] = complex(mass)
            self.session.trials = trials
        return self.session.trial(plane)

    def solve(self) -> np.ndarray:
        """The correction (N,) complex [kg m] from the reference and trial runs made."""
        self.session.coefficients()
        return self.session.solve(self.session.runs[0].vectors)

    def verify(self, corrections):
        return self.session.verify(np.asarray(corrections, dtype=complex))

    def run(self):
        return self.session.run()

    def close(self) -> None:
        try:
            self.rig.close()
        finally:
            self.client.close()

    def __enter__(self) -> "BalancingClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
