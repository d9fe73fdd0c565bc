"""What an import did: the summary ``import`` prints, and its ``--json``.

Apart from :mod:`.importer` because it is the import's output contract (the JSON keys), read by
the command and the tests, while the importer's passes are its inside. Units: Hz, s, rad/s.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class ImportResult:
    """What an import did (``to_dict`` is ``import --json``)."""

    source: Path
    format: str
    output: Path
    sample_rate: float
    samples: int
    channels: list[str]
    blocks: int
    pulses: int
    duration: float
    speed_range: tuple[float, float]
    speed_reference: str
    defects: list = field(default_factory=list)
    slow_roll: dict | None = None
    rig: str | None = None
    raw_bytes: int = 0
    notes: list[str] = field(default_factory=list)
    cpu_seconds: dict = field(default_factory=dict)   # per thread: main, reader (prefetch), writer
    namespace: str = ""                 # the rig's ROS namespace ("": none)
    probe_topic: str = "/probes"        # where its probe blocks are, /NAME/probes in a namespace

    def to_dict(self) -> dict:
        return {"source": str(self.source), "format": self.format, "output": str(self.output),
                "sample_rate_hz": self.sample_rate, "samples_per_channel": self.samples,
                "channels": self.channels, "probe_blocks": self.blocks, "keyphasor_pulses": self.pulses,
                "duration_s": self.duration, "speed_range_rad_s": list(self.speed_range),
                "speed_reference": self.speed_reference, "defects": [d.to_dict() for d in self.defects],
                "defect_count": sum(d.samples for d in self.defects), "slow_roll": self.slow_roll,
                "rig": self.rig, "raw_bytes": self.raw_bytes, "notes": self.notes, "cpu_seconds": self.cpu_seconds,
                "namespace": self.namespace, "probe_topic": self.probe_topic}

    def format_text(self) -> str:
        lo, hi = self.speed_range
        lines = [f"imported {self.source.name} ({self.format}) -> {self.output}"
                 + (f" (rig {self.namespace}: {self.probe_topic})" if self.namespace else ""),
                 f"{len(self.channels)} probe channels ({', '.join(self.channels)}) at {self.sample_rate:g} Hz, "
                 f"{self.samples} samples each ({self.duration:.3f} s), {self.blocks} probe blocks",
                 f"speed: {lo:.2f} .. {hi:.2f} rad/s from {self.speed_reference}"
                 + (f" ({self.pulses} pulses)" if self.pulses else ""),
                 f"rig: {self.rig or 'none (no model figures: the map names no rig file)'}"]
        if self.slow_roll:
            lines.append(f"slow roll: 1X runout of {self.slow_roll['revolutions']:.1f} revolutions in "
                         f"{self.slow_roll['band_rad_s']} rad/s subtracted")
        lines.append(f"defects: {len(self.defects) or 'none'}")
        lines += [f"  {d.text()}" for d in self.defects]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)
