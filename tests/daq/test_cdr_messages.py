"""The ROS-free CDR serializer of the importer against rclpy's: the same length and layout (rclpy
decodes our bytes to the message it serialized itself). Bytes are not compared one for one: the
middleware leaves its alignment padding uninitialised, ours is zeros."""
from __future__ import annotations

import numpy as np
from ersfd_msgs.msg import ProbeBlock, SpeedSetpoint
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from ersfd_rig.daq import cdr_messages


def test_probe_block_decodes_as_rclpy_wrote_it():
    rng = np.random.default_rng(3)
    d = rng.standard_normal((3, 7))
    fields = dict(station_names=["brg1", "brg1", "z2"], channel_names=["brg1_x", "brg1_y", "z2_x"],
                  axial_positions=[0.1, 0.1, -0.25], orientations=[0.7, 2.3, 0.1], sensitivities=[7874.0, 7874.0, 0.0],
                  gap_voltages=[-9.5, -9.4, 0.0], shaft_angles=rng.standard_normal(7).tolist(),
                  shaft_speeds=rng.standard_normal(7).tolist())
    mine = cdr_messages.probe_block(stamp_ns=12_345_678_901, frame_id="rig", sequence=42, sample_rate=25600.0,
                                    displacements=d, keyphasor_angle=0.25, **fields)
    msg = ProbeBlock(sequence=42, sample_rate=25600.0, samples_per_channel=7, displacements=d.ravel().tolist(),
                     keyphasor_angle=0.25, **fields)
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 12, 345_678_901, "rig"
    assert len(mine) == len(serialize_message(msg))
    back = deserialize_message(mine, ProbeBlock)
    assert back == msg
    np.testing.assert_array_equal(np.asarray(back.displacements).reshape(3, 7), d)
    # the importer's encoder (per-channel fields encoded once), for a full and a short block
    static = {k: v for k, v in fields.items() if k not in ("shaft_angles", "shaft_speeds")}
    encoder = cdr_messages.ProbeBlockEncoder(frame_id="rig", sample_rate=25600.0, keyphasor_angle=0.25, **static)
    assert deserialize_message(encoder.encode(12_345_678_901, 42, d, fields["shaft_angles"],
                                              fields["shaft_speeds"]), ProbeBlock) == msg
    short = deserialize_message(encoder.encode(5, 43, d[:, :2], fields["shaft_angles"][:2],
                                               fields["shaft_speeds"][:2]), ProbeBlock)
    assert short.samples_per_channel == 2 and list(short.displacements) == d[:, :2].ravel().tolist()
    assert list(short.channel_names) == fields["channel_names"] and short.sequence == 43


def test_setpoint_and_joint_state_decode_as_rclpy_wrote_them():
    msg = SpeedSetpoint(speed=123.5, acceleration=0.75, phase=SpeedSetpoint.PHASE_RAMP)
    msg.header.stamp.sec = 3
    mine = cdr_messages.speed_setpoint(stamp_ns=3_000_000_000, speed=123.5, acceleration=0.75,
                                       phase=SpeedSetpoint.PHASE_RAMP)
    assert len(mine) == len(serialize_message(msg)) and deserialize_message(mine, SpeedSetpoint) == msg
    js = JointState(name=["a_x", "b_y"], position=[-9.5, -10.25])
    js.header.stamp.nanosec, js.header.frame_id = 5, "rig"
    mine = cdr_messages.joint_state(stamp_ns=5, frame_id="rig", names=["a_x", "b_y"], positions=[-9.5, -10.25])
    # rclpy's buffer ends with alignment slack for the empty float64 sequences (8 B more): not data
    assert 0 <= len(serialize_message(js)) - len(mine) <= 8 and deserialize_message(mine, JointState) == js
    for names in (["a_x", "b_y"], ["abc_x"]):
        encoded = cdr_messages.JointStateEncoder("rig", names).encode(5, [-9.5, -10.25][:len(names)])
        js = JointState(name=names, position=[-9.5, -10.25][:len(names)])
        js.header.stamp.nanosec, js.header.frame_id = 5, "rig"
        assert deserialize_message(encoded, JointState) == js
