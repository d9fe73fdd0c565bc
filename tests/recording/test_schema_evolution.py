"""A recording made before one of the rig's messages changed stays readable: the reader decodes a
topic with the schema stored in the file when the installed definition differs from it.

The file here is written with the one-sample BearingForces of the first release (its CDR bytes
encoded from that schema by mcap_ros2's independent encoder, not by rclpy), while the installed
BearingForces is a block of samples."""
from pathlib import Path

from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

from ersfd_rig.recording import BagReader, BagWriter, DefinitionSource, TopicMetadata
from ersfd_rig.recording.definitions import DELIMITER_RULE, MessageDefinition
from ersfd_rig.analysis.samples import ForceSample
from ersfd_rig.ros.recorded_types import to_installed

TYPE = "ersfd_msgs/msg/BearingForces"
OLD_FIELDS = """\
uint8 SUSPENSION = 0
uint8 INNER_BOSSES = 1
uint8 OUTER_BOSSES = 2
uint8 BOTH_BOSSES = 3
std_msgs/Header header
float64[3] support_force_x
float64[3] support_force_y
float64 damper_force_radial
float64 damper_force_tangential
float64 damper_force_x
float64 damper_force_y
float64 eccentricity
float64 eccentricity_ratio
float64 whirl_rate
float64 seepage_velocity
uint8 contact_state
bool rub
float64 rub_force
uint64 contact_event_count
"""


FIRST_RELEASE_SAMPLE = {
    "header": {"stamp": {"sec": 12, "nanosec": 500_000_000}, "frame_id": "rig"},
    "support_force_x": [1.0, 2.0, 3.0], "support_force_y": [-1.0, -2.0, -3.0],
    "damper_force_radial": 40.0, "damper_force_tangential": 5.0, "damper_force_x": 6.0,
    "damper_force_y": 7.0, "eccentricity": 2e-5, "eccentricity_ratio": 0.125, "whirl_rate": 120.0,
    "seepage_velocity": 0.0, "contact_state": 1, "rub": True, "rub_force": 9.0,
    "contact_event_count": 3}
"""One message of that definition (its fields by name)."""


def old_definition() -> str:
    """The first release's BearingForces with the installed std_msgs/Header after it."""
    installed = DefinitionSource().definition(TYPE).text
    header = installed[installed.index(DELIMITER_RULE):]
    return OLD_FIELDS + "\n" + header


def test_a_recording_of_the_one_sample_bearing_forces_still_decodes(tmp_path):
    text = old_definition()
    encode = serialize_dynamic(TYPE, text)[TYPE]
    sample = FIRST_RELEASE_SAMPLE
    path = tmp_path / "old.mcap"
    writer = BagWriter(path)
    writer.create_topic(TopicMetadata(name="/bearing_forces", type=TYPE, serialization_format="cdr"),
                        MessageDefinition(TYPE, "ros2msg", text))
    writer.write("/bearing_forces", encode(sample), 12_500_000_000, 12_500_000_000)
    writer.close()

    [(raw, msg)] = list(BagReader(path).decoded())
    assert raw.topic == "/bearing_forces"
    assert msg.damper_force_radial == 40.0 and list(msg.support_force_y) == [-1.0, -2.0, -3.0]
    [s] = ForceSample.from_message(msg)
    assert s.t == 12.5 and s.support_force_x == (1.0, 2.0, 3.0) and s.eccentricity_ratio == 0.125
    assert s.contact_state == 1 and s.rub and s.contact_event_count == 3


def test_a_recording_of_the_installed_definition_decodes_with_the_installed_type(tmp_path):
    from ersfd_msgs.msg import BearingForces
    from rclpy.serialization import serialize_message

    path = tmp_path / "new.mcap"
    writer = BagWriter(path)
    writer.create_topic(TopicMetadata(name="/bearing_forces", type=TYPE, serialization_format="cdr"),
                        DefinitionSource().definition(TYPE))
    msg = BearingForces(sample_rate=50.0, samples=2, support_force_x=[1.0] * 6, support_force_y=[2.0] * 6,
                        damper_force_radial=[3.0, 4.0], damper_force_tangential=[0.0, 0.0],
                        eccentricity=[1e-5, 2e-5], eccentricity_ratio=[0.1, 0.2], whirl_rate=[1.0, 2.0],
                        contact_state=[0, 0], rub=[False, False], rub_force=[0.0, 0.0], contact_event_count=[0, 0],
                        damper_force_x=[0.0, 0.0], damper_force_y=[0.0, 0.0])
    msg.header.stamp.sec = 3
    writer.write("/bearing_forces", serialize_message(msg), 3_000_000_000, 3_000_000_000)
    writer.close()
    [(_, back)] = list(BagReader(path).decoded())
    assert isinstance(back, BearingForces)
    samples = ForceSample.from_message(back)
    assert [s.t for s in samples] == [3.0, 3.02] and [s.damper_force_radial for s in samples] == [3.0, 4.0]
    assert samples[1].eccentricity_ratio == 0.2


SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"


def test_a_message_of_an_older_definition_becomes_the_installed_type_with_what_it_carries():
    """to_installed (what ``play`` publishes for such a topic): the checked-in sample recording's
    BearingForces, decoded from its stored schema (a scalar seepage_velocity, no displacements),
    keeps every common field and lists the ones it cannot fill; the installed type's CDR of the
    result decodes to the same values again."""
    from ersfd_msgs.msg import BearingForces
    from rclpy.serialization import deserialize_message, serialize_message

    reader = BagReader(SAMPLE)
    assert not reader.installed_matches("/bearing_forces") and reader.installed_matches("/probes")
    recorded = [m for _, m in reader.decoded(["/bearing_forces"])][5]
    assert recorded.samples > 1 and not isinstance(recorded, BearingForces)
    msg, left = to_installed(recorded, BearingForces)
    assert left == ["damper_displacement_x", "damper_displacement_y", "ring_displacement_x", "ring_displacement_y",
                    "seepage_velocity"]
    back = deserialize_message(serialize_message(msg), BearingForces)
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (recorded.header.stamp.sec,
                                                                  recorded.header.stamp.nanosec)
    for name in ("samples", "sample_rate"):
        assert getattr(back, name) == getattr(recorded, name)
    for name in ("support_force_x", "damper_force_radial", "eccentricity_ratio", "whirl_rate", "rub_force",
                 "contact_event_count", "contact_state", "rub"):
        assert list(getattr(back, name)) == list(getattr(recorded, name)), name
    assert list(back.seepage_velocity) == []


def test_nested_messages_are_converted_field_by_field():
    """The first release's one-sample BearingForces: its Header (a nested message) is carried, the
    numbers that became sequences are listed, not forced."""
    from ersfd_msgs.msg import BearingForces

    text = old_definition()
    decode = generate_dynamic(TYPE, text)[TYPE]
    encode = serialize_dynamic(TYPE, text)[TYPE]
    sample = FIRST_RELEASE_SAMPLE
    msg, left = to_installed(decode(encode(sample)), BearingForces)
    assert msg.header.frame_id == "rig" and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500_000_000)
    assert list(msg.support_force_x) == [1.0, 2.0, 3.0]
    assert "sample_rate" in left and "samples" in left and "damper_force_radial" in left and "rub" in left
    assert "header" not in " ".join(left) and "support_force_x" not in left


def test_info_says_which_topics_play_converts():
    from ersfd_rig.recording.info import BagInfo

    info = BagInfo.of(BagReader(SAMPLE))
    by_name = {t["name"]: t for t in info.topics}
    assert not by_name["/bearing_forces"]["definition_installed"] and by_name["/probes"]["definition_installed"]
    [line] = [l for l in info.format_text().splitlines() if "/bearing_forces" in l]
    assert "converted by play" in line
    assert not any("converted by play" in l for l in info.format_text().splitlines() if "/probes " in l)
