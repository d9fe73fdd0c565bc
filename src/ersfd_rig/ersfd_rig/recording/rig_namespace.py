"""A rig's ROS namespace: the rule a name follows, the names under it, the rigs of a recording.

Every topic, service and action of a rig is relative (docs/design.md), so a rig launched in the
namespace ``rig_a`` (``--ros-args -r __ns:=/rig_a``) has ``/rig_a/probes``, ``/rig_a/run_up``,
``/rig_a/simulator/get_parameters`` and so on. Three names stay absolute:

- ``/diagnostics``: the one topic monitoring tools read, for every rig of a fleet. Each status
  then names its rig, ``rig_a/analysis`` (REP-107 / diagnostic_aggregator habit: a path whose
  first part is the machine), and carries the rig's own ``hardware_id`` (``ersfd_rig/rig_a``).
- ``/rosout``: rcl's; a namespaced node's logger is ``rig_a.ramp_controller``.
- ``/clock``: remapped per rig to ``/rig_a/clock`` (``-r /clock:=/rig_a/clock``). Each rig's
  simulator paces itself (its own real-time factor, its own back-pressure window), so the rigs
  of one graph are at different simulated times; one shared /clock would make every sim-time
  node follow whichever simulator published last, and timers would jump back and forth.

The default, no namespace (``""``), keeps every name as it was: ``/probes``, status ``analysis``,
hardware_id ``ersfd_rig``.
"""
from __future__ import annotations

import re

from .errors import RecordingError
from .message_types import PROBE_TYPE

DIAGNOSTICS_TOPIC = "/diagnostics"
"""The one absolute topic every rig publishes its statuses on (REP-107)."""
HARDWARE_ID = "ersfd_rig"
"""diagnostic_msgs hardware_id of a rig without a namespace; a namespaced rig's is ``ersfd_rig/NAME``."""
NAME_RULE = ("tokens of letters, digits and '_' separated by '/', each not starting with a digit, "
             "no '__', no empty token, no '~' or '{}' substitutions")
"""The ROS 2 name rule (rcl's rmw_validate_namespace / design article "Topic and Service names")
a rig's namespace must follow, as an error states it."""
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
MAX_LENGTH = 200
"""characters of a namespace (rmw's limit is 255 for a fully qualified name: room for topics)."""


def check_namespace(name: str, parameter: str = "namespace") -> str:
    """``name`` without its leading '/' ("" = no namespace); ValueError naming ``parameter``,
    the value and :data:`NAME_RULE` if it is not a valid ROS namespace."""
    text = str(name or "")
    bare = text[1:] if text.startswith("/") else text
    if not bare:
        return ""
    tokens = bare.split("/")
    bad = (len(bare) > MAX_LENGTH or "__" in bare
           or any(not _TOKEN.match(t) for t in tokens))
    if bad:
        raise ValueError(f"{parameter} = {text!r} is not a valid ROS namespace: {NAME_RULE}, "
                         f"at most {MAX_LENGTH} characters")
    return bare


def node_namespace(namespace: str) -> str:
    """The namespace as rclpy's ``Node.get_namespace()`` gives it: ``/NAME``, or ``/``."""
    return "/" + namespace if namespace else "/"


def from_node_namespace(ns: str) -> str:
    """:func:`check_namespace`'s form of rclpy's ``/NAME`` (or ``/``)."""
    return ns.strip("/")


def topic(namespace: str, name: str) -> str:
    """The absolute name of the rig's relative ``name``: ``/NAME/probes`` or ``/probes``."""
    return f"/{namespace}/{name}" if namespace else f"/{name}"


def clock_topic(namespace: str) -> str:
    """The rig's simulated clock topic: ``/clock`` without a namespace, else ``/NAME/clock``."""
    return topic(namespace, "clock")


def ros_arguments(namespace: str) -> list[str]:
    """``--ros-args`` tokens that put a node in the rig's namespace, its /clock with it."""
    if not namespace:
        return []
    return ["-r", f"__ns:={node_namespace(namespace)}", "-r", f"/clock:={clock_topic(namespace)}"]


def status_name(namespace: str, name: str) -> str:
    """A /diagnostics status name of the rig: ``NAME/analysis`` or ``analysis``."""
    return f"{namespace}/{name}" if namespace else name


def hardware_id(namespace: str) -> str:
    """The rig's diagnostic hardware_id: ``ersfd_rig`` or ``ersfd_rig/NAME``."""
    return f"{HARDWARE_ID}/{namespace}" if namespace else HARDWARE_ID


def logger_name(namespace: str, node: str) -> str:
    """The rcl logger name (as on /rosout) of the rig's ``node``: ``NAME.node`` or ``node``."""
    return ".".join((*namespace.split("/"), node)) if namespace else node


def in_namespace(namespace: str, topic_name: str) -> bool:
    """True if the absolute ``topic_name`` belongs to the rig (anything, without a namespace)."""
    return not namespace or topic_name.startswith(f"/{namespace}/")


def relative(namespace: str, topic_name: str) -> str:
    """``topic_name`` relative to the rig's namespace: ``/rig_a/probes`` -> ``probes``."""
    prefix = f"/{namespace}/" if namespace else "/"
    return topic_name[len(prefix):] if topic_name.startswith(prefix) else topic_name


def rig_of(topic_name: str) -> str:
    """The rig namespace a rig topic sits in, its parent path: ``/rig_a/probes`` -> ``rig_a``,
    ``/probes`` -> ``""``."""
    return topic_name.rpartition("/")[0].strip("/")


def namespaces_of(topic_names) -> list[str]:
    """The rig namespaces (sorted, "" for none) of ``topic_names`` (e.g. a recording's ProbeBlock
    topics), by :func:`rig_of`."""
    return sorted({rig_of(name) for name in topic_names})


def choose_namespace(available: list[str], wanted: str | None, what: str) -> str:
    """The one rig of ``what`` (e.g. a recording's path) to use: ``wanted`` (checked) if given and
    present; else the only one. ValueError naming the namespaces present when there are several
    and none was chosen, or when the chosen one is absent."""
    if wanted is not None:
        ns = check_namespace(wanted)
        if ns not in available:
            raise ValueError(f"--namespace {wanted!r}: {what} holds no rig under {node_namespace(ns)}; "
                             f"rig namespaces in it: {listing(available)}")
        return ns
    if len(available) > 1:
        raise ValueError(f"{what} holds {len(available)} rigs ({listing(available)}): "
                         f"choose one with --namespace NAME")
    return available[0] if available else ""


def listing(available: list[str]) -> str:
    """``a, b``, with the rig without a namespace as ``/``."""
    return ", ".join(ns or "/" for ns in available) or "none"


def recorded_rigs(reader) -> list[str]:
    """The rig namespaces of a recording (a BagReader): those of its ProbeBlock topics."""
    return namespaces_of(t.name for t in reader.topics.values() if t.type == PROBE_TYPE)


def recorded_rig(reader, namespace: str | None = None) -> str:
    """The rig of the recording ``reader`` to use: ``namespace`` if given (it must hold
    ProbeBlocks), else the only rig; RecordingError naming the rigs present when there are several
    and none was chosen. A recording without ProbeBlocks and no ``namespace``: "" (the root)."""
    available = recorded_rigs(reader)
    if not available and namespace is None:
        return ""
    try:
        return choose_namespace(available, namespace, str(reader.path))
    except ValueError as exc:
        raise RecordingError(str(exc)) from None
