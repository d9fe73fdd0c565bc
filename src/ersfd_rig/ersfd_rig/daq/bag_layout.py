"""The imported recording's topics as the rig's recorder writes them: names, types, QoS, and the
one RAMP set-point that starts the measured curve.

One place for the layout, so the probe blocks (:mod:`.probe_blocks`) and the importer write the
same topics the live rig records, and ``analyze`` reads an import like a rig run.
"""
from __future__ import annotations

from ersfd_rig.analysis.samples import PHASE_RAMP
from ersfd_rig.recording.definitions import DefinitionSource
from ersfd_rig.recording.message_types import PROBE_TYPE, SETPOINT_TYPE
from ersfd_rig.recording.metadata import TopicMetadata
from ersfd_rig.recording.qos import QosProfile

from . import cdr_messages

PROBES_TOPIC, SETPOINT_TOPIC, VOLTAGES_TOPIC = "/probes", "/speed_setpoint", "/probe_voltages"
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
_QOS = {PROBES_TOPIC: QosProfile(history="keep_last", depth=1000),
        SETPOINT_TOPIC: QosProfile(history="keep_last", depth=1, durability="transient_local"),
        VOLTAGES_TOPIC: QosProfile(history="keep_last", depth=50)}


def create_topics(bag) -> None:
    source_defs = DefinitionSource()
    for topic, type_name in ((SETPOINT_TOPIC, SETPOINT_TYPE), (PROBES_TOPIC, PROBE_TYPE),
                             (VOLTAGES_TOPIC, JOINT_STATE_TYPE)):
        bag.create_topic(TopicMetadata(name=topic, type=type_name, offered_qos_profiles=(_QOS[topic],)),
                         source_defs.definition(type_name))


def write_setpoint(bag, t0, duration, w_first, w_end) -> None:
    """One RAMP set-point at the first sample: the measured curve starts with the data."""
    target = w_end if w_end is not None else w_first
    ns = int(round(t0 * 1e9))
    rate = abs(target - w_first) / duration if duration > 0 else 0.0
    bag.write(SETPOINT_TOPIC, cdr_messages.speed_setpoint(stamp_ns=ns, speed=max(target, 0.0),
                                                          acceleration=rate, phase=PHASE_RAMP), ns, ns)
