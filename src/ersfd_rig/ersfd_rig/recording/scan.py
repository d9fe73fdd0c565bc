"""Reading an MCAP file record by record, tolerating a cut anywhere (crash, power loss, copy).

:class:`TolerantScan` walks the data section from the start and yields the header, schemas,
channels, messages and metadata records in file order, expanding chunks. At the first record
that is not whole it stops; if that record is a chunk, it also salvages every complete message
at the start of the chunk's (partially) decompressed content (zstd and uncompressed chunks are
decoded up to their last whole compression block, zstd blocks being at most 128 KiB). Afterwards
``truncated``, ``truncated_at`` (byte offset) and ``salvaged_from_partial_chunk`` tell what
happened. A whole file ends in a footer and magic; ``complete`` says it was read to there.
A whole chunk whose content does not decompress or fails its CRC is skipped and listed in
``corrupt_chunks`` (:class:`~.integrity.CorruptChunk`, its losses counted from the message
index records after it); the scan reads on after it.
"""
from __future__ import annotations

import mmap
from io import BytesIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Header, Message, MessageIndex, Metadata, Schema

from .errors import RecordingError
from .integrity import RECORD_HEAD as _RECORD_HEAD
from .integrity import FOOTER_SIZE, ChunkError, CorruptChunk, chunk_records

MAGIC = b"\x89MCAP0\r\n"


def _parse(opcode: int, content: bytes):
    stream = ReadDataStream(BytesIO(content))
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(content))
    if opcode == Opcode.METADATA:
        return Metadata.read(stream)
    if opcode == Opcode.HEADER:
        return Header.read(stream)
    return None


def _chunk_records(buffer: bytes):
    """(opcode, content) of each whole schema, channel and message record at the start of
    ``buffer`` (a chunk's uncompressed records, maybe cut short)."""
    pos = 0
    while pos + _RECORD_HEAD.size <= len(buffer):
        opcode, length = _RECORD_HEAD.unpack_from(buffer, pos)
        end = pos + _RECORD_HEAD.size + length
        if end > len(buffer):
            return
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
            yield opcode, buffer[pos + _RECORD_HEAD.size:end]
        pos = end


class TolerantScan:
    """Iterate the records of ``path`` in file order; see the module docstring."""

    def __init__(self, path):
        self.path = path
        self.truncated = False
        self.truncated_at: int | None = None
        self.complete = False
        self.salvaged_from_partial_chunk = 0
        self.reason = ""
        self.corrupt_chunks: list[CorruptChunk] = []
        self.chunks = 0                     # chunk records met (whole or corrupt)

    def __iter__(self):
        with open(self.path, "rb") as f:
            if f.seek(0, 2) < len(MAGIC):
                raise RecordingError(f"{self.path}: not an MCAP file (shorter than the MCAP magic)")
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
                yield from self._scan(data)

    def _scan(self, data):
        if data[:len(MAGIC)] != MAGIC:
            raise RecordingError(f"{self.path}: not an MCAP file (no MCAP magic at the start)")
        pos = len(MAGIC)
        topics: dict[int, str] = {}        # channel id -> topic, to name a corrupt chunk's losses
        self.chunks = 0
        lost: dict[str, int] | None = None  # the losses of the chunk just skipped, from its indexes
        while True:
            if pos + _RECORD_HEAD.size > len(data):
                self._cut(pos, "file ends inside a record header")
                return
            opcode, length = _RECORD_HEAD.unpack_from(data, pos)
            start, end = pos + _RECORD_HEAD.size, pos + _RECORD_HEAD.size + length
            if end > len(data):
                self._cut(pos, f"file ends inside a record (opcode {opcode:#04x}, {length} B)")
                if opcode == Opcode.CHUNK:
                    yield from self._inner(chunk_records(data[start:], partial=True), partial=True)
                return
            content = data[start:end]
            if opcode != Opcode.MESSAGE_INDEX:
                lost = None
            if opcode == Opcode.CHUNK:
                try:
                    records = chunk_records(content)
                except ChunkError as exc:  # skip it whole, read on after it
                    lost = {}
                    self.corrupt_chunks.append(CorruptChunk(str(self.path), self.chunks, pos, end - pos,
                                                            str(exc), lost))
                else:
                    for record in self._inner(records, partial=False):
                        if isinstance(record, Channel):
                            topics[record.id] = record.topic
                        yield record
                self.chunks += 1
            elif opcode == Opcode.MESSAGE_INDEX:
                if lost is not None:
                    self._count_lost(content, topics, lost)
            elif opcode == Opcode.DATA_END:   # the summary repeats the data section's schemas, channels
                self._check_footer(data)
                return
            elif opcode == Opcode.FOOTER:
                self.complete = data[end:end + len(MAGIC)] == MAGIC
                if not self.complete:
                    self._cut(end, "no closing magic after the footer")
                return
            else:
                try:
                    record = _parse(opcode, content)
                except Exception as exc:   # a record outside the chunks (no CRC) is garbled
                    self._cut(pos, f"unreadable record (opcode {opcode:#04x}, {length} B): {exc}")
                    return
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                if record is not None:
                    yield record
            pos = end

    def _check_footer(self, data) -> None:
        footer = len(data) - len(MAGIC) - FOOTER_SIZE
        self.complete = (data[-len(MAGIC):] == MAGIC and footer > 0
                         and _RECORD_HEAD.unpack_from(data, footer)[0] == Opcode.FOOTER)
        if not self.complete:
            self._cut(len(data), "no footer and closing magic at the end of the file")

    @staticmethod
    def _count_lost(content, topics: dict[int, str], lost: dict[str, int]) -> None:
        try:
            index = MessageIndex.read(ReadDataStream(BytesIO(bytes(content))))
        except Exception:
            return
        if index.records:
            topic = topics.get(index.channel_id, f"channel {index.channel_id}")
            lost[topic] = lost.get(topic, 0) + len(index.records)

    def _inner(self, records: bytes, partial: bool):
        for opcode, content in _chunk_records(records):
            record = _parse(opcode, content)
            if partial and isinstance(record, Message):
                self.salvaged_from_partial_chunk += 1
            yield record

    def _cut(self, offset: int, reason: str) -> None:
        self.truncated = True
        self.truncated_at = offset
        self.reason = reason
