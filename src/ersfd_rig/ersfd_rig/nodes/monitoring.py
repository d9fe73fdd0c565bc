"""Standard-type messages (common_interfaces only) for monitoring tools, built from the rig's data.

Tools that know only the standard ROS messages (Foxglove, PlotJuggler, plant monitoring
gateways) read these; docs/topics.md lists every topic and why each type was chosen:

- ``geometry_msgs/WrenchStamped``: a force of one support or of the damper film on the shaft [N];
- ``sensor_msgs/JointState`` as *named plain numbers*: ``name[i]`` says what ``position[i]`` is,
  with its unit in the name (``damper_x/amplitude_1x_um_pp``); velocity and effort are empty.
  It is the one common_interfaces message with a header, a name per value and float64 values,
  and PlotJuggler and Foxglove both plot its entries by name/index without a custom parser;
- ``diagnostic_msgs/DiagnosticArray``: per-probe vibration zones, damper, simulator, data path.

Levels are diagnostic_msgs/DiagnosticStatus's: OK, WARN, ERROR, STALE.
"""
from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from ersfd_rig.physics.ring_states import CONTACT_STATES
from ersfd_rig.physics.units import RPM_PER_RAD_S
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.rig_namespace import HARDWARE_ID
from ersfd_rig.ros.message_fields import finite, time_msg

RTF_WARN = 0.9
"""achieved / requested real-time factor below which the simulator's status is WARN."""
ORDER_FIELDS = ("amplitude_1x_um_pp", "phase_1x_deg", "amplitude_2x_um_pp", "phase_2x_deg")
"""Per channel, in this order, the entries of an ``order_tracking`` JointState; then ``speed_rpm``."""


def wrench(frame_id: str, stamp_ns: int, fx: float, fy: float) -> WrenchStamped:
    """A planar force (fx, fy) [N] on the shaft at ``frame_id`` (rig axes), stamped ``stamp_ns``."""
    msg = WrenchStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = time_msg(stamp_ns)
    msg.wrench.force.x, msg.wrench.force.y = finite(fx), finite(fy)
    return msg


def order_tracking_names(channel_names) -> list[str]:
    """The ``name`` array of an ``order_tracking`` message (fixed for a rig)."""
    return [f"{c}/{f}" for c in channel_names for f in ORDER_FIELDS] + ["speed_rpm"]


def order_tracking(names: list[str], stamp_ns: int, speed: float, vectors) -> JointState:
    """Named 1X/2X numbers of one revolution: per channel amplitude [um pk-pk] = 2 |V| 1e6 and phase
    lag [deg] = -arg V in [0, 360) of the complex 0-peak vectors ``vectors`` (C, 2) [m], then the
    revolution's mean speed [rpm] from ``speed`` [rad/s]."""
    values = []
    for v1, v2 in vectors[:, :2]:
        for v in (v1, v2):
            values += [2e6 * abs(v), math.degrees(-math.atan2(v.imag, v.real)) % 360.0]
    values.append(speed * RPM_PER_RAD_S)
    msg = JointState(name=names, position=[finite(v) for v in values])
    msg.header.stamp = time_msg(stamp_ns)
    return msg


def named_values(names: list[str], values, stamp_ns: int, frame_id: str = "") -> JointState:
    """``values[i]`` named ``names[i]`` (e.g. probe voltages [V] by channel name)."""
    msg = JointState(name=list(names), position=[finite(v) for v in values])
    msg.header.stamp = time_msg(stamp_ns)
    msg.header.frame_id = frame_id
    return msg


def status(name: str, level: int, message: str, values: dict) -> DiagnosticStatus:
    """A DiagnosticStatus of ``values`` (key -> value, shown as text: floats with 6 significant digits)."""
    def text(v):
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    return DiagnosticStatus(level=bytes([level]), name=name, hardware_id=HARDWARE_ID, message=message,
                            values=[KeyValue(key=k, value=text(v)) for k, v in values.items()])


def for_rig(statuses: list[DiagnosticStatus], namespace: str) -> list[DiagnosticStatus]:
    """``statuses`` named for the rig in ``namespace`` (``rig_a/analysis``) with its hardware_id,
    so that the one /diagnostics of a fleet tells the rigs apart; unchanged without a namespace."""
    for s in statuses:
        s.name = rig_namespace.status_name(namespace, s.name)
        s.hardware_id = rig_namespace.hardware_id(namespace)
    return statuses


def probe_status(ch, stale_after: float) -> DiagnosticStatus:
    """The status of one probe channel (``analysis.probe_monitor.ChannelStatus``): zone and levels."""
    name = f"probe {ch.name}"
    if ch.severity is None:
        return status(name, DiagnosticStatus.STALE[0], "no probe data yet", {"zone": "", "age_s": ""})
    s = ch.severity
    values = {"zone": s.zone, "alarm": s.alarm or "none", "overall_um_pp": 1e6 * ch.overall_pp,
              "amplitude_1x_um_pp": "" if ch.amplitude_1x_pp is None else 1e6 * ch.amplitude_1x_pp,
              "phase_1x_deg": "" if ch.phase_1x is None else math.degrees(ch.phase_1x),
              "speed_rpm": ch.speed * RPM_PER_RAD_S,
              "boundary_ab_um_pp": 1e6 * s.boundaries[0], "boundary_bc_um_pp": 1e6 * s.boundaries[1],
              "boundary_cd_um_pp": 1e6 * s.boundaries[2], "age_s": ch.age,
              "probe_voltage_v": "" if ch.voltage is None else ch.voltage, "probe_fault": ch.fault or "none",
              "keyphasor": "lost" if ch.reference_lost else "ok"}
    text = (f"zone {s.zone}" + (f", {s.alarm}" if s.alarm else "") +
            f": {1e6 * ch.overall_pp:.1f} um pk-pk at {ch.speed * RPM_PER_RAD_S:.0f} rpm")
    if ch.reference_lost:
        text += "; keyphasor lost: 1X curve paused, speed is the last known"
    if ch.stale:
        return status(name, DiagnosticStatus.STALE[0], f"no probe data for {ch.age:.1f} s (> {stale_after:g} s); "
                      f"last {text}", values)
    if ch.fault:
        return status(name, DiagnosticStatus.ERROR[0], f"probe not OK: {ch.fault}", values)
    return status(name, s.level, text, values)


def simulator_status(state: str, message: str, *, stopped: bool, running: bool, achieved: float, requested: float,
                     lag: float, sim_time: float, values: dict) -> DiagnosticStatus:
    """Status ``simulator``: ERROR once the integration ``stopped`` (``message`` says why), WARN while
    ``running`` below RTF_WARN of the ``requested`` real-time factor (lag [s, wall]), else OK; with
    the rig ``state`` name, ``sim_time`` [s] and the factors, then ``values``."""
    if stopped:
        level, text = DiagnosticStatus.ERROR[0], f"integration stopped: {message}"
    elif running and requested > 0 and achieved < RTF_WARN * requested:
        level, text = DiagnosticStatus.WARN[0], (f"behind real time: factor {achieved:.2f} of {requested:g} "
                                                f"requested, lag {lag:.2f} s")
    else:
        level, text = DiagnosticStatus.OK[0], f"{state}, real-time factor {achieved:.2f}"
    return status("simulator", level, text, {
        "status": state, "sim_time_s": float(sim_time), "real_time_factor": float(achieved),
        "real_time_factor_requested": float(requested), "lag_s": float(lag), **values})


def damper_status(damper_type: str, eps: float, contact: int, rubbing: bool, events: int,
                  new_events: int) -> DiagnosticStatus:
    """Status ``damper``: WARN while ``rubbing`` the housing or after ``new_events`` rub events, else
    OK with the eccentricity ratio ``eps`` and the ring's ``contact`` state (code)."""
    name = CONTACT_STATES[contact] if contact < len(CONTACT_STATES) else str(contact)
    level = DiagnosticStatus.WARN[0] if rubbing or new_events else DiagnosticStatus.OK[0]
    text = ("rubbing the housing" if rubbing else f"{new_events} new rub events" if new_events
            else f"eccentricity ratio {eps:.3f}, ring {name}")
    return status("damper", level, text, {
        "type": damper_type, "eccentricity_ratio": float(eps), "contact_state": name,
        "rub": rubbing, "rub_events": events, "rub_events_since_last": new_events})

