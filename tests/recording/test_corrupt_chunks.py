"""A recording with bytes flipped inside a chunk: the chunk is named and its messages counted lost,
the rest is read, no value of it reaches a curve, and ``recover`` writes a file without it.

The independent side is the mcap library's own reader: it splits the untouched chunk into its
messages (the truth of what was lost) and, with CRC validation on, refuses the corrupt chunk and
accepts the recovered file.
"""
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import CRCValidationError, breakup_chunk
from mcap.data_stream import ReadDataStream

from ersfd_rig.recording import BagReader
from ersfd_rig.recording.recover import recover_file
from ersfd_rig.recording.scan import TolerantScan

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"
FLIPPED = 64          # bytes flipped inside one chunk: damage smaller than a chunk, as a bad write leaves
CHUNK = 2             # a chunk in the middle of the ramp, holding probe blocks


def _chunk_indexes(path):
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset), summary.channels


def _messages_of_chunk(path, index):
    """(topic, log_time, data) of every message in the chunk, split by the mcap library."""
    chunks, channels = _chunk_indexes(path)
    with open(path, "rb") as f:
        f.seek(chunks[index].chunk_start_offset + 1 + 8)
        chunk = Chunk.read(ReadDataStream(f))
    return [(channels[r.channel_id].topic, r.log_time, r.data)
            for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]


def _all_messages(path):
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f, validate_crcs=True).iter_messages()]


def _flip(source: Path, target: Path, offset: int, count: int = FLIPPED) -> None:
    data = bytearray(source.read_bytes())
    data[offset:offset + count] = bytes(b ^ 0xFF for b in data[offset:offset + count])
    target.write_bytes(bytes(data))


@pytest.fixture(scope="module")
def corrupt(tmp_path_factory):
    chunks, _ = _chunk_indexes(SAMPLE)
    chunk = chunks[CHUNK]
    path = tmp_path_factory.mktemp("corrupt") / "flipped.mcap"
    _flip(SAMPLE, path, chunk.chunk_start_offset + chunk.chunk_length // 2)
    return path, chunk


def _lost_by_topic(messages):
    lost = {}
    for topic, _, _ in messages:
        lost[topic] = lost.get(topic, 0) + 1
    return lost


def test_the_mcap_library_confirms_the_chunk_is_corrupt(corrupt):
    path, _ = corrupt
    with pytest.raises(CRCValidationError):
        _messages_of_chunk(path, CHUNK)


def test_reader_names_the_chunk_counts_its_messages_and_reads_the_rest(corrupt):
    path, chunk = corrupt
    lost = _messages_of_chunk(SAMPLE, CHUNK)
    reader = BagReader(path)
    assert reader.complete
    [found] = reader.corrupt_chunks
    assert (found.index, found.offset, found.length) == (CHUNK, chunk.chunk_start_offset, chunk.chunk_length)
    assert "CRC" in found.reason or "decompress" in found.reason
    assert found.lost == _lost_by_topic(lost)
    assert reader.messages_lost == len(lost)

    expected = [m for m in _all_messages(SAMPLE) if m not in set(lost)]
    got = [(m.topic, m.log_time, m.data) for m in reader.messages()]
    assert got == expected
    assert reader.message_count == len(expected)
    original = BagReader(SAMPLE)
    for topic, n in _lost_by_topic(lost).items():
        assert reader.topics[topic].message_count == original.topics[topic].message_count - n
        assert reader.topics[topic].lost_in_corrupt_chunks == n


def test_info_and_analyze_name_the_chunk_and_no_value_of_it_reaches_the_curve(corrupt, cli_here):
    path, chunk = corrupt
    probes_lost = _lost_by_topic(_messages_of_chunk(SAMPLE, CHUNK))["/probes"]
    assert probes_lost > 0

    info = cli_here("info", path, "--json")
    assert info.returncode == 0, info.stderr
    data = json.loads(info.stdout)
    [named] = data["corrupt_chunks"]
    assert (named["index"], named["offset"], named["lost"]["/probes"]) == (CHUNK, chunk.chunk_start_offset,
                                                                          probes_lost)
    text = cli_here("info", path).stdout
    assert f"chunk {CHUNK} at byte {chunk.chunk_start_offset}" in text

    analyzed = cli_here("analyze", path, "--json", "--no-rrd", "--no-theory")
    assert analyzed.returncode == 0, analyzed.stderr
    out = json.loads(analyzed.stdout)
    summary = out["summary"]
    assert [c["index"] for c in summary["corrupt_chunks"]] == [CHUNK]
    # the probe blocks of the chunk are the gap in the block sequence, nothing else is lost
    assert summary["blocks_lost"] == probes_lost
    # every amplitude a finite, physical value: at most the largest of the untouched recording's curve
    reference = json.loads(cli_here("analyze", SAMPLE, "--json", "--no-rrd", "--no-theory").stdout)
    top = max(max(c["amplitude_1x_m"]) for c in reference["curve"]["channels"])
    amplitudes = np.concatenate([c["amplitude_1x_m"] for c in out["curve"]["channels"]])
    assert np.all(np.isfinite(amplitudes)) and amplitudes.max() <= top * (1 + 1e-9)


def test_recover_writes_a_file_without_the_chunk(corrupt, tmp_path):
    path, chunk = corrupt
    lost = _messages_of_chunk(SAMPLE, CHUNK)
    out = tmp_path / "fixed.mcap"
    report = recover_file(path, out)
    assert [c["index"] for c in report.dropped_chunks] == [CHUNK]
    assert report.dropped_chunks[0]["offset"] == chunk.chunk_start_offset
    expected = sorted(m for m in _all_messages(SAMPLE) if m not in set(lost))
    assert sorted(_all_messages(out)) == expected     # the mcap library's reader, CRCs checked
    assert BagReader(out).corrupt_chunks == []


def test_a_cut_file_reads_on_after_a_corrupt_chunk(corrupt, tmp_path):
    """Without a summary (a crash), the scan skips the corrupt chunk and reads the chunks after it."""
    path, _ = corrupt
    chunks, _ = _chunk_indexes(SAMPLE)
    last = chunks[-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:last.chunk_start_offset])   # ends before the last chunk
    lost = _messages_of_chunk(SAMPLE, CHUNK)
    kept = set(lost) | set(_messages_of_chunk(SAMPLE, len(chunks) - 1))
    reader = BagReader(cut)
    assert not reader.complete
    [found] = reader.corrupt_chunks
    assert found.index == CHUNK and found.lost == _lost_by_topic(lost)
    got = sorted((m.topic, m.log_time, m.data) for m in reader.messages())
    assert got == sorted(m for m in _all_messages(SAMPLE) if m not in kept)


def test_a_summary_failing_its_crc_is_not_used(tmp_path):
    chunks, _ = _chunk_indexes(SAMPLE)
    with open(SAMPLE, "rb") as f:
        f.seek(-8 - 29 + 9, 2)
        summary_start = int.from_bytes(f.read(8), "little")
    path = tmp_path / "bad_summary.mcap"
    _flip(SAMPLE, path, summary_start + 40, count=1)    # inside the first summary record
    reader = BagReader(path)
    assert reader.files[0].summary_problem.startswith("summary CRC mismatch")
    assert reader.corrupt_chunks == []
    assert sorted((m.topic, m.log_time, m.data) for m in reader.messages()) == sorted(_all_messages(SAMPLE))
    scan = TolerantScan(path)
    assert sum(1 for _ in scan) > 0 and scan.complete


def test_play_skips_the_chunk_and_names_it(corrupt, cli):
    path, chunk = corrupt
    probes_kept = sum(1 for topic, _, _ in _all_messages(SAMPLE) if topic == "/probes") \
        - _lost_by_topic(_messages_of_chunk(SAMPLE, CHUNK))["/probes"]
    played = cli("play", path, "--topics", "/probes", "--rate", 100, "--json", timeout=60)
    assert played.returncode == 0, played.stderr
    result = json.loads(played.stdout)
    assert result["published"] == probes_kept
    assert [(c["index"], c["offset"]) for c in result["corrupt_chunks"]] == [(CHUNK, chunk.chunk_start_offset)]
