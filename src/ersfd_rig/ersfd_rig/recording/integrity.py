"""Integrity checks of MCAP files: chunk CRCs and the summary CRC.

A Chunk record stores the CRC-32 of its uncompressed records (``uncompressed_crc``; 0 = not
computed) and the Footer the CRC-32 of the summary section (``summary_crc``; 0 = none). A chunk
whose content does not decompress, or whose CRC differs, is a :class:`CorruptChunk`: readers
skip it whole (no value of it reaches an analysis) and count its messages as lost, from the
message index records the writer puts after each chunk (outside the chunk, so they survive a
corrupt chunk). A summary whose CRC differs is not trusted: the file is then read record by
record (:mod:`.scan`), as if it had no summary.
"""
from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import MessageIndex

from .errors import RecordingError

RECORD_HEAD = struct.Struct("<BQ")          # opcode, content length (B)
CHUNK_FIXED = struct.Struct("<QQQI")        # start, end time, uncompressed size, uncompressed crc
FOOTER_SIZE = RECORD_HEAD.size + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, crc
MAGIC_SIZE = 8


class ChunkError(RecordingError):
    """A chunk's content cannot be trusted: it does not decompress or its CRC differs."""


def _decompress(compression: str, data: bytes, uncompressed_size: int, partial: bool) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard   # lazy: a codec only the files that use it need
        if not partial:
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=uncompressed_size)
        try:  # yields the content of every whole zstd block received
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
        except zstandard.ZstdError:
            return b""
    if compression == "lz4":
        import lz4.frame   # lazy: a codec only the files that use it need
        if not partial:
            return lz4.frame.decompress(data)
        decompressor = lz4.frame.LZ4FrameDecompressor()
        try:
            return decompressor.decompress(data)
        except RuntimeError:
            return b""
    raise ChunkError(f"chunk compression '{compression}' not supported (zstd, lz4 or none)")


def chunk_records(content: bytes, partial: bool = False) -> bytes:
    """The uncompressed records of a chunk record's ``content`` (after opcode and length).

    Whole chunks (``partial`` False) are checked: :class:`ChunkError` if the content is short,
    does not decompress to its stated size or its CRC-32 differs. A chunk cut short by a crash
    (``partial``) yields what decompresses, unchecked (its CRC covers bytes that never arrived).
    """
    if len(content) < CHUNK_FIXED.size + 4:
        if partial:
            return b""
        raise ChunkError(f"chunk record of {len(content)} B, shorter than a chunk header")
    _, _, uncompressed_size, crc = CHUNK_FIXED.unpack_from(content, 0)
    pos = CHUNK_FIXED.size
    (name_len,) = struct.unpack_from("<I", content, pos)
    pos += 4
    compression = content[pos:pos + name_len].decode(errors="replace")
    pos += name_len
    if len(content) < pos + 8:
        if partial:
            return b""
        raise ChunkError("chunk header unreadable (compression name runs past the record)")
    (records_len,) = struct.unpack_from("<Q", content, pos)
    pos += 8
    if not partial and pos + records_len != len(content):
        raise ChunkError(f"chunk records length {records_len} B does not fit the record "
                         f"({len(content) - pos} B)")
    data = content[pos:pos + records_len]
    if partial:
        return _decompress(compression, data, uncompressed_size, partial=True)
    try:
        records = _decompress(compression, data, uncompressed_size, partial=False)
    except ChunkError:
        raise
    except Exception as exc:
        raise ChunkError(f"{compression or 'uncompressed'} content does not decompress ({exc})") from exc
    if len(records) != uncompressed_size:
        raise ChunkError(f"content decompresses to {len(records)} B, the chunk says {uncompressed_size} B")
    if crc and zlib.crc32(records) != crc:
        raise ChunkError(f"CRC mismatch (stored {crc:#010x}, computed {zlib.crc32(records):#010x})")
    return records


@dataclass(frozen=True)
class CorruptChunk:
    """A chunk skipped as corrupt: ``index`` its place among the file's chunks (0 = first),
    ``offset`` (B) where its record starts, ``length`` (B) of the record, ``lost`` the messages
    per topic its message indexes list (empty when the file has no index for it)."""

    file: str
    index: int
    offset: int
    length: int
    reason: str
    lost: dict[str, int] = field(default_factory=dict)

    @property
    def messages_lost(self) -> int | None:
        """Messages in the chunk (None: unknown, the file has no message index for it)."""
        return sum(self.lost.values()) if self.lost else None

    def describe(self) -> str:
        """One line naming the chunk, why it is corrupt and what it held."""
        held = ("messages unknown (no message index)" if not self.lost else
                f"{self.messages_lost} messages lost: "
                + ", ".join(f"{topic} {n}" for topic, n in sorted(self.lost.items())))
        return (f"chunk {self.index} at byte {self.offset} ({self.length} B) of {self.file}: "
                f"{self.reason}; {held}")

    def to_dict(self) -> dict:
        return dict(file=self.file, index=self.index, offset=self.offset, length=self.length,
                    reason=self.reason, lost=dict(self.lost), messages_lost=self.messages_lost,
                    description=self.describe())


def message_index_counts(data, offsets: dict[int, int]) -> dict[int, int]:
    """channel id -> entries of the MessageIndex records at ``offsets`` (channel id -> byte offset);
    an index that is itself unreadable is left out."""
    counts = {}
    for channel_id, offset in offsets.items():
        if offset + RECORD_HEAD.size > len(data):
            continue
        opcode, length = RECORD_HEAD.unpack_from(data, offset)
        start = offset + RECORD_HEAD.size
        if opcode != Opcode.MESSAGE_INDEX or start + length > len(data):
            continue
        try:
            record = MessageIndex.read(ReadDataStream(BytesIO(bytes(data[start:start + length]))))
        except Exception:
            continue
        if record.channel_id == channel_id:
            counts[channel_id] = len(record.records)
    return counts


def summary_crc_mismatch(data) -> str:
    """Why the summary of the whole file ``data`` (bytes or mmap) cannot be trusted, '' if it can
    (CRC equal, or none stored)."""
    footer = len(data) - MAGIC_SIZE - FOOTER_SIZE
    if footer < MAGIC_SIZE:
        return "file too short for a footer"
    opcode, _ = RECORD_HEAD.unpack_from(data, footer)
    if opcode != Opcode.FOOTER:
        return "no footer record before the closing magic"
    summary_start, _, crc = struct.unpack_from("<QQI", data, footer + RECORD_HEAD.size)
    if crc == 0 or summary_start == 0:
        return ""
    if not MAGIC_SIZE <= summary_start <= footer:
        return f"footer points to a summary at byte {summary_start}, outside the file"
    computed = zlib.crc32(data[summary_start:len(data) - MAGIC_SIZE - 4])
    if computed != crc:
        return f"summary CRC mismatch (stored {crc:#010x}, computed {computed:#010x})"
    return ""


def _release(data, offset: int, length: int) -> None:
    """Drop the pages of ``data[offset:offset + length]`` from the process when ``data`` is an
    mmap: a checked chunk is not read through the map again, and a file of gigabytes would
    otherwise stay resident (as file pages counted in the RSS) until the map closes."""
    if isinstance(data, mmap.mmap) and hasattr(mmap, "MADV_DONTNEED"):
        start = offset - offset % mmap.PAGESIZE
        data.madvise(mmap.MADV_DONTNEED, start, min(offset + length, len(data)) - start)


def verify_chunks(path, data, summary) -> list[CorruptChunk]:
    """Check every chunk the ``summary`` (mcap Summary) indexes in the file ``data`` (bytes or
    mmap): the corrupt ones, with their lost messages per topic from the message indexes."""
    corrupt = []
    indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    for number, index in enumerate(indexes):
        offset, length = index.chunk_start_offset, index.chunk_length
        try:
            if offset + RECORD_HEAD.size > len(data) or offset + length > len(data):
                raise ChunkError("the chunk index points past the end of the file")
            opcode, content_length = RECORD_HEAD.unpack_from(data, offset)
            if opcode != Opcode.CHUNK or RECORD_HEAD.size + content_length != length:
                raise ChunkError(f"no chunk record of {length} B at the indexed offset "
                                 f"(opcode {opcode:#04x}, {RECORD_HEAD.size + content_length} B)")
            chunk_records(data[offset + RECORD_HEAD.size:offset + length])
            _release(data, offset, length)
        except ChunkError as exc:
            counts = message_index_counts(data, index.message_index_offsets)
            lost = {}
            for channel_id, n in counts.items():
                channel = summary.channels.get(channel_id)
                if channel is not None and n:
                    lost[channel.topic] = lost.get(channel.topic, 0) + n
            corrupt.append(CorruptChunk(str(path), number, offset, length, str(exc), lost))
    return corrupt
