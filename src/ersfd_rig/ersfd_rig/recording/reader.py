"""Reading recordings: one ``.mcap`` file or a rosbag2 bag directory, ours or rosbag2's.

``BagReader(path)`` checks every file (exists, not empty, MCAP magic, profile ``ros2``) and
raises :class:`RecordingError` naming the file and why. Whole files are read through their
summary (messages in log-time order); a file cut short (no summary: crash, SIGKILL, power
loss) is read record by record up to the cut, in file order (see :mod:`.scan`); ``complete``
tells which. Every chunk's CRC is checked when the file is opened (:mod:`.integrity`): a corrupt
chunk is skipped whole, named in ``corrupt_chunks`` with the messages per topic it held, which
the topic counts leave out; a summary failing its CRC is ignored and the file read record by
record. Iterate :class:`RawMessage` (topic, type, log_time, publish_time, CDR bytes) with
:meth:`BagReader.messages` (:meth:`BagReader.last_message`: a topic's newest one, read from the
end of a whole file), or decoded messages with :meth:`BagReader.decoded`: with the
installed Python type (``rclpy.serialization.deserialize_message``) when it is importable and
its definition is the one stored in the file, otherwise from the stored schema (``mcap_ros2``'s
dynamic decoder, for ``ros2msg``): a recording made before a message changed stays readable.
"""
from __future__ import annotations

import mmap
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

from mcap.exceptions import McapError
from mcap.reader import SeekingReader, make_reader
from mcap.summary import Summary
from mcap.records import Channel, Header, Message, Metadata, Schema

from .definitions import DefinitionNotFound, DefinitionSource
from .errors import RecordingError
from .installed_types import message_class
from .integrity import CorruptChunk, summary_crc_mismatch, verify_chunks
from .metadata import METADATA_FILENAME, METADATA_RECORD_KEY, METADATA_RECORD_NAME, BagMetadata, read_metadata_file
from .qos import QosProfile, parse_profiles
from .scan import MAGIC, TolerantScan
from .writer import MESSAGE_ENCODING, PROFILE


def _fields_only(definition: str) -> list[str]:
    """A ros2msg definition without comments, blank lines and repeated spaces."""
    lines = (" ".join(line.split("#", 1)[0].split()) for line in definition.splitlines())
    return [line for line in lines if line]


@dataclass(frozen=True)
class RawMessage:
    """One recorded message: times in ns since the epoch, ``data`` the CDR bytes as received."""

    topic: str
    type: str
    log_time: int
    publish_time: int
    data: bytes


@dataclass
class TopicInfo:
    """A recorded topic as the files describe it (channel metadata and schema)."""

    name: str
    type: str
    serialization_format: str
    offered_qos_profiles: tuple[QosProfile, ...]
    type_description_hash: str
    schema_encoding: str
    schema_text: str
    message_count: int = 0        # readable messages
    lost_in_corrupt_chunks: int = 0


@dataclass
class FileSummary:
    """One MCAP file: whole or cut, counts, times (ns since the epoch), chunk compressions.

    ``indexed``: read through its (CRC-checked) summary; ``corrupt_chunks``: chunks skipped;
    ``summary_problem``: why a footer's summary was not used ('' if it was or there is none)."""

    path: Path
    size: int
    library: str
    complete: bool
    message_count: int = 0
    start_time: int | None = None
    end_time: int | None = None
    chunk_count: int = 0
    compressions: set[str] = field(default_factory=set)
    rosbag2_metadata: BagMetadata | None = None
    truncation: str = ""
    indexed: bool = False
    corrupt_chunks: list[CorruptChunk] = field(default_factory=list)
    summary_problem: str = ""

    @property
    def messages_lost(self) -> int:
        """Messages the corrupt chunks held, as far as their message indexes tell."""
        return sum(c.messages_lost or 0 for c in self.corrupt_chunks)


def _file_index(path: Path):
    """Sort key of rosbag2 file names ``<bag>_<N>.mcap``: by N, then by name."""
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match.group(1)) if match else -1, path.name)


def _bag_files(bag_dir: Path) -> list[Path]:
    """Files of a bag directory: as ``metadata.yaml`` lists them, else every ``*.mcap`` in order."""
    if (bag_dir / METADATA_FILENAME).is_file():
        metadata = read_metadata_file(bag_dir)
        files = [bag_dir / p for p in metadata.relative_file_paths]
        if files and all(f.is_file() for f in files):
            return files
    files = sorted(bag_dir.glob("*.mcap"), key=_file_index)
    if not files:
        raise RecordingError(f"{bag_dir}: a directory with no .mcap files, not a rosbag2 MCAP bag")
    return files


def check_file(path: Path) -> int:
    if not path.exists():
        raise RecordingError(f"{path}: no such file or bag directory")
    if not path.is_file():
        raise RecordingError(f"{path}: not a regular file")
    size = path.stat().st_size
    if size == 0:
        raise RecordingError(f"{path}: empty file (0 bytes), not an MCAP recording")
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
    if head != MAGIC:
        raise RecordingError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
    return size


def check_profile(path: Path, header: Header) -> None:
    if header.profile != PROFILE:
        raise RecordingError(f"{path}: MCAP profile is '{header.profile}', expected '{PROFILE}' "
                             f"(a ROS 2 / rosbag2 recording)")


def _rosbag2_metadata(path: Path, records: Iterable[Metadata]) -> BagMetadata | None:
    last = None
    for record in records:
        if record.name == METADATA_RECORD_NAME and METADATA_RECORD_KEY in record.metadata:
            last = record.metadata[METADATA_RECORD_KEY]
    if not last:
        return None
    try:
        return BagMetadata.parse(last)
    except RecordingError as exc:
        raise RecordingError(f"{path}: {exc}") from exc


def _topic_info(channel: Channel, schema: Schema | None) -> TopicInfo:
    return TopicInfo(
        name=channel.topic,
        type=schema.name if schema else "",
        serialization_format=channel.message_encoding,
        offered_qos_profiles=parse_profiles(channel.metadata.get("offered_qos_profiles", "")),
        type_description_hash=channel.metadata.get("topic_type_hash", ""),
        schema_encoding=schema.encoding if schema else "",
        schema_text=schema.data.decode(errors="replace") if schema else "",
    )


def _has_footer(data) -> bool:
    return len(data) >= 2 * len(MAGIC) and data[-len(MAGIC):] == MAGIC


def _without_chunks(summary: Summary, offsets: set[int]) -> Summary:
    """A copy of ``summary`` whose chunk indexes leave out the chunks starting at ``offsets``."""
    copy = Summary()
    copy.statistics, copy.schemas, copy.channels = summary.statistics, summary.schemas, summary.channels
    copy.attachment_indexes, copy.metadata_indexes = summary.attachment_indexes, summary.metadata_indexes
    copy.chunk_indexes = [c for c in summary.chunk_indexes if c.chunk_start_offset not in offsets]
    return copy


class _CheckedReader(SeekingReader):
    """mcap's seeking reader over a summary already checked (corrupt chunks left out), checking
    each chunk's CRC again as it reads it."""

    def __init__(self, stream, summary: Summary):
        super().__init__(stream, validate_crcs=True)
        self._checked = summary

    def get_summary(self) -> Summary:
        return self._checked


class BagReader:
    """A recording opened for reading; see the module docstring."""

    def __init__(self, path):
        self.path = Path(path)
        if self.path.is_dir():
            paths = _bag_files(self.path)
        else:
            paths = [self.path]
        self.topics: dict[str, TopicInfo] = {}
        self._readable_summaries: dict[Path, Summary] = {}   # indexed files: summary without corrupt chunks
        self.files = [self._summarize(p) for p in paths]

    # -- opening -------------------------------------------------------------------------------
    def _summarize(self, path: Path) -> FileSummary:
        size = check_file(path)
        with open(path, "rb") as f:
            reader = make_reader(f)
            try:
                header = reader.get_header()
            except Exception as exc:
                raise RecordingError(f"{path}: MCAP header unreadable ({exc})") from exc
            check_profile(path, header)
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
                problem = summary_crc_mismatch(data)
                summary = None
                if not problem:
                    try:
                        summary = reader.get_summary()
                    except Exception as exc:
                        problem = f"summary unreadable ({exc})" if _has_footer(data) else ""
                if summary is not None and summary.statistics is not None:
                    corrupt = verify_chunks(path, data, summary)
                    return self._from_summary(path, size, header, reader, summary, corrupt)
        result = self._from_scan(path, size, header)
        result.summary_problem = problem
        return result

    def _from_summary(self, path, size, header, reader, summary, corrupt) -> FileSummary:
        stats = summary.statistics
        lost: dict[str, int] = {}
        for chunk in corrupt:
            for topic, n in chunk.lost.items():
                lost[topic] = lost.get(topic, 0) + n
        for channel_id, channel in summary.channels.items():
            info = self.topics.setdefault(channel.topic, _topic_info(channel, summary.schemas.get(channel.schema_id)))
            info.message_count += stats.channel_message_counts.get(channel_id, 0)
        for topic, n in lost.items():
            self.topics[topic].message_count -= n
            self.topics[topic].lost_in_corrupt_chunks += n
        try:
            records = list(reader.iter_metadata())
        except Exception as exc:
            raise RecordingError(f"{path}: metadata records unreadable ({exc})") from exc
        metadata = _rosbag2_metadata(path, records)
        result = FileSummary(
            path=path, size=size, library=header.library, complete=True,
            start_time=stats.message_start_time if stats.message_count else None,
            end_time=stats.message_end_time if stats.message_count else None,
            chunk_count=stats.chunk_count,
            compressions={c.compression or "none" for c in summary.chunk_indexes},
            rosbag2_metadata=metadata, indexed=True, corrupt_chunks=corrupt)
        result.message_count = stats.message_count - result.messages_lost
        if corrupt:
            self._readable_summaries[path] = _without_chunks(summary, {c.offset for c in corrupt})
        else:
            self._readable_summaries[path] = summary
        return result

    def _from_scan(self, path, size, header) -> FileSummary:
        scan = TolerantScan(path)
        schemas, channels, metadata_records = {}, {}, []
        result = FileSummary(path=path, size=size, library=header.library, complete=False)
        for record in scan:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                self.topics.setdefault(record.topic, _topic_info(record, schemas.get(record.schema_id)))
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    continue
                self.topics[channel.topic].message_count += 1
                result.message_count += 1
                t = record.log_time
                result.start_time = t if result.start_time is None else min(result.start_time, t)
                result.end_time = t if result.end_time is None else max(result.end_time, t)
            elif isinstance(record, Metadata):
                metadata_records.append(record)
        result.complete = scan.complete
        result.truncation = scan.reason
        result.rosbag2_metadata = _rosbag2_metadata(path, metadata_records)
        result.corrupt_chunks = scan.corrupt_chunks
        result.chunk_count = scan.chunks
        for chunk in scan.corrupt_chunks:
            for topic, n in chunk.lost.items():
                if topic in self.topics:
                    self.topics[topic].lost_in_corrupt_chunks += n
        return result

    # -- summary ---------------------------------------------------------------------------------
    @property
    def complete(self) -> bool:
        return all(f.complete for f in self.files)

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def start_time(self) -> int | None:
        times = [f.start_time for f in self.files if f.start_time is not None]
        return min(times) if times else None

    @property
    def end_time(self) -> int | None:
        times = [f.end_time for f in self.files if f.end_time is not None]
        return max(times) if times else None

    @property
    def corrupt_chunks(self) -> list[CorruptChunk]:
        """Every chunk skipped as corrupt, file by file."""
        return [c for f in self.files for c in f.corrupt_chunks]

    @property
    def messages_lost(self) -> int:
        """Messages in corrupt chunks (as far as their message indexes tell)."""
        return sum(f.messages_lost for f in self.files)

    @property
    def ros_distro(self) -> str:
        for f in self.files:
            if f.rosbag2_metadata is not None:
                return f.rosbag2_metadata.ros_distro
        return ""

    # -- messages --------------------------------------------------------------------------------
    def messages(self, topics: Iterable[str] | None = None, start_time: int | None = None,
                 end_time: int | None = None) -> Iterator[RawMessage]:
        """Messages of ``topics`` (default all) with ``start_time <= log_time <= end_time`` (ns)."""
        wanted = None if topics is None else set(topics)
        for file in self.files:
            for topic, msg in self._file_messages(file, wanted, start_time, end_time):
                yield RawMessage(topic, self.topics[topic].type, msg.log_time, msg.publish_time, msg.data)

    def last_message(self, topic: str) -> RawMessage | None:
        """The newest readable message of ``topic`` (last in log time; of the last file holding
        one), None if it has none. A whole file is read from its end, its last chunks only; a
        cut one is read up to the cut."""
        for file in reversed(self.files):
            last = None
            for _, msg in self._file_messages(file, {topic}, None, None, reverse=True):
                last = msg
                if file.indexed:
                    break
            if last is not None:
                return RawMessage(topic, self.topics[topic].type, last.log_time, last.publish_time, last.data)
        return None

    def _file_messages(self, file: FileSummary, wanted, start_time, end_time, reverse: bool = False):
        """(topic, mcap Message) of one file; ``reverse``: newest first, for an indexed file only
        (a cut file is scanned in file order whatever it is)."""
        def accept(topic: str, log_time: int) -> bool:
            return ((wanted is None or topic in wanted)
                    and (start_time is None or log_time >= start_time)
                    and (end_time is None or log_time <= end_time))

        if file.indexed:
            with open(file.path, "rb") as f:
                reader = _CheckedReader(f, self._readable_summaries[file.path])
                try:
                    for _, channel, msg in reader.iter_messages(
                            topics=None if wanted is None else sorted(wanted), log_time_order=True,
                            reverse=reverse, starting_at=start_time, ending_at=end_time):
                        if accept(channel.topic, msg.log_time):
                            yield channel.topic, msg
                except (McapError, ValueError) as exc:   # the file changed since it was checked
                    raise RecordingError(f"{file.path}: unreadable chunk ({exc})") from exc
            return
        channels = {}
        for record in TolerantScan(file.path):
            if isinstance(record, Channel):
                channels[record.id] = record.topic
            elif isinstance(record, Message) and record.channel_id in channels:
                topic = channels[record.channel_id]
                if accept(topic, record.log_time):
                    yield topic, record

    def decoded(self, topics: Iterable[str] | None = None, start_time: int | None = None,
                end_time: int | None = None) -> Iterator[tuple[RawMessage, object]]:
        """(raw, message) pairs; see the module docstring for how messages are decoded."""
        decoders: dict[str, object] = {}
        for raw in self.messages(topics, start_time, end_time):
            decode = decoders.get(raw.topic)
            if decode is None:
                decode = decoders[raw.topic] = self.decoder(raw.topic)
            yield raw, decode(raw.data)

    def installed_matches(self, topic: str) -> bool:
        """Whether ``topic``'s installed type has the definition the file was written with (True
        when the file stores no ros2msg schema to compare): then its CDR bytes are the installed
        type's, else they must be decoded with the stored schema (:meth:`decoder` does)."""
        return self._installed_matches(self.topics[topic])

    @staticmethod
    def _installed_matches(info) -> bool:
        """Whether the installed definition of ``info.type`` is the one the file was written with
        (comments and spacing aside); True when the file stores no ros2msg schema to compare."""
        if info.schema_encoding != "ros2msg" or not info.schema_text:
            return True
        try:
            installed = DefinitionSource().definition(info.type)
        except (DefinitionNotFound, ValueError):
            return True
        return installed.encoding != "ros2msg" or _fields_only(installed.text) == _fields_only(info.schema_text)

    def decoder(self, topic: str):
        """A function CDR bytes -> message for ``topic``; RecordingError if it cannot decode."""
        info = self.topics[topic]
        if info.serialization_format != MESSAGE_ENCODING:
            raise RecordingError(f"{self.path}: topic {topic} is encoded '{info.serialization_format}', "
                                 f"only '{MESSAGE_ENCODING}' can be decoded")
        cls = message_class(info.type)
        if cls is not None and self._installed_matches(info):
            from rclpy.serialization import deserialize_message   # lazy: ROS, there only where it is installed
            return lambda data: deserialize_message(data, cls)
        if info.schema_encoding != "ros2msg" or not info.schema_text:
            raise RecordingError(f"{self.path}: type {info.type} of topic {topic} is not installed and the "
                                 f"file has no ros2msg schema for it (schema encoding "
                                 f"'{info.schema_encoding}')")
        # lazy: only for a type not installed, or recorded with another definition
        from mcap_ros2._dynamic import generate_dynamic
        try:
            return generate_dynamic(info.type, info.schema_text)[info.type]
        except Exception as exc:
            raise RecordingError(f"{self.path}: schema of {info.type} (topic {topic}) unparsable: {exc}") from exc
