"""A recording cut mid-chunk reads up to the cut, and ``recover`` makes it whole."""
import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray

from ersfd_rig.recording import BagReader, BagWriter, DefinitionSource, TopicMetadata
from ersfd_rig.recording.recover import recover_file

COUNT = 6000


@pytest.fixture
def whole(tmp_path):
    """A zstd recording of COUNT probe blocks in several 1 MiB chunks (random, so barely compressible)."""
    path = tmp_path / "run.mcap"
    bag = BagWriter(path, fsync=False, custom_data={"rig": "paper_table1"})
    topic = TopicMetadata("/rig/probes", "std_msgs/msg/Float64MultiArray")
    bag.create_topic(topic, DefinitionSource().definition(topic.type))
    rng = np.random.default_rng(7)
    for i in range(COUNT):
        msg = Float64MultiArray(data=[float(i)] + rng.random(40).tolist())
        bag.write(topic.name, serialize_message(msg), 10**18 + i * 10**5, 10**18 + i * 10**5 - 7)
    bag.close()
    return path


def _chunks(path):
    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def _indices(reader):
    return [int(m.data[0]) for _, m in reader.decoded()]


def test_cut_mid_chunk_is_readable_up_to_the_cut_and_recovers(whole, tmp_path):
    chunks = _chunks(whole)
    assert len(chunks) >= 3
    cut_chunk = chunks[1]
    cut = cut_chunk.chunk_start_offset + cut_chunk.chunk_length // 2
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(whole.read_bytes()[:cut])
    first_chunk_messages = sum(1 for _ in BagReader(whole).messages(end_time=chunks[0].message_end_time))

    reader = BagReader(cut_path)
    assert not reader.complete
    indices = _indices(reader)
    # A contiguous prefix: the whole first chunk plus the complete messages at the start of the
    # cut chunk (its zstd blocks that arrived whole), never a gap and never a corrupt message.
    assert indices == list(range(len(indices)))
    assert first_chunk_messages < len(indices) < COUNT

    out = tmp_path / "fixed.mcap"
    report = recover_file(cut_path, out)
    assert report.messages_kept == len(indices) and not report.source_was_complete
    assert report.salvaged_from_partial_chunk == len(indices) - first_chunk_messages > 0
    with open(out, "rb") as f:
        independent = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = independent.get_summary()
        values = [int(m.data[0]) for *_, m in independent.iter_decoded_messages()]
        final = list(independent.iter_metadata())[-1]
    assert values == indices
    assert summary.statistics.message_count == len(indices)
    assert summary.statistics.message_end_time == 10**18 + (len(indices) - 1) * 10**5
    assert "custom_data:\n  rig: paper_table1" in final.metadata["serialized_metadata"]
    fixed = BagReader(out)
    assert fixed.complete and fixed.message_count == len(indices)
    originals = list(BagReader(whole).messages())[:len(indices)]
    assert [(m.log_time, m.publish_time, m.data) for m in fixed.messages()] == [
        (m.log_time, m.publish_time, m.data) for m in originals]


def test_cut_between_chunks_keeps_exactly_the_whole_chunks(whole, tmp_path):
    chunks = _chunks(whole)
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(whole.read_bytes()[:chunks[2].chunk_start_offset])
    expected = sum(1 for _ in BagReader(whole).messages(end_time=chunks[1].message_end_time))
    assert _indices(BagReader(cut_path)) == list(range(expected))


def test_recover_cli_reports_kept_messages(whole, tmp_path, cli_here):
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(whole.read_bytes()[: whole.stat().st_size * 2 // 3])
    result = cli_here("recover", cut_path, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    out = tmp_path / "cut.recovered.mcap"
    assert report["output"] == str(out) and report["messages_kept"] == BagReader(out).message_count > 0
    assert BagReader(out).complete
    info = json.loads(cli_here("info", cut_path, "--json").stdout)
    assert info["complete"] is False and info["message_count"] == report["messages_kept"]
    text = cli_here("recover", cut_path, "-o", tmp_path / "again.mcap")
    assert f"kept {report['messages_kept']} messages" in text.stdout


def test_a_whole_file_recovers_to_the_same_messages(whole, tmp_path):
    report = recover_file(whole, tmp_path / "same.mcap")
    assert report.source_was_complete and report.messages_kept == COUNT
    assert [m.data for m in BagReader(tmp_path / "same.mcap").messages()] == [m.data for m in BagReader(whole).messages()]
