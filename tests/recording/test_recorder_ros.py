"""The recorder node in its own process: nothing lost at rig rates, SIGINT/SIGTERM finalize,
SIGKILL leaves a file readable up to its last chunk. Checked with the independent ``mcap``
reader against the publishers' own sequence numbers."""
import signal
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from conftest import HERE, start
from ros_harness import wait_until
from ersfd_rig.recording import BagReader
from ersfd_rig.recording.qos import parse_profiles
from ersfd_rig.recording.recover import recover_file


SENSOR_MESSAGES = 50


def _recorder(output, topics, chunk_interval=0.2):
    topic_list = "[" + ",".join(f"'{t}'" for t in topics) + "]"
    return start("-m", "ersfd_rig.nodes.recorder", "--ros-args", "-p", f"output:={output}",
                 "-p", f"topics:={topic_list}", "-p", f"chunk_interval:={chunk_interval}")


def _publisher(topic, kind, count, rate):
    return start(HERE / "_publisher.py", topic, kind, count, rate)


def _finish(proc, timeout=60):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def _sequence_numbers(path):
    """Per topic, the sequence numbers the publishers wrote into the recorded messages."""
    numbers = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, value in reader.iter_decoded_messages(log_time_order=True):
            n = int(value.data[0]) if channel.topic in ("/hr", "/sensor") else int.from_bytes(bytes(value.data[:4]), "little")
            numbers.setdefault(channel.topic, []).append(n)
            assert message.publish_time <= message.log_time  # source stamp precedes reception
    return numbers


def test_high_rate_and_big_messages_lose_nothing_and_sigint_finalizes(tmp_path):
    output = tmp_path / "rig.mcap"
    recorder = _recorder(output, ["/hr", "/big"])
    fast = _publisher("/hr", "array", 4000, 2000.0)   # 2000 msg/s for 2 s
    big = _publisher("/big", "big", 50, 25.0)         # 500 kB at 25 Hz = 12.5 MB/s for 2 s
    for proc in (fast, big):
        rc, out, err = _finish(proc)
        assert rc == 0, err
        assert out.startswith("published")
    recorder.send_signal(signal.SIGINT)
    rc, _, err = _finish(recorder)
    assert rc == 0, err
    numbers = _sequence_numbers(output)
    assert sorted(numbers["/hr"]) == list(range(4000))
    assert sorted(numbers["/big"]) == list(range(50))
    with open(output, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == 4050
    for channel in summary.channels.values():
        [offer] = parse_profiles(channel.metadata["offered_qos_profiles"])
        assert offer.reliability == "reliable"
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        assert summary.schemas[channel.schema_id].encoding == "ros2msg"


def test_sigterm_finalizes(tmp_path):
    output = tmp_path / "term.mcap"
    recorder = _recorder(output, ["/hr"])
    rc, _, err = _finish(_publisher("/hr", "array", 300, 500.0))
    assert rc == 0, err
    recorder.send_signal(signal.SIGTERM)
    rc, _, err = _finish(recorder)
    assert rc == 0, err
    reader = BagReader(output)
    assert reader.complete and reader.message_count == 300


def test_sigkill_leaves_a_file_readable_up_to_the_last_chunk(tmp_path):
    output = tmp_path / "killed.mcap"
    recorder = _recorder(output, ["/hr"], chunk_interval=0.2)
    publisher = _publisher("/hr", "array", 3000, 1000.0)  # 3 s
    def size():
        return output.stat().st_size if output.exists() else 0

    # chunks on disk while the publisher still has most of its 3 s to go: the kill lands mid-recording
    wait_until(lambda: size() >= 20_000, 30.0, "the recording's first chunks on disk", poll=0.05)
    recorder.send_signal(signal.SIGKILL)
    recorder.wait(timeout=10)
    publisher.terminate()  # it would wait for acknowledgements from the dead recorder
    _finish(publisher)
    reader = BagReader(output)
    assert not reader.complete
    indices = [int(m.data[0]) for _, m in reader.decoded()]
    assert len(indices) > 0 and indices == list(range(len(indices)))  # a prefix, no gap
    report = recover_file(output, tmp_path / "fixed.mcap")
    assert report.messages_kept == len(indices)
    assert BagReader(tmp_path / "fixed.mcap").complete


def test_all_discovered_topics_into_a_split_bag_directory(tmp_path):
    bag_dir = tmp_path / "run_bag"
    recorder = start("-m", "ersfd_rig.nodes.recorder", "--ros-args", "-p", f"output:={bag_dir}",
                     "-p", "max_bagfile_size:=12000", "-p", "chunk_size:=16384")
    rc, _, err = _finish(_publisher("/hr", "array", 600, 300.0))
    assert rc == 0, err
    recorder.send_signal(signal.SIGINT)
    rc, _, err = _finish(recorder)
    assert rc == 0, err
    files = sorted(bag_dir.glob("*.mcap"))
    assert len(files) >= 2 and (bag_dir / "metadata.yaml").is_file()
    reader = BagReader(bag_dir)
    assert reader.complete and "/rosout" in reader.topics  # discovered without being named
    assert sorted(int(m.data[0]) for _, m in reader.decoded(topics=["/hr"])) == list(range(600))


def _recorder_subscribed(node, topic):
    return any(i.node_name == "recorder" for i in node.get_subscriptions_info_by_topic(topic))


def test_a_topic_seen_first_from_its_subscribers_is_recorded_from_a_best_effort_publisher(ros, tmp_path):
    """A monitoring tool subscribed to /sensor before its driver started: the recorder, which
    subscribes as soon as it sees the topic, must still take the best-effort publisher (sensor-data
    QoS) that appears later, whose QoS a reliable subscription never matches."""
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Float64MultiArray

    node = ros.node("sensor_monitor")
    node.create_subscription(Float64MultiArray, "/sensor", lambda _: None, qos_profile_sensor_data)
    output = tmp_path / "sensor.mcap"
    recorder = _recorder(output, ["/sensor"])
    try:
        wait_until(lambda: _recorder_subscribed(node, "/sensor"), 30.0, "the recorder's subscription to /sensor")
        pub = node.create_publisher(Float64MultiArray, "/sensor", qos_profile_sensor_data)
        wait_until(lambda: pub.get_subscription_count() >= 2, 30.0, "the recorder matching the best-effort publisher")
        for i in range(SENSOR_MESSAGES):
            pub.publish(Float64MultiArray(data=[float(i)]))
            time.sleep(0.01)   # 100 Hz, as a sensor driver publishes
        wait_until(lambda: output.exists(), 10.0, "the recording")
    finally:
        recorder.send_signal(signal.SIGINT)
        rc, _, err = _finish(recorder)
    assert rc == 0, err
    numbers = _sequence_numbers(output)
    assert numbers["/sensor"] == list(range(SENSOR_MESSAGES))   # best effort on loopback at 100 Hz: none lost
