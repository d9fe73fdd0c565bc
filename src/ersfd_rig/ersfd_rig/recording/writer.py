"""Writing MCAP files and bags laid out as rosbag2 (Jazzy, ``rosbag2_storage_mcap``) writes them.

Each file: header profile ``ros2``; one schema per type (``ros2msg`` full definition); one
channel per topic with message encoding ``cdr`` and metadata ``offered_qos_profiles`` (YAML
text) and ``topic_type_hash``; messages with ``sequence`` 0, ``log_time`` = receive time and
``publish_time`` = the publisher's source timestamp (ns since the epoch); a ``rosbag2``
metadata record when the file opens and another with the final counts when it closes; chunked,
zstd by default; a summary with schemas, channels, statistics, chunk and metadata indexes.

Durability: a chunk is closed when its uncompressed content reaches ``chunk_size`` bytes or
when it has been open for ``chunk_interval`` s, and every closed chunk is flushed to the OS at
once and (``fsync=True``) to the disk by a thread of its own right after
(:mod:`.file_sync`: the writer does not wait for the disk). After SIGKILL the file therefore
holds every message up to the last closed chunk, after a power loss up to the last chunk a
finished ``fsync`` covered; :mod:`ersfd_rig.recording.recover` rebuilds the summary. Closing
the file syncs it on the caller's thread.

Differences from rosbag2, all within the MCAP/rosbag2 contract: the library string names this
writer, chunks carry CRCs (rosbag2 sets ``noChunkCRC``), zstd is on by default (rosbag2's
default is uncompressed; ``--storage-preset-profile zstd_fast`` gives zstd).

zstd runs at a fast level (:data:`ZSTD_LEVEL`), not the library's default 3: the probes' float64
samples carry noise in their low bits and compress little at any level, while level 3 was the
largest part of the recorder's CPU at max pace (bench/bench_nodes.py prints each node's CPU).
Any zstd reader decodes every level; the chunks' ``compression`` stays ``zstd``.
"""
from __future__ import annotations

import time
from pathlib import Path

import zstandard
from mcap import writer as mcap_writer
from mcap.writer import CompressionType, Writer
from mcap.writer import __version__ as MCAP_VERSION

from .. import __version__
from .definitions import MessageDefinition
from .errors import RecordingError
from .file_sync import BackgroundFsync
from .metadata import (METADATA_RECORD_KEY, METADATA_RECORD_NAME, BagMetadata, MetadataTracker,
                       TopicMetadata, write_metadata_file)
from .qos import serialize_profiles

PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
LIBRARY = f"ersfd-rig {__version__} (mcap-python {MCAP_VERSION})"
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
DEFAULT_CHUNK_SIZE = 1024 * 1024
DEFAULT_CHUNK_INTERVAL = 1.0
_NEVER = 2**62  # hand chunking to McapFileWriter's own size/age policy
ZSTD_LEVEL = -1
"""zstd level of the chunks (negative: zstd's fast levels; module docstring)."""


class _LeveledZstd:
    """What mcap's Writer calls to compress a zstd chunk (``zstandard.compress(data)``), at
    :data:`ZSTD_LEVEL`: the Writer has no level option, so this takes the module's place there.
    A compressor per call: writers in several threads never share one."""

    @staticmethod
    def compress(data) -> bytes:
        return zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress(data)


mcap_writer.zstandard = _LeveledZstd

# Per-message overhead in a chunk: record opcode+length, channel id, sequence, two times.
_MESSAGE_RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8


class McapFileWriter:
    """One ``.mcap`` file in rosbag2's layout. Not thread-safe: one writer thread owns it.

    :param path: output file (overwritten).
    :param compression: ``zstd``, ``lz4`` or ``none`` (chunk compression).
    :param chunk_size: uncompressed bytes per chunk before it is closed and flushed (B).
    :param chunk_interval: longest time a chunk stays open before it is flushed (s).
    :param fsync: also ``fsync`` after every chunk, on a thread of its own (survives power
        loss, not only SIGKILL; module docstring).
    """

    def __init__(self, path, *, compression: str = "zstd", chunk_size: int = DEFAULT_CHUNK_SIZE,
                 chunk_interval: float = DEFAULT_CHUNK_INTERVAL, fsync: bool = True,
                 clock=time.monotonic):
        if compression not in COMPRESSIONS:
            raise RecordingError(f"compression '{compression}' not supported; allowed: {', '.join(COMPRESSIONS)}")
        if not chunk_size > 0:
            raise RecordingError(f"chunk_size = {chunk_size} B; must be > 0")
        if not chunk_interval > 0:
            raise RecordingError(f"chunk_interval = {chunk_interval} s; must be > 0")
        self.path = Path(path)
        self.compression = compression
        self._chunk_size = int(chunk_size)
        self._chunk_interval = float(chunk_interval)
        self._clock = clock
        try:
            self._stream = open(self.path, "wb")
        except OSError as exc:
            raise RecordingError(f"{self.path}: cannot create ({exc.strerror})") from exc
        self._sync = BackgroundFsync(self._stream.fileno(), self.path) if fsync else None
        self._writer = Writer(self._stream, chunk_size=_NEVER, compression=COMPRESSIONS[compression])
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schema_ids: dict[str, int] = {}
        self._channel_ids: dict[str, int] = {}
        self._pending_bytes = 0
        self._chunk_opened_at: float | None = None
        self._closed = False

    @property
    def size(self) -> int:
        """Bytes written to the file so far (closed chunks and records outside chunks)."""
        return self._stream.tell()

    def write_metadata(self, metadata: BagMetadata) -> None:
        """Add a ``rosbag2`` metadata record (rosbag2 writes one at open and one at close)."""
        self._writer.add_metadata(METADATA_RECORD_NAME, {METADATA_RECORD_KEY: metadata.serialize()})

    def add_topic(self, topic: TopicMetadata, definition: MessageDefinition) -> None:
        """Register the schema (once per type) and the channel of ``topic``."""
        if topic.name in self._channel_ids:
            return
        schema_id = self._schema_ids.get(topic.type)
        if schema_id is None:
            schema_id = self._writer.register_schema(topic.type, definition.encoding,
                                                     definition.text.encode())
            self._schema_ids[topic.type] = schema_id
        self._channel_ids[topic.name] = self._writer.register_channel(
            topic.name, topic.serialization_format, schema_id,
            {"offered_qos_profiles": serialize_profiles(topic.offered_qos_profiles),
             "topic_type_hash": topic.type_description_hash})

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Add one serialized message (times in ns since the epoch)."""
        try:
            channel_id = self._channel_ids[topic]
        except KeyError:
            raise RecordingError(f"{self.path}: topic '{topic}' written before add_topic()") from None
        if self._chunk_opened_at is None:
            self._chunk_opened_at = self._clock()
        self._writer.add_message(channel_id, log_time=log_time, data=data,
                                 publish_time=publish_time, sequence=0)
        self._pending_bytes += len(data) + _MESSAGE_RECORD_OVERHEAD
        if self._pending_bytes >= self._chunk_size:
            self.flush()

    def flush_if_stale(self) -> None:
        """Close the open chunk if it has been open for ``chunk_interval`` or longer."""
        if self._chunk_opened_at is not None and self._clock() - self._chunk_opened_at >= self._chunk_interval:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk (if any) and push it to the OS (and disk with ``fsync``)."""
        self._writer.flush()
        if self._sync is not None:
            self._sync.request()
        self._pending_bytes = 0
        self._chunk_opened_at = None

    def close(self, metadata: BagMetadata) -> None:
        """Write the final ``rosbag2`` metadata record and the summary, then close the file."""
        if self._closed:
            return
        self._closed = True
        self._writer.flush()
        self.write_metadata(metadata)
        self._writer.finish()
        self._stream.flush()
        try:
            if self._sync is not None:
                self._sync.close()
        finally:
            self._stream.close()


class BagWriter:
    """A recording: one ``.mcap`` file, or a rosbag2 bag directory split into several.

    ``uri`` ending in ``.mcap`` is a single file (no splitting, no ``metadata.yaml``). Any
    other ``uri`` is a bag directory as ``ros2 bag record -o uri -s mcap`` makes it: it must not
    exist; files ``<name>_0.mcap``, ``<name>_1.mcap``... and ``metadata.yaml`` at close.

    :param max_bagfile_size: split when the current file reaches this size (B); 0 = never.
    :param max_bagfile_duration: split when a message is this much later than the first
        message of the current file (s); 0 = never. As rosbag2, checked before each message.
    :param custom_data: string pairs stored in the bag metadata (``custom_data``).
    Other keyword arguments go to :class:`McapFileWriter`.
    """

    def __init__(self, uri, *, max_bagfile_size: int = 0, max_bagfile_duration: float = 0.0,
                 custom_data=None, ros_distro: str | None = None, **file_options):
        self.uri = Path(uri)
        if max_bagfile_size < 0:
            raise RecordingError(f"max_bagfile_size = {max_bagfile_size} B; must be >= 0 (0 = no split)")
        if max_bagfile_duration < 0:
            raise RecordingError(f"max_bagfile_duration = {max_bagfile_duration} s; must be >= 0 (0 = no split)")
        self.single_file = self.uri.suffix == ".mcap"
        if self.single_file and (max_bagfile_size or max_bagfile_duration):
            raise RecordingError(f"{self.uri}: splitting needs a bag directory (an output path without "
                                 f".mcap); got max_bagfile_size={max_bagfile_size} B, "
                                 f"max_bagfile_duration={max_bagfile_duration} s")
        if self.single_file:
            self.uri.parent.mkdir(parents=True, exist_ok=True)
        else:
            if self.uri.exists():
                raise RecordingError(f"{self.uri}: bag directory already exists, can't overwrite existing bag")
            self.uri.mkdir(parents=True)
        self._max_size = int(max_bagfile_size)
        self._max_duration_ns = int(round(max_bagfile_duration * 1e9))
        self._file_options = file_options
        self._definitions: dict[str, tuple[TopicMetadata, MessageDefinition]] = {}
        first = self._file_path(0)
        self._tracker = MetadataTracker(first.name, custom_data=custom_data, ros_distro=ros_distro)
        self._file = self._open(first)
        self._closed = False

    @property
    def files(self) -> list[Path]:
        """Paths of the files written so far, in order."""
        base = self.uri.parent if self.single_file else self.uri
        return [base / name for name in self._tracker.metadata.relative_file_paths]

    @property
    def metadata(self) -> BagMetadata:
        return self._tracker.snapshot()

    def _file_path(self, index: int) -> Path:
        return self.uri if self.single_file else self.uri / f"{self.uri.name}_{index}.mcap"

    def _open(self, path: Path) -> McapFileWriter:
        file = McapFileWriter(path, **self._file_options)
        file.write_metadata(self._tracker.snapshot())
        for topic, definition in self._definitions.values():
            file.add_topic(topic, definition)
        return file

    def create_topic(self, topic: TopicMetadata, definition: MessageDefinition) -> None:
        if topic.name in self._definitions:
            return
        self._definitions[topic.name] = (topic, definition)
        self._tracker.add_topic(topic)
        self._file.add_topic(topic, definition)

    def _should_split(self, log_time: int) -> bool:
        current = self._tracker.metadata.files[-1]
        by_size = self._max_size and self._file.size >= self._max_size
        by_time = (self._max_duration_ns and current.message_count
                   and log_time - current.starting_time > self._max_duration_ns)
        return bool(by_size or by_time)

    def _split(self) -> None:
        self._file.close(self._tracker.snapshot())
        path = self._file_path(len(self._tracker.metadata.files))
        self._tracker.add_file(path.name)
        self._file = self._open(path)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Record one serialized message of a created topic (times in ns since the epoch)."""
        if topic not in self._definitions:
            raise RecordingError(f"{self.uri}: topic '{topic}' written before create_topic()")
        if self._should_split(log_time):
            self._split()
        self._file.write(topic, data, log_time, publish_time)
        self._tracker.add_message(topic, log_time)

    def flush_if_stale(self) -> None:
        self._file.flush_if_stale()

    def close(self) -> BagMetadata:
        """Finalize the current file and, for a bag directory, write ``metadata.yaml``."""
        metadata = self._tracker.snapshot()
        if self._closed:
            return metadata
        self._closed = True
        self._file.close(metadata)
        if not self.single_file:
            write_metadata_file(self.uri, metadata)
        return metadata
