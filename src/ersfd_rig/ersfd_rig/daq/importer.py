"""A DAQ file + channel map -> a rosbag2 recording directory as the rig's recorder writes it.

Passes over the file, each streamed chunk by chunk (memory bounded by the chunk and the pulse
list, whatever the file size):

1. statistics of every mapped channel (:class:`~ersfd_rig.daq.signal_checks.ChannelStats`: means
   for the gap voltage, pulse levels, NaN/Inf and saturation), and the time column's checks
   (backwards, gaps, a rate other than the map's: :mod:`time_base`);
2. the keyphasor channel alone: its pulses (:mod:`keyphasor`), checked for regularity; a speed
   channel instead is integrated in pass 4 and no 1X phase reference exists (one at its own
   rate, which the file must state, is read whole and interpolated linearly to the probes' time
   base; both start at the file's first sample);
3. with ``slow_roll``: the samples up to the end of that band, for its 1X vector (:mod:`runout`);
4. every channel again: repaired, converted to m, runout subtracted (:mod:`sample_conversion`),
   cut into probe blocks of 20 ms of samples (the rig's block length at 1x, :mod:`probe_blocks`)
   and written on the bag's own thread (:mod:`threaded_bag`).

The recording (``--output DIR``): ``DIR/metadata.yaml`` and ``DIR/DIR_0.mcap``, chunks
uncompressed by default (rosbag2's default; noisy float64 samples shrink by only about 7 % with
zstd, which costs half as much CPU again as the rest of the import), the rig's topics and types:
``/probes`` (ersfd_msgs/msg/ProbeBlock, with per-sample ``shaft_angles``
and ``shaft_speeds`` and the ``keyphasor_angle``), ``/speed_setpoint`` (one SpeedSetpoint, phase
RAMP, stamped at the first sample, so ``analyze`` starts the curve at the data's start; its
speed is the run's last speed), ``/probe_voltages`` (sensor_msgs/JointState, per channel the mean
probe voltage of each block [V], the rig's standard-type mirror). Stamps and log times are the
file's own time base from its first sample's time (the time column's value, else 0 s), so any
two formats of one measurement give identical recordings; the file's absolute start time, when
it has one, is kept in the provenance. Probe ``station_names`` are the pairs' names (channels
``<name>_x``, ``<name>_y``), ``axial_positions`` the map's z or the rig station's z (from the
map's rig file, else the Table 1 rig's geometry).

custom_data: ``ersfd_rig.import`` (YAML: source file, format, map text, sample rate, time base,
pulses, speed reference, defects found, slow-roll vectors, ``operating_range_rad_s``),
``ersfd_rig.operating_range`` (YAML [N_min, N_max] rad/s, when the map gives one: the separation
margins' range) and, only when the map names a rig file, ``ersfd_rig.parameters`` (that file's
YAML, as run-up records it); without one the recording carries no rig, so nothing of the model
is reported as the machine's.
"""
from __future__ import annotations

import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.custom_data import IMPORT_KEY, OPERATING_RANGE_KEY, PARAMETERS_KEY
from ersfd_rig.recording.writer import BagWriter

from . import time_base
from .bag_layout import RigTopics, create_topics, write_setpoint
from .channel_map import ChannelMap
from .import_result import ImportResult
from .keyphasor import PulseDetector, ShaftAngle, check_pulses, default_threshold
from .probe_blocks import BLOCK_DURATION, BlockWriter, probe_fields
from .probe_conversion import channel_scales
from .runout import RunoutEstimator
from .sample_conversion import Converter, SpeedTrace
from .signal_checks import ChannelStats, HoldRepair
from .source import DEFAULT_CHUNK, PREFETCH_CPU, DaqError, DaqSource, open_source, prefetch
from .threaded_bag import ThreadedBag



class _Progress:
    """Samples per channel done over every pass, told to ``callback(done, total)`` (total None
    until the file's length is known: a CSV says it only once read)."""

    def __init__(self, callback):
        self.callback = callback
        self.done, self.total = 0, None

    def update(self, n: int) -> None:
        self.done += n
        if self.callback is not None:
            self.callback(self.done, self.total)

    def expect(self, total: int) -> None:
        self.total = total


def _first_pass(source, channel_map, names, chunk, progress):
    saturation = {c.channel: p.saturation for p in channel_map.probes for c in p.channels}
    stats = {n: ChannelStats(n, saturation.get(n)) for n in names}
    timing = time_base.TimeCheck(channel_map.time) if channel_map.time else None
    for arrays in prefetch(source.read(names, chunk)):
        for name, values in zip(names, arrays):
            stats[name].feed(values)
        if timing is not None:
            timing.feed(arrays[names.index(channel_map.time)])
        progress.update(arrays[0].size)
    for name in names:
        if stats[name].n == 0:
            raise DaqError(f"{source.path.name}: channel {name!r} holds no samples")
        if stats[name].finite == 0:
            raise DaqError(f"channel {name!r}: every one of its {stats[name].n} samples is NaN or Inf")
    if timing is not None and timing.problems:
        raise DaqError(timing.problems[0])
    return stats, timing


def _pulses(source, channel_map, stats, rate, t0, chunk, progress):
    kp = channel_map.keyphasor
    s = stats[kp.channel]
    threshold, hysteresis = default_threshold(s.low, s.high)
    threshold = kp.threshold if kp.threshold is not None else threshold
    hysteresis = kp.hysteresis if kp.hysteresis is not None else max(hysteresis, 1e-12)
    detector = PulseDetector(threshold, hysteresis, kp.edge)
    repair = HoldRepair(s.low)
    for (values,) in prefetch(source.read([kp.channel], chunk)):
        detector.feed(repair.feed(values))
        progress.update(values.size)
    pulses = detector.pulses
    check_pulses(pulses, rate, t0, kp.channel, kp.max_period_change)
    return pulses, threshold


def _direction_note(channel_map, w_first: float, w_last: float) -> str | None:
    """A note when the map's ``direction`` disagrees with the speeds measured (rad/s)."""
    measured = "run_up" if w_last >= w_first else "run_down"
    if channel_map.direction in ("auto", measured):
        return None
    return (f"the map says direction {channel_map.direction}, but the speed goes from {w_first:.2f} to "
            f"{w_last:.2f} rad/s (a {measured}); the analysis takes the direction from the speeds")


def _slow_roll(source, channel_map, names, stats, scales, rate, shaft, pulses, chunk, progress):
    """(vectors, revolutions) of the slow-roll band, read up to the band's last pulse."""
    lo, hi = channel_map.slow_roll
    pulse_speed = shaft.at(pulses)[1]
    inside = np.flatnonzero((pulse_speed >= lo) & (pulse_speed <= hi))
    if inside.size < 2:
        raise DaqError(f"slow_roll = [{lo:g}, {hi:g}] rad/s: the run has no whole revolution in that band "
                       f"(its speeds: {pulse_speed.min():.2f} .. {pulse_speed.max():.2f} rad/s)")
    end = int(math.ceil(pulses[inside[-1]])) + 1
    converter = Converter(channel_map, names, stats, scales, rate, shaft, None)
    phi_at = shaft.at(pulses[[inside[0], inside[-1]]])[0]
    estimator = RunoutEstimator(len(scales), float(phi_at[0]), float(phi_at[1]))
    for arrays in prefetch(source.read(names, chunk)):
        if converter.index >= end:
            break
        d, phi, omega = converter.convert(arrays)
        estimator.feed(d, phi, omega)
        progress.update(arrays[0].size)
    return estimator.vectors, estimator.revolutions


def _rig(channel_map):
    """(rig parameters for the stations' z, the rig file's text or None)."""
    path = channel_map.rig_path()
    if path is None:
        return load_parameters(), None
    text = path.read_text()
    return load_parameters(path), text


def _provenance(source, fmt, channel_map, rate, t0, start_time, n, pulses, threshold, reference, defects,
                slow, rig_path) -> str:
    record = {"source": str(source.path), "format": fmt, "map_file": str(channel_map.source or ""),
              "map": channel_map.text, "sample_rate_hz": rate, "first_sample_time_s": t0,
              "file_start_time_unix_s": start_time, "samples_per_channel": n,
              "speed_reference": reference, "keyphasor_pulses": int(pulses.size) if pulses is not None else 0,
              "keyphasor_threshold_v": threshold,
              "phase_reference": "keyphasor" if pulses is not None else "none (speed channel: no 1X phase)",
              "probe_channels": {name: probe.channel for pair in channel_map.probes
                                 for probe, name in zip(pair.channels, pair.channel_names)},
              "defects": [d.to_dict() for d in defects], "slow_roll": slow,
              "operating_range_rad_s": list(channel_map.operating_range) if channel_map.operating_range else None,
              "direction": channel_map.direction, "rig_file": rig_path}
    return yaml.safe_dump(record, sort_keys=False)


def import_recording(path, channel_map: ChannelMap, output, fmt: str | None = None, *, chunk: int = DEFAULT_CHUNK,
                     compression: str = "none", progress=None, namespace: str = "") -> ImportResult:
    """Import the DAQ file at ``path`` into the bag directory ``output`` (module docstring).

    ``namespace``: the rig's ROS namespace; its topics are then written under ``/NAME/``, as a rig
    run under that namespace records them, so several imported rigs replay side by side.

    ``progress(done, total)``: told the samples per channel done over all passes (None: nobody
    is told). DaqError/MapError on bad input; the output directory is only created once every
    check before the writing pass has passed.
    """
    output = Path(output)
    try:
        topics = RigTopics(rig_namespace.check_namespace(namespace, "--namespace"))
    except ValueError as exc:
        raise DaqError(str(exc)) from None
    if output.exists():
        raise DaqError(f"--output {output}: already exists; give a new directory for the recording")
    main_start, read_start = time.thread_time(), PREFETCH_CPU[0]
    with open_source(path, fmt, channel_map) as source:
        result = _import(source, channel_map, output, chunk, compression, _Progress(progress), topics)
    result.cpu_seconds.update(main=time.thread_time() - main_start, reader=PREFETCH_CPU[0] - read_start)
    return result


def _own_speed_rate(source, channel_map, names) -> float | None:
    """The speed channel's rate [Hz] when the file gives it one other than the probes' (it is then
    read whole and interpolated), else None (read with the probes, sample by sample)."""
    kp = channel_map.keyphasor
    if kp.speed_channel is None:
        return None
    own = source.info(kp.speed_channel).sample_rate
    probes = [source.info(c.channel).sample_rate for p in channel_map.probes for c in p.channels]
    if own and probes[0] and abs(own - probes[0]) > time_base.RATE_TOLERANCE * probes[0]:
        return float(own)
    return None


@dataclass
class _Plan:
    """What the passes before the writing one found: the time base, the speed reference, the
    conversion, the defects."""

    rate: float                 # Hz
    t0: float                   # s, time of the first sample
    n: int                      # samples per channel
    start_time: float | None    # s since the epoch (the file's own, when it has one)
    stats: dict
    defects: list
    scales: list
    pulses: np.ndarray | None = None
    threshold: float | None = None
    shaft: ShaftAngle | None = None
    vectors: np.ndarray | None = None
    slow: dict | None = None
    notes: list = field(default_factory=list)
    names: list = field(default_factory=list)   # the channels the streaming passes read
    slow_speed: "SpeedTrace | None" = None      # a speed channel at its own rate

    def reference(self, kp) -> str:
        return f"keyphasor {kp.channel!r}" if kp.channel else f"speed channel {kp.speed_channel!r}"


def _plan(source: DaqSource, channel_map, chunk, progress) -> _Plan:
    """Passes 1-3 (module docstring): every check that can refuse the file runs here."""
    names = channel_map.channels
    source.require(names)
    kp = channel_map.keyphasor
    speed_rate = _own_speed_rate(source, channel_map, names)
    if speed_rate is not None:
        names = [n for n in names if n != kp.speed_channel]
    file_rate, start_time, length = time_base.file_rate(source, [n for n in names if n != channel_map.time])
    passes = 2 + (kp.channel is not None) + (channel_map.slow_roll is not None)
    if length is not None:
        progress.expect(length * passes)
    stats, timing = _first_pass(source, channel_map, names, chunk, progress)
    rate = time_base.sample_rate(channel_map, file_rate, timing, source)
    n = stats[names[0]].n
    t0 = timing.first if timing is not None else 0.0
    progress.expect(n * passes)
    defects = [d for name in names if name != channel_map.time for d in stats[name].defects(t0, rate)
               if not (d.kind == "saturated" and name in (kp.channel, kp.speed_channel))]
    plan = _Plan(rate=rate, t0=t0, n=n, start_time=start_time, stats=stats, defects=defects,
                 scales=channel_scales(channel_map, {k: s.mean for k, s in stats.items()}), names=names)
    if speed_rate is not None:
        plan.slow_speed = SpeedTrace.read(source, kp, speed_rate)
        plan.notes.append(f"speed channel {kp.speed_channel!r} at its own rate {speed_rate:g} Hz, interpolated "
                          f"linearly to the probes' {rate:g} Hz (both from the file's first sample)")
    if kp.channel is not None:
        plan.pulses, plan.threshold = _pulses(source, channel_map, stats, rate, t0, chunk, progress)
        plan.shaft = ShaftAngle(plan.pulses, rate, kp.angle, kp.pulses_per_rev)
    else:
        plan.notes.append("speed from a speed channel: no keyphasor, so the 1X phase is not available")
    if channel_map.slow_roll is not None:
        if plan.shaft is None:
            raise DaqError("slow_roll needs a keyphasor pulse channel (a 1X phase reference); the map gives "
                           "keyphasor.speed_channel")
        plan.vectors, revs = _slow_roll(source, channel_map, names, stats, plan.scales, rate, plan.shaft,
                                        plan.pulses, chunk, progress)
        names_out = channel_map.probe_channel_names
        plan.slow = {"band_rad_s": list(channel_map.slow_roll), "revolutions": revs,
                     "vectors_m": {c: [float(v.real), float(v.imag)] for c, v in zip(names_out, plan.vectors)},
                     "amplitudes_m": {c: float(abs(v)) for c, v in zip(names_out, plan.vectors)}}
    return plan


def _custom_data(source, channel_map, plan: _Plan, rig_text: str | None) -> dict:
    """The bag's custom_data (module docstring)."""
    custom = {IMPORT_KEY: _provenance(source, source.format, channel_map, plan.rate, plan.t0, plan.start_time,
                                      plan.n, plan.pulses, plan.threshold, plan.reference(channel_map.keyphasor),
                                      plan.defects, plan.slow, str(channel_map.rig_path() or "") or None)}
    if rig_text is not None:
        custom[PARAMETERS_KEY] = rig_text
    if channel_map.operating_range is not None:
        custom[OPERATING_RANGE_KEY] = yaml.safe_dump(list(channel_map.operating_range), default_flow_style=True)
    return custom


def _import(source: DaqSource, channel_map, output, chunk, compression, progress, topics: RigTopics) -> ImportResult:
    plan = _plan(source, channel_map, chunk, progress)
    geometry, rig_text = _rig(channel_map)
    fields = probe_fields(channel_map, plan.scales, geometry)
    bag = BagWriter(output, custom_data=_custom_data(source, channel_map, plan, rig_text),
                    compression=compression, fsync=False)
    create_topics(bag, topics)
    threaded = ThreadedBag(bag)
    try:
        blocks, w_first, w_last, w_lo, w_hi = _write(threaded, source, channel_map, plan, fields, chunk, progress,
                                                     topics)
        threaded.close()
    except BaseException:
        try:
            threaded.close()
        finally:
            shutil.rmtree(output, ignore_errors=True)   # no half import that looks like a whole one
        raise
    note = _direction_note(channel_map, w_first, w_last)
    mapped = [x for x in plan.names if x != channel_map.time]
    return ImportResult(source=source.path, format=source.format, output=output, sample_rate=plan.rate,
                        samples=plan.n, channels=fields["channel_names"], blocks=blocks,
                        pulses=0 if plan.pulses is None else int(plan.pulses.size), duration=plan.n / plan.rate,
                        speed_range=(w_lo, w_hi), speed_reference=plan.reference(channel_map.keyphasor),
                        defects=plan.defects, slow_roll=plan.slow,
                        rig=str(channel_map.rig_path()) if channel_map.rig else None,
                        raw_bytes=8 * plan.n * len(mapped), notes=plan.notes + ([note] if note else []),
                        namespace=topics.namespace, probe_topic=topics.probes,
                        cpu_seconds={"writer": threaded.cpu_seconds})


def _write(bag, source, channel_map, plan: _Plan, fields, chunk, progress, topics: RigTopics):
    """Pass 4: every sample converted and written in probe blocks; (blocks, first, last, lowest,
    highest speed [rad/s])."""
    converter = Converter(channel_map, plan.names, plan.stats, plan.scales, plan.rate, plan.shaft, plan.vectors,
                           plan.slow_speed)
    writer = BlockWriter(bag, plan.rate, plan.t0, max(1, int(round(BLOCK_DURATION * plan.rate))), fields,
                          plan.scales, topics)
    w_first = w_last = None
    w_lo, w_hi = math.inf, -math.inf
    for arrays in prefetch(source.read(plan.names, chunk)):
        d, phi, omega = converter.convert(arrays)
        if w_first is None:
            w_first = float(omega[0])
            w_end = float(plan.shaft.at(np.array([plan.n - 1.0]))[1][0]) if plan.shaft is not None else None
            write_setpoint(bag, plan.t0, plan.n / plan.rate, w_first, w_end, topics)
        w_last = float(omega[-1])
        w_lo, w_hi = min(w_lo, float(omega.min())), max(w_hi, float(omega.max()))
        writer.add(d, phi, omega)
        progress.update(arrays[0].size)
    writer.finish()
    return writer.blocks, w_first, w_last, w_lo, w_hi

