"""A recording of two rigs (``/a/...`` and ``/b/...``, as a fleet's ``ros2 bag record -a`` holds
them) made from the sample run-up: rig a's probe blocks as recorded, rig b's with every
displacement halved. Order tracking is linear in the displacements, so rig b's curve must be
exactly half of rig a's, and rig a's equal to the sample's own: each command found the rig it
was asked for (an export's samples and identify's measured response are linear in them too).
Without --namespace, info lists both rigs and analyze, export and identify name them and ask."""
import json
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.analysis.offline import PARAMETERS_KEY, analyze_recording
from ersfd_rig.recording import BagReader, BagWriter, RecordingError
from ersfd_rig.recording.definitions import MessageDefinition
from ersfd_rig.recording.info import BagInfo
from ersfd_rig.recording.message_types import PROBE_TYPE
from ersfd_rig.recording.metadata import TopicMetadata
from ersfd_rig.ros.message_fields import float_array

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"
SCALE_B = 0.5



def _halved(data: bytes) -> bytes:
    msg = deserialize_message(data, ProbeBlock)
    msg.displacements = float_array(SCALE_B * np.asarray(msg.displacements))
    return serialize_message(msg)


@pytest.fixture(scope="module")
def two_rigs(tmp_path_factory):
    reader = BagReader(SAMPLE)
    params = reader.files[0].rosbag2_metadata.custom_data.get(PARAMETERS_KEY)
    out = tmp_path_factory.mktemp("fleet") / "fleet.mcap"
    writer = BagWriter(out, custom_data={PARAMETERS_KEY: params})
    for rig in ("a", "b"):
        for t in reader.topics.values():
            writer.create_topic(TopicMetadata(f"/{rig}{t.name}", t.type, t.serialization_format,
                                              t.offered_qos_profiles, t.type_description_hash),
                                MessageDefinition(t.type, t.schema_encoding, t.schema_text))
    for m in reader.messages():
        writer.write(f"/a{m.topic}", m.data, m.log_time, m.publish_time)
        data = _halved(m.data) if m.type == PROBE_TYPE else m.data
        writer.write(f"/b{m.topic}", data, m.log_time, m.publish_time)
    writer.close()
    return out


def _damper_x(analysis):
    return np.asarray(analysis.result.speeds), np.asarray(analysis.result.channel("damper_x").amplitude_1x)


def test_analyze_takes_the_rig_it_is_asked_for(two_rigs):
    a = analyze_recording(two_rigs, namespace="a", theory=False)
    b = analyze_recording(two_rigs, namespace="/b", theory=False)
    alone = analyze_recording(SAMPLE, theory=False)
    (wa, xa), (wb, xb), (w0, x0) = _damper_x(a), _damper_x(b), _damper_x(alone)
    assert len(wa) > 10
    np.testing.assert_array_equal(wa, w0)
    np.testing.assert_allclose(xa, x0, rtol=1e-12)
    np.testing.assert_array_equal(wb, wa)
    np.testing.assert_allclose(xb, SCALE_B * xa, rtol=1e-9)


def test_a_recording_of_several_rigs_names_them_and_asks_for_one(two_rigs):
    with pytest.raises(RecordingError, match=r"holds 2 rigs \(a, b\): choose one with --namespace NAME"):
        analyze_recording(two_rigs, theory=False)
    with pytest.raises(RecordingError, match=r"--namespace 'c': .* holds no rig under /c; rig namespaces in it: a, b"):
        analyze_recording(two_rigs, namespace="c", theory=False)


def test_info_lists_the_rigs_and_one_rigs_topics(two_rigs):
    reader = BagReader(two_rigs)
    whole = BagInfo.of(reader)
    assert whole.namespaces == ["a", "b"] and "Rigs:               a, b" in whole.format_text()
    only_b = BagInfo.of(reader, "b")
    assert {t["name"] for t in only_b.topics} == {f"/b{t}" for t in BagReader(SAMPLE).topics}
    assert BagInfo.of(BagReader(SAMPLE)).namespaces == [""]


def test_the_commands_take_namespace_and_refuse_a_bad_one(two_rigs, cli):
    info = cli("info", two_rigs, "--namespace", "a", "--json")
    assert info.returncode == 0, info.stderr
    data = json.loads(info.stdout)
    assert data["namespaces"] == ["a", "b"] and data["namespace"] == "a"
    assert all(t["name"].startswith("/a/") for t in data["topics"])
    bad = cli("analyze", two_rigs, "--namespace", "9rig", "--no-rrd", "--no-theory")
    assert bad.returncode == 2 and "--namespace = '9rig' is not a valid ROS namespace" in bad.stderr
    asked = cli("analyze", two_rigs, "--no-rrd", "--no-theory", "--json")
    assert asked.returncode != 0 and "holds 2 rigs (a, b): choose one with --namespace NAME" in asked.stderr
    assert len(asked.stderr.strip().splitlines()) == 1


def test_play_replays_one_rig_of_several(two_rigs):
    from ersfd_rig.commands.play import replayed_rig

    reader = BagReader(two_rigs)
    rig, topics = replayed_rig(reader, "b", None)
    assert rig == "b" and sorted(topics) == sorted(f"/b{t}" for t in BagReader(SAMPLE).topics)
    with pytest.raises(RecordingError, match=r"holds 2 rigs \(a, b\)"):
        replayed_rig(reader, None, None)
    assert replayed_rig(reader, None, ["/a/probes"]) == ("a", ["/a/probes"])   # the topics' rig
    assert replayed_rig(reader, None, ["/a/probes", "/b/probes"]) == ("", ["/a/probes", "/b/probes"])
    assert replayed_rig(BagReader(SAMPLE), None, None) == ("", None)         # one rig, no namespace: all


def test_export_writes_the_rig_it_is_asked_for(two_rigs, tmp_path):
    from ersfd_rig.daq.exporter import export_recording
    from ersfd_rig.daq.source import DaqError

    out = {rig: export_recording(two_rigs, "csv", tmp_path / f"{rig}.csv", namespace=rig) for rig in ("a", "b")}
    assert out["a"].samples == out["b"].samples > 1000 and out["a"].channels == out["b"].channels
    cols = {rig: np.loadtxt(r.output, delimiter=",", skiprows=1) for rig, r in out.items()}
    damper_x = out["a"].channels.index("damper_x")
    np.testing.assert_array_equal(cols["a"][:, 0], cols["b"][:, 0])               # Time
    xa, xb = cols["a"][:, damper_x], cols["b"][:, damper_x]
    assert np.abs(xa).max() > 1e-6
    np.testing.assert_allclose(xb, SCALE_B * xa, rtol=1e-9, atol=1e-15)
    with pytest.raises(DaqError, match=r"2 ersfd_msgs/msg/ProbeBlock topics \(/a/probes, /b/probes\); the export "
                                       r"needs exactly one \(--namespace NAME"):
        export_recording(two_rigs, "csv", tmp_path / "x.csv")
    with pytest.raises(DaqError, match=r"--namespace 'c': no ersfd_msgs/msg/ProbeBlock topic /c/probes"):
        export_recording(two_rigs, "csv", tmp_path / "x.csv", namespace="c")


def test_identify_measures_the_rig_it_is_asked_for(two_rigs):
    from ersfd_rig.identification.measured_response import measured_response

    a, b = (measured_response(two_rigs, namespace=rig) for rig in ("a", "b"))
    np.testing.assert_array_equal(a.speeds, b.speeds)
    np.testing.assert_allclose(b.response, SCALE_B * a.response, rtol=1e-9)
    with pytest.raises(RecordingError, match=r"holds 2 rigs \(a, b\): choose one with --namespace NAME"):
        measured_response(two_rigs)


def test_identify_and_export_take_namespace(two_rigs, cli, tmp_path):
    exported = cli("export", two_rigs, "--format", "csv", "--output", tmp_path / "b.csv", "--namespace", "b", "--json")
    assert exported.returncode == 0, exported.stderr
    assert json.loads(exported.stdout)["samples_per_channel"] > 1000
    for command in (("export", two_rigs, "--format", "csv", "--output", tmp_path / "c.csv"),
                    ("identify", two_rigs, "--fit", "unbalance.delta", "--output", tmp_path / "twin", "--starts", "1")):
        bad = cli(*command, "--namespace", "9rig")
        assert bad.returncode == 2 and "--namespace = '9rig' is not a valid ROS namespace" in bad.stderr, bad.stderr
