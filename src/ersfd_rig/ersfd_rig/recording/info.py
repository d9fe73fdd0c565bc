"""A ``ros2 bag info``-like summary of a recording (file or bag directory)."""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone

from . import rig_namespace
from .installed_types import message_class
from .reader import BagReader


def _size_text(size: int) -> str:
    value = float(size)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if value < 1024 or unit == "GiB":
            return f"{value:.1f} {unit}" if unit != "B" else f"{size} B"
        value /= 1024
    return f"{size} B"


def _time_text(ns: int | None) -> str:
    if ns is None:
        return "-"
    stamp = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f"{stamp:%b %d %Y %H:%M:%S}.{(ns // 1_000_000) % 1000:03d} UTC ({ns // 10**9}.{ns % 10**9:09d})"


@dataclass(frozen=True)
class BagInfo:
    """Files, size, times (ns since the epoch), duration (s), topics with counts and installed types;
    the rig namespaces its ProbeBlocks are in (``namespaces``: "" for the root) and, if one was
    chosen (``namespace``), the topics of that rig only (the totals stay the recording's)."""

    path: str
    files: list[dict]
    bag_size: int
    storage_id: str
    ros_distro: str
    complete: bool
    duration_s: float
    start_ns: int | None
    end_ns: int | None
    message_count: int
    compression: list[str]
    topics: list[dict]
    corrupt_chunks: list[dict]    # CorruptChunk.to_dict() of every chunk skipped
    messages_lost: int            # messages those chunks held (not in the topic counts)
    namespaces: list[str]         # the rigs recorded: namespaces of the ProbeBlock topics
    namespace: str | None = None  # the rig whose topics are listed (None: every topic)

    @classmethod
    def of(cls, reader: BagReader, namespace: str | None = None) -> "BagInfo":
        """The summary of ``reader``; with ``namespace``, only that rig's topics are listed."""
        start, end = reader.start_time, reader.end_time
        topics = []
        for t in sorted(reader.topics.values(), key=lambda t: t.name):
            if namespace is not None and not rig_namespace.in_namespace(namespace, t.name):
                continue
            installed = message_class(t.type) is not None
            topics.append({"name": t.name, "type": t.type, "count": t.message_count,
                           "lost_in_corrupt_chunks": t.lost_in_corrupt_chunks,
                           "serialization_format": t.serialization_format,
                           "type_installed": installed,
                           "definition_installed": installed and reader.installed_matches(t.name),
                           "offered_qos_profiles": [p.to_node() for p in t.offered_qos_profiles],
                           "type_description_hash": t.type_description_hash})
        return cls(
            path=str(reader.path),
            files=[{"path": str(f.path), "size": f.size, "complete": f.complete, "messages": f.message_count,
                    "chunks": f.chunk_count, "library": f.library, "truncation": f.truncation,
                    "summary_problem": f.summary_problem}
                   for f in reader.files],
            bag_size=sum(f.size for f in reader.files), storage_id="mcap", ros_distro=reader.ros_distro,
            complete=reader.complete,
            duration_s=(end - start) / 1e9 if start is not None else 0.0,
            start_ns=start, end_ns=end, message_count=reader.message_count,
            compression=sorted(set().union(*(f.compressions for f in reader.files))),
            topics=topics, corrupt_chunks=[c.to_dict() for c in reader.corrupt_chunks],
            messages_lost=reader.messages_lost, namespaces=rig_namespace.recorded_rigs(reader), namespace=namespace)

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    def format_text(self) -> str:
        width = 20
        lines = [f"{'Files:':<{width}}{self.files[0]['path']}"]
        lines += [" " * width + f["path"] for f in self.files[1:]]
        state = "yes" if self.complete else "no (cut short: readable up to the cut; run `ersfd-rig recover`)"
        lines += [
            f"{'Bag size:':<{width}}{_size_text(self.bag_size)}",
            f"{'Storage id:':<{width}}{self.storage_id}",
            f"{'ROS Distro:':<{width}}{self.ros_distro or '-'}",
            f"{'Complete:':<{width}}{state}",
            f"{'Duration:':<{width}}{self.duration_s:.9f}s",
            f"{'Start:':<{width}}{_time_text(self.start_ns)}",
            f"{'End:':<{width}}{_time_text(self.end_ns)}",
            f"{'Messages:':<{width}}{self.message_count}",
            f"{'Chunk compression:':<{width}}{', '.join(self.compression) or '-'}",
        ]
        if len(self.namespaces) > 1 or any(self.namespaces):
            lines.append(f"{'Rigs:':<{width}}{rig_namespace.listing(self.namespaces)}"
                         + ("" if self.namespace is None else
                            f" (topics of {rig_namespace.node_namespace(self.namespace)} listed)"))
        lines += [f"{'Summary:':<{width}}not used, {f['summary_problem']}; read record by record"
                  for f in self.files if f["summary_problem"]]
        label = "Corrupt chunks:"
        for chunk in self.corrupt_chunks:
            lines.append(f"{label:<{width}}{chunk['description']}")
            label = ""
        label = "Topic information:"
        for topic in self.topics:
            note = "" if topic["type_installed"] else " | type not installed (skipped by play)"
            if topic["type_installed"] and not topic["definition_installed"]:
                note = " | recorded with another definition than the installed one (converted by play)"
            if topic["lost_in_corrupt_chunks"]:
                note += f" | Lost: {topic['lost_in_corrupt_chunks']} (corrupt chunks)"
            lines.append(f"{label:<{width}}Topic: {topic['name']} | Type: {topic['type']} | "
                         f"Count: {topic['count']} | Serialization Format: {topic['serialization_format']}{note}")
            label = ""
        if not self.topics:
            lines.append(f"{label:<{width}}-")
        return "\n".join(lines)
