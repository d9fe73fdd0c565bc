"""Installed ROS message types by name, a recorded message as the installed type, and rosbag2 QoS <->
rclpy QoS. Imports rclpy lazily."""
from __future__ import annotations

import array
import importlib
import re

from .qos import INFINITE_NS, QosProfile

_TYPE_NAME = re.compile(r"^([A-Za-z0-9_]+)/(msg|srv|action)/([A-Za-z0-9_]+)$")


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` if its package is importable, else None."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        return None
    package, kind, name = match.groups()
    try:
        module = importlib.import_module(f"{package}.{kind}")
    except ImportError:
        return None
    return getattr(module, name, None)


_SEQUENCES = (list, tuple, bytes, bytearray, array.array)


def to_installed(recorded, cls, _prefix: str = "") -> tuple[object, list[str]]:
    """``recorded``, a message decoded with the definition a recording stored, as the installed
    type ``cls``, and the fields of ``cls`` left at their defaults.

    A field of ``cls`` takes the recorded field of the same name when that has a form the
    installed field accepts (a number, a string, a sequence of numbers; a message or a sequence
    of messages, converted field by field the same way); a field the recording lacks, or whose
    form changed (a number that became a sequence), keeps its default and is listed, dotted
    (``header.frame_id``, ``channels[].phase_2x``). Recorded fields ``cls`` lacks are dropped.
    """
    from rosidl_parser.definition import AbstractNestedType, NamespacedType

    msg, left = cls(), []
    for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
        where = _prefix + name
        if not hasattr(recorded, name):
            left.append(where)
            continue
        value = getattr(recorded, name)
        nested = slot.value_type if isinstance(slot, AbstractNestedType) else None
        if (nested is not None) != isinstance(value, _SEQUENCES):   # rclpy takes True for a bool[]
            left.append(where)
            continue
        if isinstance(slot, NamespacedType):
            value, lost = to_installed(value, _class_of(slot), where + ".")
            left += lost
        elif isinstance(nested, NamespacedType):
            converted = [to_installed(v, _class_of(nested), where + "[].") for v in value]
            value = [m for m, _ in converted]
            left += sorted({f for _, lost in converted for f in lost})
        try:
            setattr(msg, name, value)
        except (AssertionError, TypeError, ValueError):   # rclpy's setters assert the form
            left.append(where)
    return msg, left


def _class_of(namespaced) -> type:
    """The installed class of a rosidl NamespacedType (``pkg/msg/Name``)."""
    name = "/".join((*namespaced.namespaces, namespaced.name))
    cls = message_class(name)
    if cls is None:
        raise ValueError(f"message type {name} is not installed")
    return cls


def _settable(policy: str) -> str:
    """rmw reports ``unknown`` (and Foxy's ``manual_by_node``), which no endpoint can request."""
    return "system_default" if policy in ("unknown", "manual_by_node") else policy


def to_rclpy(profile: QosProfile):
    """An ``rclpy.qos.QoSProfile`` equal to ``profile``; unknown policies become system defaults
    (history: keep_last, depth at least 1)."""
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)

    def duration(ns: int):
        return Duration(nanoseconds=min(ns, INFINITE_NS))

    history = profile.history if profile.history in ("keep_last", "keep_all", "system_default") else "keep_last"
    return QoSProfile(
        history=HistoryPolicy.get_from_short_key(history),
        depth=max(profile.depth, 1),
        reliability=ReliabilityPolicy.get_from_short_key(_settable(profile.reliability)),
        durability=DurabilityPolicy.get_from_short_key(_settable(profile.durability)),
        deadline=duration(profile.deadline_ns),
        lifespan=duration(profile.lifespan_ns),
        liveliness=LivelinessPolicy.get_from_short_key(_settable(profile.liveliness)),
        liveliness_lease_duration=duration(profile.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def from_rclpy(qos) -> QosProfile:
    """The rosbag2 record of an ``rclpy.qos.QoSProfile`` (e.g. a publisher's endpoint QoS)."""
    return QosProfile(
        history=qos.history.short_key, depth=int(qos.depth),
        reliability=qos.reliability.short_key, durability=qos.durability.short_key,
        deadline_ns=qos.deadline.nanoseconds, lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=qos.liveliness.short_key,
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )
