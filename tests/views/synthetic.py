"""A synthetic run-up/run-down recording for the view tests (until the integrator records real ones).

Quasi-steady response: at every instant the rotor whirls on the steady circular orbit of the
harmonic balance at the instantaneous speed (steady_state.harmonic_balance_curve, Table 1 rig), so
a probe at axial position z along angle theta reads ``Re(s(w) e^{i phi} e^{-i theta})`` with
``s = station_vector(z) . q(w)``, computed here directly from the physics library (not through the
views' theory module). Speed ramps linearly up from W_LOW to W_HIGH and back down. Bearing
forces carry the orbit's eccentricity and film forces; a synthetic contact ("rub") is flagged
while e/c exceeds RUB_EPS, so the contact-event count is known: one event per passage.
Messages are real ersfd_msgs serialized with rclpy into the rig's MCAP writer.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from ersfd_msgs.msg import BearingForces, ProbeBlock
from rclpy.serialization import serialize_message

from ersfd_rig.physics import linear, steady_state
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.recording import BagWriter, DefinitionSource, TopicMetadata

W_LOW, W_HIGH = 70.0, 175.0       # rad/s
RAMP_TIME = 14.0                  # s each way
SAMPLE_RATE = 1000.0              # Hz
BLOCK = 100                       # samples per block
FORCE_EVERY = 10                  # a force sample per 10 probe samples (100 Hz), a block per probe block
RUB_EPS = 0.30                    # synthetic contact threshold on e/c
STATIONS = (("damper", 45.0, 135.0), ("disk", 45.0, 135.0))
PROBE_TOPIC, FORCE_TOPIC = "/rig/probes", "/rig/bearing_forces"


def _stamp(t: float) -> Time:
    sec = int(np.floor(t))
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)))


def quasi_steady_run():
    """(t, omega, phi, station -> complex s(t), e(t), fr(t), ft(t)) for the up-and-down ramp."""
    params = load_parameters()
    rotor = RotorModel.from_parameters(params)
    grid = np.linspace(W_LOW - 1.0, W_HIGH + 1.0, 431)  # 0.25 rad/s: fine beside the AF ~ 22 peak
    curve = steady_state.harmonic_balance_curve(rotor, grid, stability=False)
    q = np.array([s.orbits[0].q for s in curve.solutions])       # one root per speed for Table 1
    e = np.array([s.orbits[0].e for s in curve.solutions])
    fr = np.array([s.orbits[0].fr for s in curve.solutions])
    ft = np.array([s.orbits[0].ft for s in curve.solutions])
    n = int(2 * RAMP_TIME * SAMPLE_RATE)
    t = np.arange(n) / SAMPLE_RATE
    alpha = (W_HIGH - W_LOW) / RAMP_TIME
    omega = np.where(t <= RAMP_TIME, W_LOW + alpha * t, W_HIGH - alpha * (t - RAMP_TIME))
    phi = np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / SAMPLE_RATE)))
    stations = {}
    for name, _, _ in STATIONS:
        b = linear.station_vector(rotor, params.station_z(name))
        s = q @ b
        stations[name] = np.interp(omega, grid, s.real) + 1j * np.interp(omega, grid, s.imag)
    interp = {k: np.interp(omega, grid, v) for k, v in (("e", e), ("fr", fr), ("ft", ft))}
    return params, t, omega, phi, stations, interp


def write_recording(path: Path, t0: float = 100.0) -> dict:
    """Write the synthetic run to ``path`` (.mcap); return what the test needs to know."""
    params, t, omega, phi, stations, forces = quasi_steady_run()
    names, station_names, z, theta = [], [], [], []
    for name, ax, ay in STATIONS:
        for suffix, angle in (("x", ax), ("y", ay)):
            names.append(f"{name}_{suffix}")
            station_names.append(name)
            z.append(params.station_z(name))
            theta.append(np.radians(angle))
    x = np.array([np.real(stations[s] * np.exp(1j * phi) * np.exp(-1j * th)) for s, th in zip(station_names, theta)])
    clearance = params.damper.clearance
    writer = BagWriter(path)
    source = DefinitionSource()
    for topic, type_name in ((PROBE_TOPIC, "ersfd_msgs/msg/ProbeBlock"), (FORCE_TOPIC, "ersfd_msgs/msg/BearingForces")):
        writer.create_topic(TopicMetadata(name=topic, type=type_name, serialization_format="cdr"),
                            source.definition(type_name))
    events, rubbing = 0, False
    for seq, start in enumerate(range(0, t.size, BLOCK)):
        sl = slice(start, min(start + BLOCK, t.size))
        msg = ProbeBlock()
        msg.header.stamp = _stamp(t0 + t[start])
        msg.header.frame_id = "rig"
        msg.sequence = seq
        msg.sample_rate = SAMPLE_RATE
        msg.samples_per_channel = sl.stop - sl.start
        msg.station_names = station_names
        msg.channel_names = names
        msg.axial_positions = [float(v) for v in z]
        msg.orientations = [float(v) for v in theta]
        msg.sensitivities = [7874.0] * len(names)
        msg.gap_voltages = [-10.0] * len(names)
        msg.displacements = x[:, sl].ravel().tolist()
        msg.shaft_angles = phi[sl].tolist()
        msg.shaft_speeds = omega[sl].tolist()
        msg.keyphasor_angle = 0.0
        ns = int(round((t0 + t[start]) * 1e9))
        writer.write(PROBE_TOPIC, serialize_message(msg), ns, ns)
        ks = list(range(sl.start, sl.stop, FORCE_EVERY))      # one BearingForces block per probe block
        rubs, counts = [], []
        for k in ks:
            rub = forces["e"][k] / clearance > RUB_EPS
            if rub and not rubbing:
                events += 1
            rubbing = rub
            rubs.append(bool(rub))
            counts.append(events)
        f = BearingForces(sample_rate=SAMPLE_RATE / FORCE_EVERY, samples=len(ks))
        f.header.stamp = _stamp(t0 + t[ks[0]])
        f.support_force_x = [0.0] * (3 * len(ks))
        f.support_force_y = [0.0] * (3 * len(ks))
        f.damper_force_radial = [float(forces["fr"][k]) for k in ks]
        f.damper_force_tangential = [float(forces["ft"][k]) for k in ks]
        f.damper_force_x = [0.0] * len(ks)
        f.damper_force_y = [0.0] * len(ks)
        f.eccentricity = [float(forces["e"][k]) for k in ks]
        f.eccentricity_ratio = [float(forces["e"][k] / clearance) for k in ks]
        f.whirl_rate = [float(omega[k]) for k in ks]
        f.contact_state = [0] * len(ks)
        f.rub = rubs
        f.rub_force = [1000.0 if r else 0.0 for r in rubs]
        f.contact_event_count = counts
        fns = int(round((t0 + t[ks[0]]) * 1e9))
        writer.write(FORCE_TOPIC, serialize_message(f), fns, fns)
    writer.close()
    return {"path": path, "channels": names, "events": events, "params": params}
