"""A measured run-up of a machine that is not the rig: three probe pairs brg1..brg3 on a
single-mass (Jeffcott) rotor, written as the importer writes a DAQ file (probe blocks only, no
rig parameters), for the tests of the analysis on an imported channel set.

The rotor: natural frequency WN rad/s, damping ratio ZETA, unbalance eccentricity E_U m. Its
steady 1X response at speed w is the forward circular orbit of complex amplitude

    X(w) = E_U r^2 / (1 - r^2 + 2 i ZETA r),   r = w / WN                     (m, 0-peak)

so the peak sits at r_p = 1 / sqrt(1 - 2 ZETA^2), |X|max = E_U / (2 ZETA sqrt(1 - ZETA^2)), and
the half-power speeds solve |X(w)| = |X|max / sqrt(2) (:func:`half_power_speeds`, root-found on
the formula, not on a curve). Station k sees MODE[k] X(w) (a rigid mode shape, non-rig axial
positions Z[k] m). A probe at angle theta from +x reads ``Re(s e^{i phi} e^{-i theta})`` (the
ProbeBlock convention), plus seeded white noise. Quasi-steady: the orbit is the steady one at
the instantaneous speed of a slow linear ramp, so the truth is the closed form itself.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from scipy.optimize import brentq

from ersfd_msgs.msg import ProbeBlock, SpeedSetpoint
from ersfd_rig.analysis.offline import IMPORT_KEY, OPERATING_RANGE_KEY
from ersfd_rig.recording import BagWriter, DefinitionSource, QosProfile, TopicMetadata
from ersfd_rig.recording.message_types import PROBE_TYPE, SETPOINT_TYPE

WN = 150.0                 # rad/s, natural frequency of the single-mass rotor
ZETA = 0.03                # damping ratio (AF about 1 / (2 ZETA) = 16.7)
E_U = 20e-6                # m, unbalance eccentricity (the high-speed asymptote of |X|)
W_FROM, W_TO = 100.0, 200.0  # rad/s, the ramp
RAMP_RATE = 5.0            # rad/s^2
SAMPLE_RATE = 2000.0       # Hz
BLOCK = 40                 # samples per probe block (20 ms, as the rig's)
NOISE = 0.05e-6            # m rms per sample
PAIRS = ("brg1", "brg2", "brg3")
Z = (0.12, 0.37, 0.61)     # m, axial positions (none of them a rig station)
MODE = (0.6, 1.0, 0.8)     # rigid mode shape: station response / X
ANGLES_DEG = (45.0, 135.0)  # X and Y probe angles from +x towards +y
PROBE_TOPIC, SETPOINT_TOPIC = "/probes", "/speed_setpoint"
T0 = 1000.0                # s, stamp of the first sample (a DAQ file's own time base)


def response(w) -> np.ndarray:
    """X(w), complex m 0-peak (module docstring)."""
    r = np.asarray(w, dtype=float) / WN
    return E_U * r ** 2 / (1.0 - r ** 2 + 2j * ZETA * r)


def peak_speed() -> float:
    """rad/s, speed of the largest |X|: WN / sqrt(1 - 2 ZETA^2)."""
    return WN / np.sqrt(1.0 - 2.0 * ZETA ** 2)


def peak_amplitude(mode: float = 1.0) -> float:
    """m 0-peak, the largest |X| of a station with mode factor ``mode``."""
    return mode * E_U / (2.0 * ZETA * np.sqrt(1.0 - ZETA ** 2))


def half_power_speeds() -> tuple[float, float]:
    """(N1, N2) rad/s where |X| = |X|max / sqrt(2), either side of the peak."""
    target = peak_amplitude() / np.sqrt(2.0)
    wp = peak_speed()
    f = lambda w: abs(response(w)) - target   # noqa: E731
    return brentq(f, 0.5 * wp, wp, xtol=1e-12), brentq(f, wp, 2.0 * wp, xtol=1e-12)


def amplification_factor() -> float:
    """API 684 AF = N_c / (N2 - N1) of the closed form."""
    n1, n2 = half_power_speeds()
    return peak_speed() / (n2 - n1)


def channels(pairs=PAIRS) -> list[str]:
    return [f"{p}_{axis}" for p in pairs for axis in ("x", "y")]


def signals(seed: int = 7, ramp_rate: float = RAMP_RATE):
    """(t s, omega rad/s, phi rad, displacements (6, n) m) of the ramp at ``ramp_rate`` rad/s^2."""
    duration = (W_TO - W_FROM) / ramp_rate
    t = np.arange(int(duration * SAMPLE_RATE)) / SAMPLE_RATE
    omega = W_FROM + ramp_rate * t
    phi = W_FROM * t + 0.5 * ramp_rate * t ** 2
    x = response(omega)
    rng = np.random.default_rng(seed)
    rows = []
    for mode in MODE:
        for angle in ANGLES_DEG:
            clean = np.real(mode * x * np.exp(1j * (phi - np.radians(angle))))
            rows.append(clean + NOISE * rng.standard_normal(t.size))
    return t, omega, phi, np.array(rows)


def probe_block(seq: int, start: int, t, omega, phi, x, stations=tuple(zip(PAIRS, Z))):
    """The ProbeBlock (rclpy message) of samples start .. start + BLOCK; ``stations``: (name, z m)
    of the three pairs."""
    sl = slice(start, min(start + BLOCK, t.size))
    stamp = T0 + t[start]
    msg = ProbeBlock()
    msg.header.stamp = Time(sec=int(np.floor(stamp)), nanosec=int(round((stamp - np.floor(stamp)) * 1e9)))
    msg.header.frame_id = "machine"
    msg.sequence = seq
    msg.sample_rate = SAMPLE_RATE
    msg.samples_per_channel = sl.stop - sl.start
    msg.channel_names = channels([name for name, _ in stations])
    msg.station_names = [name for name, _ in stations for _ in "xy"]
    msg.axial_positions = [float(z) for _, z in stations for _ in "xy"]
    msg.orientations = [float(np.radians(a)) for _ in stations for a in ANGLES_DEG]
    msg.sensitivities = [7874.0] * 6          # V/m (7.874 V/mm)
    msg.gap_voltages = [-9.5] * 6             # V
    msg.displacements = x[:, sl].ravel().tolist()
    msg.shaft_angles = phi[sl].tolist()
    msg.shaft_speeds = omega[sl].tolist()
    msg.keyphasor_angle = 0.0
    return msg


def ramp_setpoint(t: float):
    """A SpeedSetpoint of phase RAMP stamped ``t`` s after T0 (rclpy message): the curve starts there."""
    stamp = T0 + t
    msg = SpeedSetpoint(speed=W_TO, acceleration=RAMP_RATE, phase=SpeedSetpoint.PHASE_RAMP)
    msg.header.stamp = Time(sec=int(np.floor(stamp)), nanosec=int(round((stamp - np.floor(stamp)) * 1e9)))
    return msg


def write_recording(path: Path, operating_range: tuple[float, float] | None = (170.0, 190.0),
                    seed: int = 7, provenance: dict | None = None, stations=tuple(zip(PAIRS, Z)),
                    ramp_from: float | None = None, ramp_rate: float = RAMP_RATE) -> dict:
    """Write the run to ``path`` (.mcap, or a bag directory with metadata.yaml), probe blocks on
    /probes, the operating range (rad/s) in custom_data when given, an import's ``provenance``
    (YAML under ``ersfd_rig.import``) when given, and with ``ramp_from`` (s after T0) a RAMP
    set-point on /speed_setpoint stamped then but logged before the first block (so a replay
    delivers it first); ``ramp_rate`` rad/s^2 (a faster one: fewer blocks, a coarser curve);
    return what tests check."""
    custom = {} if operating_range is None else {OPERATING_RANGE_KEY: f"[{operating_range[0]}, {operating_range[1]}]"}
    if provenance is not None:
        custom[IMPORT_KEY] = yaml.safe_dump(provenance, sort_keys=False)
    writer = BagWriter(path, custom_data=custom)
    # the QoS the rig's publishers offer (a replay offers them again): the node's set-point
    # subscription is transient local and takes no volatile publisher
    probe_qos = QosProfile(history="keep_last", depth=1000)
    setpoint_qos = QosProfile(history="keep_last", depth=1, durability="transient_local")
    writer.create_topic(TopicMetadata(name=PROBE_TOPIC, type=PROBE_TYPE, offered_qos_profiles=(probe_qos,)),
                        DefinitionSource().definition(PROBE_TYPE))
    t, omega, phi, x = signals(seed, ramp_rate)
    if ramp_from is not None:
        writer.create_topic(TopicMetadata(name=SETPOINT_TOPIC, type=SETPOINT_TYPE, offered_qos_profiles=(setpoint_qos,)),
                            DefinitionSource().definition(SETPOINT_TYPE))
        ns = int(round(T0 * 1e9)) - 1000
        writer.write(SETPOINT_TOPIC, serialize_message(ramp_setpoint(ramp_from)), ns, ns)
    blocks = 0
    for seq, start in enumerate(range(0, t.size, BLOCK)):
        ns = int(round((T0 + t[start]) * 1e9))
        writer.write(PROBE_TOPIC, serialize_message(probe_block(seq, start, t, omega, phi, x, stations)), ns, ns)
        blocks += 1
    writer.close()
    return {"path": path, "channels": channels([name for name, _ in stations]), "blocks": blocks,
            "operating_range": operating_range}
