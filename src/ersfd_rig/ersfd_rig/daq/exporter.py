"""A recording -> a DAQ file (csv, tdms, hdf5, mat, uff58) for MATLAB, LabVIEW and the like, plus the
channel map that imports it again.

Channels, one sample per probe-block sample, on the recording's time base:

- ``Time`` [s]: the samples' times (the probe blocks' stamps + k / sample_rate);
- one channel per probe (``damper_x``, ...): displacement d [m] (``units="si"``), or the probe's
  voltage V = gap_voltage - sensitivity d [V] (``units="volts"``, the ProbeBlock convention);
- ``Keyphasor`` [V]: a once-per-revolution pulse rebuilt from the shaft angle: 0 V, rising to 5 V
  where phi - keyphasor_angle passes 0 (mod 2 pi), falling at half a turn. Its rising edge is
  linear over EDGE_SAMPLES samples, so the importer's linear interpolation at the 2.5 V midpoint
  puts the mark back at the same angle to within the curvature of phi over those samples
  (alpha (EDGE_SAMPLES / f_s)^2 / 8 rad: 1e-7 rad at 10 rad/s^2 and 10 kHz), not half a sample;
- ``Speed`` [rpm]: the shaft speed omega.

Beside the file, ``<file>.map.yaml`` maps these channels back (probe pairs by station, their
angles, axial positions, sensitivity and gap voltage), so ``import FILE --map FILE.map.yaml``
gives the recording's analysis again. A time gap in the recording (lost probe blocks) is kept as
it is in Time; the importer will then refuse the file naming the gap.

Memory: csv, tdms, hdf5 and mat are written block by block (mat as MATLAB v7.3, which is HDF5
with MATLAB's header: ``load`` in MATLAB, h5py in Python); UFF58 holds each channel whole, as
its records are written whole (8 B per sample and channel).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ersfd_rig.analysis.samples import ProbeBlockData
from ersfd_rig.physics.units import RPM_PER_RAD_S, TWO_PI
from ersfd_rig.recording import BagReader, rig_namespace
from ersfd_rig.recording.message_types import PROBE_TYPE

from .formats import EXPORT_FORMATS, EXPORT_UNITS
from .source import DaqError

UNITS = EXPORT_UNITS
PULSE_VOLTS = 5.0
EDGE_SAMPLES = 3.0
FLUSH_SAMPLES = 1 << 16
TDMS_GROUP = "Rig"
MAT_HEADER = b"MATLAB 7.3 MAT-file, Platform: ersfd-rig, HDF5 schema 1.00 ."


@dataclass
class ExportResult:
    source: Path
    output: Path
    map_path: Path
    format: str
    units: str
    channels: list[str]
    samples: int
    sample_rate: float
    blocks: int

    def to_dict(self) -> dict:
        return {"source": str(self.source), "output": str(self.output), "map": str(self.map_path),
                "format": self.format, "units": self.units, "channels": self.channels,
                "samples_per_channel": self.samples, "sample_rate_hz": self.sample_rate, "probe_blocks": self.blocks}

    def format_text(self) -> str:
        return (f"exported {self.blocks} probe blocks of {self.source} -> {self.output} ({self.format}, "
                f"probes in {'m' if self.units == 'si' else 'V'})\n"
                f"{len(self.channels)} channels ({', '.join(self.channels)}), {self.samples} samples each at "
                f"{self.sample_rate:g} Hz\nmap: {self.map_path} (import it back with --map)")


def keyphasor_pulse(phi: np.ndarray, omega: np.ndarray, keyphasor_angle: float, sample_rate: float) -> np.ndarray:
    """The pulse channel [V] of the module docstring at shaft angles ``phi`` [rad]."""
    u = np.mod(phi - keyphasor_angle + math.pi, TWO_PI) - math.pi        # angle since the mark, [-pi, pi)
    width = np.maximum(EDGE_SAMPLES * np.abs(omega) / sample_rate, 1e-9)  # rad over EDGE_SAMPLES samples
    return PULSE_VOLTS * np.clip(0.5 + u / width, 0.0, 1.0)


def channel_names(first: ProbeBlockData) -> list[str]:
    return ["Time", "Keyphasor", "Speed"] + list(first.channel_names)


def _columns(block: ProbeBlockData, units: str, sensitivities, gaps) -> list[np.ndarray]:
    if block.shaft_angles.size != block.n:
        raise DaqError(f"probe block {block.sequence} at t = {block.t0:.4f} s has no shaft angles (keyphasor "
                       f"lost); the export needs them for the Keyphasor and Speed channels")
    probes = block.displacements
    if units == "volts":
        probes = gaps[:, None] - sensitivities[:, None] * probes
    return [block.times, keyphasor_pulse(block.shaft_angles, block.shaft_speeds, block.keyphasor_angle,
                                         block.sample_rate),
            block.shaft_speeds * RPM_PER_RAD_S, *probes]


def export_map(first: ProbeBlockData, units: str, sensitivities, gaps, fmt: str = "csv") -> dict:
    """The channel map of an exported file (the importer's schema); UFF58 records carry their
    time base themselves, so its map names no time channel."""
    probes = []
    for pair in first.pairs():
        entry = {"name": pair.station, "station": float(pair.axial_position),
                 "x": {"channel": pair.x_name, "angle_deg": math.degrees(pair.theta_x)},
                 "y": {"channel": pair.y_name, "angle_deg": math.degrees(pair.theta_y)}}
        if units == "volts":
            entry.update(sensitivity=float(sensitivities[pair.x]), unit="V/m", gap_voltage=float(gaps[pair.x]))
        else:
            entry.update(sensitivity=1.0, unit="m")
        probes.append(entry)
    node = {"sample_rate": float(first.sample_rate), "time": "Time", "rotation": "ccw",
            "keyphasor": {"channel": "Keyphasor", "threshold": PULSE_VOLTS / 2, "hysteresis": PULSE_VOLTS / 10,
                          "edge": "rising", "angle_deg": math.degrees(first.keyphasor_angle), "pulses_per_rev": 1},
            "probes": probes, "direction": "auto"}
    if fmt == "uff58":
        del node["time"]
    return node


class _Csv:
    def __init__(self, path, names):
        self.f = open(path, "w", newline="")
        self.f.write(",".join(names) + "\n")

    def write(self, cols):
        np.savetxt(self.f, np.column_stack(cols), delimiter=",", fmt="%.17g")

    def close(self):
        self.f.close()


class _Tdms:
    def __init__(self, path, names, rate):
        from nptdms import TdmsWriter

        self.names, self.rate = names, rate
        self.writer = TdmsWriter(path)
        self.writer.__enter__()
        self.first = True

    def write(self, cols):
        from nptdms import ChannelObject, GroupObject, RootObject

        objects = []
        if self.first:
            objects = [RootObject({"name": "ersfd-rig export"}), GroupObject(TDMS_GROUP)]
        props = {"wf_increment": 1.0 / self.rate, "wf_start_offset": float(cols[0][0])} if self.first else {}
        objects += [ChannelObject(TDMS_GROUP, n, np.ascontiguousarray(c), properties=props)
                    for n, c in zip(self.names, cols)]
        self.writer.write_segment(objects)
        self.first = False

    def close(self):
        self.writer.__exit__(None, None, None)


class _Hdf5:
    def __init__(self, path, names, rate, matlab=False):
        import h5py

        self.matlab = matlab
        self.f = h5py.File(path, "w", userblock_size=512 if matlab else 0)
        self.sets = []
        for n in names:
            shape, maxshape = ((1, 0), (1, None)) if matlab else ((0,), (None,))
            ds = self.f.create_dataset(n, shape=shape, maxshape=maxshape, dtype="f8",
                                       chunks=(1, FLUSH_SAMPLES) if matlab else (FLUSH_SAMPLES,))
            if matlab:
                ds.attrs["MATLAB_class"] = np.bytes_("double")
            else:
                ds.attrs["sample_rate"] = rate
            self.sets.append(ds)
        self.path = path

    def write(self, cols):
        for ds, c in zip(self.sets, cols):
            n = ds.shape[-1]
            if self.matlab:
                ds.resize((1, n + c.size))
                ds[0, n:] = c
            else:
                ds.resize((n + c.size,))
                ds[n:] = c

    def close(self):
        self.f.close()
        if self.matlab:
            with open(self.path, "r+b") as f:
                f.write(MAT_HEADER.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")


class _Uff58:
    def __init__(self, path, names, rate):
        self.path, self.names, self.rate = Path(path), names, rate
        self.parts = [[] for _ in names]

    def write(self, cols):
        for p, c in zip(self.parts, cols):
            p.append(np.array(c))

    def close(self):
        import pyuff

        self.path.unlink(missing_ok=True)
        uff = pyuff.UFF(str(self.path))
        t = np.concatenate(self.parts[0])
        units = {"Keyphasor": "V", "Speed": "rpm"}
        for i, (name, parts) in enumerate(zip(self.names[1:], self.parts[1:])):   # Time is each record's x
            data = np.concatenate(parts)
            dset = pyuff.prepare_58(binary=1, id1=name, id2="ersfd-rig export", func_type=1, rsp_node=i + 1, rsp_dir=1,
                                    ref_node=0, ref_dir=0, ord_data_type=4, abscissa_spacing=1,
                                    abscissa_spec_data_type=17, ordinate_spec_data_type=1, orddenom_spec_data_type=0,
                                    rsp_ent_name="probe", ref_ent_name="none", data=data, x=t,
                                    ordinate_axis_units_lab=units.get(name, "m" if "_" in name else "V"),
                                    abscissa_axis_units_lab="s")
            uff.write_sets(dset, mode="add")   # one set at a time: pyuff's list "overwrite" drops the first


def _sink(fmt: str, path: Path, names, rate):
    if fmt == "csv":
        return _Csv(path, names)
    if fmt == "tdms":
        return _Tdms(path, names, rate)
    if fmt in ("hdf5", "mat"):
        return _Hdf5(path, names, rate, matlab=fmt == "mat")
    return _Uff58(path, names, rate)


def _probe_topic(reader: BagReader, namespace: str | None = None) -> str:
    """The probe topic to export: the rig ``namespace``'s (``/NAME/probes``), else the only one."""
    found = sorted(t.name for t in reader.topics.values() if t.type == PROBE_TYPE)
    if namespace is not None:
        topic = rig_namespace.topic(namespace, "probes")
        if topic not in found:
            raise DaqError(f"{reader.path}: --namespace {namespace!r}: no {PROBE_TYPE} topic {topic}; "
                           f"the recording has {', '.join(found) or 'none'}")
        return topic
    if len(found) != 1:
        raise DaqError(f"{reader.path}: {len(found)} {PROBE_TYPE} topics ({', '.join(found) or 'none'}); "
                       f"the export needs exactly one (--namespace NAME chooses a rig's /NAME/probes)")
    return found[0]


def export_recording(recording, fmt: str, output, *, units: str = "si", progress=None,
                     namespace: str | None = None) -> ExportResult:
    """Write the probe blocks of ``recording`` to ``output`` in ``fmt`` (module docstring);
    ``progress(done, total)`` is told the probe blocks written (None: nobody is told);
    ``namespace``: the rig of a recording of several (None: the recording's only probe topic)."""
    if fmt not in EXPORT_FORMATS:
        raise DaqError(f"--format {fmt!r}: allowed {', '.join(EXPORT_FORMATS)}")
    if units not in UNITS:
        raise DaqError(f"--units {units!r}: allowed {', '.join(UNITS)}")
    reader = BagReader(recording)
    topic = _probe_topic(reader, namespace)
    total = reader.topics[topic].message_count
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    sink = first = None
    pending, pending_n, samples, blocks = [], 0, 0, 0
    try:
        for _, msg in reader.decoded([topic]):
            block = ProbeBlockData.from_message(msg)
            if first is None:
                first = block
                sens, gaps = np.asarray(msg.sensitivities, float), np.asarray(msg.gap_voltages, float)
                sink = _sink(fmt, output, channel_names(first), first.sample_rate)
            elif block.channel_names != first.channel_names or block.sample_rate != first.sample_rate:
                raise DaqError(f"probe block {block.sequence}: channels or sample rate change from the first "
                               f"block's; one file holds one channel set at one rate")
            pending.append(_columns(block, units, sens, gaps))
            pending_n += block.n
            samples += block.n
            blocks += 1
            if progress is not None:
                progress(blocks, total)
            if pending_n >= FLUSH_SAMPLES:
                sink.write([np.concatenate(c) for c in zip(*pending)])
                pending, pending_n = [], 0
        if first is None:
            raise DaqError(f"{reader.path}: topic {topic} has no probe blocks")
        if pending:
            sink.write([np.concatenate(c) for c in zip(*pending)])
    finally:
        if sink is not None:
            sink.close()
    map_path = output.with_name(output.name + ".map.yaml")
    node = export_map(first, units, sens, gaps, fmt)
    map_path.write_text("# channel map of " + output.name + " (ersfd-rig export), for ersfd-rig import\n"
                        + yaml.safe_dump(node, sort_keys=False))
    return ExportResult(source=Path(recording), output=output, map_path=map_path, format=fmt, units=units,
                        channels=channel_names(first), samples=samples, sample_rate=first.sample_rate, blocks=blocks)
