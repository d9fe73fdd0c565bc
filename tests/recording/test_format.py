"""The file format matches rosbag2 (Jazzy) and reads back with an independent MCAP reader."""
import json
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray, String

from ersfd_rig.recording import BagReader, BagWriter, DefinitionSource, QosProfile, TopicMetadata
from ersfd_rig.recording.definitions import package_share_directory
from ersfd_rig.recording.metadata import BagMetadata
from ersfd_rig.recording.qos import parse_profiles, playback_profile, serialize_profiles
from ersfd_rig.recording.yaml_emitter import dump

# The first rosbag2 metadata record of rosbag2's own test bag
# rosbag2_tests/resources/mcap/bag_with_topics_and_service_events (metadata version 8), verbatim.
ROSBAG2_INITIAL_RECORD = (
    'version: 8\nstorage_identifier: mcap\nduration:\n  nanoseconds: 0\nstarting_time:\n'
    '  nanoseconds_since_epoch: 9223372036854775807\nmessage_count: 0\ntopics_with_message_count:\n'
    '  []\ncompression_format: ""\ncompression_mode: ""\nrelative_file_paths:\n  - abc_0.mcap\n'
    'files:\n  - path: abc_0.mcap\n    starting_time:\n      nanoseconds_since_epoch: 9223372036854775807\n'
    '    duration:\n      nanoseconds: 0\n    message_count: 0\ncustom_data: ~\nros_distro: rolling')
# One topic entry of that bag's final record: v8 stored the QoS profiles as a quoted YAML string.
ROSBAG2_V8_TOPIC = (
    'topics_with_message_count:\n  - topic_metadata:\n      name: /test_topic1\n'
    '      type: test_msgs/msg/Strings\n      serialization_format: cdr\n'
    '      offered_qos_profiles: "- history: 3\\n  depth: 0\\n  reliability: 1\\n  durability: 2\\n'
    '  deadline:\\n    sec: 9223372036\\n    nsec: 854775807\\n  lifespan:\\n    sec: 9223372036\\n'
    '    nsec: 854775807\\n  liveliness: 1\\n  liveliness_lease_duration:\\n    sec: 9223372036\\n'
    '    nsec: 854775807\\n  avoid_ros_namespace_conventions: false"\n'
    '      type_description_hash: RIHS01_eee55533636293ac7c94c62432eedb5777eb849847d2a17b4dcead8c4a20ab32\n'
    '    message_count: 1')
JAZZY_QOS_TEXT = (
    "- history: unknown\n  depth: 0\n  reliability: reliable\n  durability: transient_local\n"
    "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 1\n    nsec: 500000000\n"
    "  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false")


def test_yaml_layout_is_yaml_cpp_byte_for_byte():
    node = yaml.safe_load(ROSBAG2_INITIAL_RECORD)
    assert dump(node) == ROSBAG2_INITIAL_RECORD
    node = yaml.safe_load(ROSBAG2_V8_TOPIC)
    assert dump(node) == ROSBAG2_V8_TOPIC


def test_v9_qos_text_round_trips_and_v8_integers_parse():
    profile = QosProfile(durability="transient_local", lifespan_ns=1_500_000_000)
    assert serialize_profiles([profile]) == JAZZY_QOS_TEXT
    assert parse_profiles(JAZZY_QOS_TEXT) == (profile,)
    v8 = yaml.safe_load(ROSBAG2_V8_TOPIC)["topics_with_message_count"][0]["topic_metadata"]
    (old,) = parse_profiles(v8["offered_qos_profiles"])
    assert old == QosProfile(history="unknown", reliability="reliable", durability="volatile")
    assert serialize_profiles([]) == "[]"


def test_definition_concatenates_dependencies_like_rosbag2():
    text = DefinitionSource().definition("sensor_msgs/msg/Imu").text
    blocks = text.split("\n" + "=" * 80 + "\n")
    # Root first, then dependencies depth first in sorted order, each once (std::set order).
    names = [b.split("\n", 1)[0] for b in blocks[1:]]
    assert names == ["MSG: geometry_msgs/Quaternion", "MSG: geometry_msgs/Vector3",
                     "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]

    def msg_file(pkg, name):
        return (package_share_directory(pkg) / "msg" / f"{name}.msg").read_text()

    assert blocks[0] == msg_file("sensor_msgs", "Imu")
    assert blocks[3] == "MSG: std_msgs/Header\n" + msg_file("std_msgs", "Header")
    assert blocks[4] == "MSG: builtin_interfaces/Time\n" + msg_file("builtin_interfaces", "Time")


def test_missing_definitions_are_empty_as_rosbag2_writes_them():
    source = DefinitionSource()
    assert (source.definition("no_such_pkg/msg/X").encoding, source.definition("no_such_pkg/msg/X").text) == ("", "")
    assert source.definition("not a type").encoding == "unknown"


def _write_sample(path: Path, **options):
    source = DefinitionSource()
    bag = BagWriter(path, fsync=False, **options)
    qos = (QosProfile(history="unknown", reliability="best_effort"),)
    imu_topic = TopicMetadata("/imu", "sensor_msgs/msg/Imu", offered_qos_profiles=qos,
                              type_description_hash="RIHS01_" + "ab" * 32)
    arr_topic = TopicMetadata("/rig/probes", "std_msgs/msg/Float64MultiArray")
    for topic in (imu_topic, arr_topic):
        bag.create_topic(topic, source.definition(topic.type))
    t0 = 1_700_000_000_000_000_000
    sent = []
    for i in range(300):
        if i % 3 == 0:
            msg = Imu()
            msg.header.frame_id = f"imu{i}"
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, i
            msg.linear_acceleration.x = 0.25 * i
            topic = "/imu"
        else:
            msg = Float64MultiArray(data=[float(i), -1.5 * i, 3.0])
            topic = "/rig/probes"
        log_time = t0 + i * 1_000_000
        bag.write(topic, serialize_message(msg), log_time, log_time - 5000)
        sent.append((topic, log_time, msg))
    bag.close()
    return sent


def test_independent_reader_decodes_every_message_and_sees_rosbag2_metadata(tmp_path):
    path = tmp_path / "run.mcap"
    sent = _write_sample(path, chunk_size=4096)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == "ros2"
        decoded = list(reader.iter_decoded_messages(log_time_order=True))
        metadata = list(reader.iter_metadata())
    assert len(decoded) == len(sent) == summary.statistics.message_count
    for (schema, channel, message, value), (topic, log_time, original) in zip(decoded, sent):
        assert channel.topic == topic and channel.message_encoding == "cdr"
        assert message.log_time == log_time and message.publish_time == log_time - 5000
        assert message.sequence == 0
        if topic == "/imu":
            assert value.header.frame_id == original.header.frame_id
            assert value.header.stamp.nanosec == original.header.stamp.nanosec
            assert value.linear_acceleration.x == original.linear_acceleration.x
        else:
            assert list(value.data) == list(original.data)
    stats = summary.statistics
    channel_by_topic = {c.topic: c for c in summary.channels.values()}
    assert stats.channel_message_counts[channel_by_topic["/imu"].id] == 100
    assert stats.channel_message_counts[channel_by_topic["/rig/probes"].id] == 200
    assert stats.message_start_time == sent[0][1] and stats.message_end_time == sent[-1][1]
    assert stats.chunk_count == len(summary.chunk_indexes) > 1
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    imu_channel = channel_by_topic["/imu"]
    schema = summary.schemas[imu_channel.schema_id]
    assert (schema.name, schema.encoding) == ("sensor_msgs/msg/Imu", "ros2msg")
    assert schema.data.decode() == DefinitionSource().definition("sensor_msgs/msg/Imu").text
    assert parse_profiles(imu_channel.metadata["offered_qos_profiles"])[0].reliability == "best_effort"
    assert imu_channel.metadata["topic_type_hash"] == "RIHS01_" + "ab" * 32
    # rosbag2 writes its metadata record at open (empty) and at close (final counts).
    assert [m.name for m in metadata] == ["rosbag2", "rosbag2"]
    first = BagMetadata.parse(metadata[0].metadata["serialized_metadata"])
    final = BagMetadata.parse(metadata[1].metadata["serialized_metadata"])
    assert first.message_count == 0 and first.starting_time == 2**63 - 1
    assert final.version == 9 and final.storage_identifier == "mcap"
    assert final.message_count == 300 and final.topic_message_counts == {"/imu": 100, "/rig/probes": 200}
    assert final.starting_time == sent[0][1] and final.duration == sent[-1][1] - sent[0][1]
    assert final.relative_file_paths == ["run.mcap"]


def test_split_bag_directory_has_numbered_files_and_metadata_yaml(tmp_path):
    bag_dir = tmp_path / "rig_bag"
    sent = _write_sample(bag_dir, chunk_size=2048, max_bagfile_size=6000)
    files = sorted(bag_dir.glob("*.mcap"))
    assert len(files) >= 2
    assert [f.name for f in files] == sorted(f"rig_bag_{i}.mcap" for i in range(len(files)))
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == [f"rig_bag_{i}.mcap" for i in range(len(files))]
    assert info["message_count"] == len(sent) == sum(f["message_count"] for f in info["files"])
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]} == {
        "/imu": 100, "/rig/probes": 200}
    total = 0
    for path in files:  # every file stands alone: schemas and channels repeated
        with open(path, "rb") as f:
            total += len(list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()))
    assert total == len(sent)
    reader = BagReader(bag_dir)
    assert [m.log_time for m in reader.messages()] == [log_time for _, log_time, _ in sent]


def test_split_by_duration(tmp_path):
    sent = _write_sample(tmp_path / "bag", max_bagfile_duration=0.1)  # 300 messages 1 ms apart
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(info["files"]) == 3
    assert [f["message_count"] for f in info["files"]] == [101, 101, 98]
    assert sum(f["message_count"] for f in info["files"]) == len(sent)


def test_our_reader_decodes_with_installed_types(tmp_path):
    path = tmp_path / "run.mcap"
    sent = _write_sample(path)
    pairs = list(BagReader(path).decoded(topics=["/imu"]))
    assert len(pairs) == 100
    for (raw, msg), (_, log_time, original) in zip(pairs, [s for s in sent if s[0] == "/imu"]):
        assert isinstance(msg, Imu) and msg == original and raw.log_time == log_time
        assert raw.type == "sensor_msgs/msg/Imu"


def test_type_not_installed_is_listed_and_decoded_from_the_schema(tmp_path, cli_here):
    from mcap_ros2._dynamic import serialize_dynamic

    from ersfd_rig.recording.definitions import MessageDefinition

    schema = "float64 omega\nstring note\nint32[] ids\n"
    encode = serialize_dynamic("ghost_msgs/msg/Rotor", schema)["ghost_msgs/msg/Rotor"]
    path = tmp_path / "ghost.mcap"
    bag = BagWriter(path, fsync=False)
    bag.create_topic(TopicMetadata("/ghost", "ghost_msgs/msg/Rotor"),
                     MessageDefinition("ghost_msgs/msg/Rotor", "ros2msg", schema))
    for i in range(5):
        bag.write("/ghost", encode({"omega": 10.0 * i, "note": f"n{i}", "ids": [i, i + 1]}), 1000 + i, 1000 + i)
    bag.close()
    values = [(m.omega, m.note, list(m.ids)) for _, m in BagReader(path).decoded()]
    assert values == [(10.0 * i, f"n{i}", [i, i + 1]) for i in range(5)]
    result = cli_here("info", path, "--json")
    assert result.returncode == 0, result.stderr
    [topic] = json.loads(result.stdout)["topics"]
    assert topic["name"] == "/ghost" and topic["count"] == 5 and topic["type_installed"] is False
    text = cli_here("info", path).stdout
    assert "type not installed" in text


def test_info_lists_topics_counts_and_times(tmp_path, cli_here):
    path = tmp_path / "run.mcap"
    sent = _write_sample(path)
    result = cli_here("info", path, "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["message_count"] == 300 and info["complete"] is True
    assert info["start_ns"] == sent[0][1] and info["end_ns"] == sent[-1][1]
    assert info["duration_s"] == pytest.approx(0.299)
    assert info["compression"] == ["zstd"]
    assert {t["name"]: (t["type"], t["count"]) for t in info["topics"]} == {
        "/imu": ("sensor_msgs/msg/Imu", 100), "/rig/probes": ("std_msgs/msg/Float64MultiArray", 200)}
    text = cli_here("info", path).stdout
    assert "Messages:           300" in text and "Topic: /imu | Type: sensor_msgs/msg/Imu | Count: 100" in text


def test_string_payloads_round_trip_bytes_exactly(tmp_path):
    path = tmp_path / "s.mcap"
    bag = BagWriter(path, compression="none", fsync=False)
    bag.create_topic(TopicMetadata("/s", "std_msgs/msg/String"), DefinitionSource().definition("std_msgs/msg/String"))
    payloads = [serialize_message(String(data="x" * n)) for n in range(0, 2000, 97)]
    for i, data in enumerate(payloads):
        bag.write("/s", data, i, i)
    bag.close()
    assert [m.data for m in BagReader(path).messages()] == payloads


def test_player_offers_the_recorded_history_depth_or_a_deep_queue():
    deep = QosProfile(history="keep_last", depth=500, reliability="reliable")
    shallow = QosProfile(history="keep_last", depth=1, reliability="reliable")
    assert playback_profile([deep]).depth == 500 and playback_profile([deep]).history == "keep_last"
    assert playback_profile([shallow, deep]).depth == 500            # the deepest of same-QoS publishers
    # what DDS reports (and the recordings hold): history unknown -> a deep queue, not rosbag2's 10
    unknown = QosProfile(history="unknown", depth=0, reliability="reliable")
    assert (playback_profile([unknown]).history, playback_profile([unknown]).depth) == ("keep_last", 1000)
    assert playback_profile([QosProfile(history="keep_all", depth=0)]).history == "keep_all"
    latched = QosProfile(history="keep_last", depth=1, durability="transient_local")
    assert playback_profile([latched]).durability == "transient_local"
    # publishers that disagree: rosbag2's default offer
    mixed = playback_profile([deep, QosProfile(history="keep_last", depth=5, reliability="best_effort")])
    assert (mixed.history, mixed.depth, mixed.reliability, mixed.durability) == ("keep_last", 10, "reliable",
                                                                                 "volatile")
