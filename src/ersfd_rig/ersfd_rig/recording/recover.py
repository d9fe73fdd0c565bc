"""Rebuild a whole MCAP file from one cut short (crash, SIGKILL, power loss, partial copy).

Every complete message is kept: those of whole chunks and the complete ones at the start of a
chunk cut in the middle. A corrupt chunk (content not decompressing or failing its CRC) is
dropped whole and listed in the report with the messages it held. They are written, with their original times, bytes, schemas, channel
metadata (QoS, type hash) and the source's ``custom_data``/``ros_distro``, to a new file with
a valid summary and final ``rosbag2`` metadata, through the same writer as recordings.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mcap.records import Channel, Message, Metadata, Schema

from .definitions import MessageDefinition
from .errors import RecordingError
from .metadata import METADATA_RECORD_KEY, METADATA_RECORD_NAME, BagMetadata, TopicMetadata
from .qos import parse_profiles
from .reader import check_file, check_profile
from .scan import TolerantScan
from .writer import BagWriter


@dataclass(frozen=True)
class RecoverReport:
    """What :func:`recover_file` kept: counts and where the source was cut (byte offset)."""

    source: str
    output: str
    messages_kept: int
    salvaged_from_partial_chunk: int
    topics: int
    source_was_complete: bool
    truncated_at: int | None
    reason: str
    dropped_chunks: tuple[dict, ...] = ()   # CorruptChunk.to_dict() of each corrupt chunk left out

    def to_dict(self) -> dict:
        return {**self.__dict__, "dropped_chunks": list(self.dropped_chunks)}

    def format_text(self) -> str:
        state = (f"was cut at byte {self.truncated_at}: {self.reason}" if not self.source_was_complete
                 else f"was complete but held {len(self.dropped_chunks)} corrupt chunk(s)" if self.dropped_chunks
                 else "was complete (rewritten anyway)")
        lines = [f"{self.source} {state}"]
        lines += [f"dropped {chunk['description']}" for chunk in self.dropped_chunks]
        lines.append(f"kept {self.messages_kept} messages on {self.topics} topics "
                     f"({self.salvaged_from_partial_chunk} from the cut chunk) -> {self.output}")
        return "\n".join(lines)


def default_output(source: Path) -> Path:
    """``run.mcap`` -> ``run.recovered.mcap`` beside it (the source is never overwritten)."""
    return source.with_name(source.stem + ".recovered.mcap")


def recover_file(source, output=None) -> RecoverReport:
    """Write every complete message of ``source`` to ``output`` (default :func:`default_output`)."""
    source = Path(source)
    output = Path(output) if output is not None else default_output(source)
    check_file(source)
    if output.suffix != ".mcap":
        raise RecordingError(f"{output}: the recovered file must end in .mcap")
    if output.resolve() == source.resolve():
        raise RecordingError(f"{output}: output must differ from the source file")
    scan = TolerantScan(source)
    records = iter(scan)
    header = next(records, None)
    if header is None or getattr(header, "profile", None) is None:
        raise RecordingError(f"{source}: no MCAP header record, nothing to recover")
    check_profile(source, header)

    schemas: dict[int, Schema] = {}
    channels: dict[int, TopicMetadata] = {}
    source_metadata: BagMetadata | None = None
    bag: BagWriter | None = None
    pending: list[tuple[TopicMetadata, MessageDefinition]] = []
    kept = 0
    try:
        for record in records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                schema = schemas.get(record.schema_id)
                topic = TopicMetadata(
                    name=record.topic, type=schema.name if schema else "",
                    serialization_format=record.message_encoding,
                    offered_qos_profiles=parse_profiles(record.metadata.get("offered_qos_profiles", "")),
                    type_description_hash=record.metadata.get("topic_type_hash", ""))
                channels[record.id] = topic
                definition = MessageDefinition(topic.type, schema.encoding if schema else "",
                                               schema.data.decode(errors="replace") if schema else "")
                if bag is None:
                    pending.append((topic, definition))
                else:
                    bag.create_topic(topic, definition)
            elif isinstance(record, Metadata):
                if (source_metadata is None and record.name == METADATA_RECORD_NAME
                        and METADATA_RECORD_KEY in record.metadata):
                    source_metadata = BagMetadata.parse(record.metadata[METADATA_RECORD_KEY])
            elif isinstance(record, Message) and record.channel_id in channels:
                if bag is None:
                    bag = _open_output(output, source_metadata, pending)
                bag.write(channels[record.channel_id].name, record.data, record.log_time, record.publish_time)
                kept += 1
        if bag is None:
            bag = _open_output(output, source_metadata, pending)
    finally:
        if bag is not None:
            bag.close()
    return RecoverReport(source=str(source), output=str(output), messages_kept=kept,
                         salvaged_from_partial_chunk=scan.salvaged_from_partial_chunk,
                         topics=len(channels), source_was_complete=scan.complete,
                         truncated_at=scan.truncated_at, reason=scan.reason,
                         dropped_chunks=tuple(c.to_dict() for c in scan.corrupt_chunks))


def _open_output(output: Path, source_metadata: BagMetadata | None, topics) -> BagWriter:
    bag = BagWriter(output,
                    custom_data=source_metadata.custom_data if source_metadata else None,
                    ros_distro=source_metadata.ros_distro if source_metadata else None)
    for topic, definition in topics:
        bag.create_topic(topic, definition)
    return bag
