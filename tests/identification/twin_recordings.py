"""Rig-format run-ups of known machines, made off ROS, for the identification tests.

The "machine" is the batched integrator at a tight tolerance (:data:`MACHINE_RTOL`, looser
model numerics in the fit), ramped out of a dwell at the band's start (as a rig ramps), read by the rig's probe model (projection, 1 um rms noise from a seeded generator)
at a modest sample rate. ``measured`` puts the signals through the rig's order tracker
(:class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer`) straight away; ``write_recording`` writes
them as ProbeBlocks into an MCAP in the rig's format instead (its stored parameters are the
truth, which the fit must not read), so the whole path of ``identify`` runs on it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ersfd_rig.analysis.run_up import RunUpAnalyzer
from ersfd_rig.identification.measured_response import from_curve
from ersfd_rig.physics.integrator import BatchSimulation
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.probes import ProbeModel

MACHINE_RTOL = 1e-9
SAMPLE_RATE = 1000.0      # Hz
NOISE = 1e-6              # m rms per probe
BLOCK = 100               # samples per ProbeBlock
BAND = (110.0, 135.0)     # rad/s: around the first critical (w1 = 122.9 rad/s at Table 1)
RATE = 2.0                # rad/s^2
DWELL = 1.0               # s at the band's start before the ramp (the transient from the start orbit decays)


def machine(overrides: dict, noise: float = NOISE):
    """The Table 1 rig with ``overrides`` and probe noise ``noise`` [m rms]."""
    base = load_parameters()
    noisy = {f"probes.{i}.noise": noise for i in range(len(base.probes))}
    return load_parameters(None, {**noisy, **overrides})


def run_up(rigs, band=BAND, rate=RATE, fs=SAMPLE_RATE, seeds=None, dwell=DWELL):
    """Run-ups of ``rigs`` in one batched integration, each out of a ``dwell`` [s] at the band's
    start (not recorded): per rig (t, phi, omega, readings (n_ch, n))."""
    lo, hi = band
    stations = [p.station for p in rigs[0].probes]
    sim = BatchSimulation(rigs, start="orbit", omega0=lo, rtol=MACHINE_RTOL)
    sim.advance(dwell, lo, 0.0, fs, stations=stations)
    chunk = sim.advance((hi - lo) / rate, hi, rate, fs, stations=stations)
    out = []
    for r, params in enumerate(rigs):
        probes = ProbeModel(params, seed=0 if seeds is None else seeds[r])
        x = probes.readings(chunk.stations[r], chunk.phi[r])
        out.append((chunk.t, chunk.phi[r], chunk.omega[r], x))
    return out


def measured(params, signals, source="synthetic", band=None):
    """MeasuredResponse of one run through the rig's order tracker (no file)."""
    t, phi, omega, x = signals
    names, z, angles = params.probe_channels()
    analyzer = RunUpAnalyzer(names)
    for start in range(0, t.size, BLOCK):
        sl = slice(start, start + BLOCK)
        analyzer.feed(t[start], SAMPLE_RATE, x[:, sl], phi[sl], omega[sl], sequence=start // BLOCK)
    return from_curve(analyzer.result(), t, omega, z, angles, Path(source), band)


def write_recording(path: Path, params, signals) -> Path:
    """The run as ProbeBlocks in a rig-format MCAP (truth stored in custom_data, as the rig does)."""
    from builtin_interfaces.msg import Time
    from ersfd_msgs.msg import ProbeBlock
    from rclpy.serialization import serialize_message

    from ersfd_rig.analysis.offline import PARAMETERS_KEY
    from ersfd_rig.recording import BagWriter, DefinitionSource, TopicMetadata

    t, phi, omega, x = signals
    names, z, angles = params.probe_channels()
    writer = BagWriter(path, custom_data={PARAMETERS_KEY: yaml.safe_dump(params.to_dict(), sort_keys=False)})
    type_name = "ersfd_msgs/msg/ProbeBlock"
    writer.create_topic(TopicMetadata(name="/rig/probes", type=type_name, serialization_format="cdr"),
                        DefinitionSource().definition(type_name))
    for seq, start in enumerate(range(0, t.size, BLOCK)):
        sl = slice(start, min(start + BLOCK, t.size))
        msg = ProbeBlock()
        sec = int(np.floor(t[start]))
        msg.header.stamp = Time(sec=sec, nanosec=int(round((t[start] - sec) * 1e9)))
        msg.sequence = seq
        msg.sample_rate = SAMPLE_RATE
        msg.samples_per_channel = sl.stop - sl.start
        msg.station_names = [p.name for p in params.probes for _ in "xy"]
        msg.channel_names = names
        msg.axial_positions = [float(v) for v in z]
        msg.orientations = [float(v) for v in angles]
        msg.sensitivities = [p.sensitivity for p in params.probes for _ in "xy"]
        msg.gap_voltages = [p.gap_voltage for p in params.probes for _ in "xy"]
        msg.displacements = x[:, sl].ravel().tolist()
        msg.shaft_angles = phi[sl].tolist()
        msg.shaft_speeds = omega[sl].tolist()
        msg.keyphasor_angle = 0.0
        ns = int(round(t[start] * 1e9))
        writer.write("/rig/probes", serialize_message(msg), ns, ns)
    writer.close()
    return path
