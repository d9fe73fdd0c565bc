"""A message decoded with the definition a recording stored, as the installed type of the same name.

What ``play`` publishes for a topic recorded with another definition of its type than the
installed one: never the recorded bytes, which a subscriber of the installed type would misread.
"""
from __future__ import annotations

import array

from rosidl_parser.definition import AbstractNestedType, NamespacedType

from ersfd_rig.recording.installed_types import message_class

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
