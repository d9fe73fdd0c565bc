"""The imported recording's topics as the rig's recorder writes them: names, types, QoS, and the
one RAMP set-point that starts the measured curve.

One place for the layout, so the probe blocks (:mod:`.probe_blocks`) and the importer write the
same topics the live rig records, and ``analyze`` reads an import like a rig run.
"""
from __future__ import annotations

from dataclasses import dataclass

from ersfd_rig.analysis.samples import PHASE_RAMP
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.definitions import DefinitionSource
from ersfd_rig.recording.message_types import PROBE_TYPE, SETPOINT_TYPE
from ersfd_rig.recording.metadata import TopicMetadata
from ersfd_rig.recording.qos import QosProfile

from . import cdr_messages

PROBES, SETPOINT, VOLTAGES = "probes", "speed_setpoint", "probe_voltages"   # relative to the rig's namespace
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
_TYPES = {SETPOINT: SETPOINT_TYPE, PROBES: PROBE_TYPE, VOLTAGES: JOINT_STATE_TYPE}
_QOS = {PROBES: QosProfile(history="keep_last", depth=1000),
        SETPOINT: QosProfile(history="keep_last", depth=1, durability="transient_local"),
        VOLTAGES: QosProfile(history="keep_last", depth=50)}


@dataclass(frozen=True)
class RigTopics:
    """The imported rig's absolute topic names: ``/probes`` ..., or under ``/NAME/`` for a rig
    imported into a namespace (as a rig run with ``run-up --namespace NAME`` records them)."""

    namespace: str = ""

    def name(self, relative: str) -> str:
        return rig_namespace.topic(self.namespace, relative)

    @property
    def probes(self) -> str:
        return self.name(PROBES)

    @property
    def voltages(self) -> str:
        return self.name(VOLTAGES)

    @property
    def setpoint(self) -> str:
        return self.name(SETPOINT)


def create_topics(bag, topics: RigTopics = RigTopics()) -> None:
    source_defs = DefinitionSource()
    for relative, type_name in _TYPES.items():
        bag.create_topic(TopicMetadata(name=topics.name(relative), type=type_name,
                                       offered_qos_profiles=(_QOS[relative],)),
                         source_defs.definition(type_name))


def write_setpoint(bag, t0, duration, w_first, w_end, topics: RigTopics = RigTopics()) -> None:
    """One RAMP set-point at the first sample: the measured curve starts with the data."""
    target = w_end if w_end is not None else w_first
    ns = int(round(t0 * 1e9))
    rate = abs(target - w_first) / duration if duration > 0 else 0.0
    bag.write(topics.setpoint, cdr_messages.speed_setpoint(stamp_ns=ns, speed=max(target, 0.0),
                                                           acceleration=rate, phase=PHASE_RAMP), ns, ns)
