"""QoS profiles as rosbag2 (Jazzy, metadata version 9) stores them, without ROS.

A recorded topic keeps the QoS every publisher offered (``offered_qos_profiles``): a YAML
sequence, one mapping per publisher, stored as text in the MCAP channel metadata and inline in
the bag metadata. Version 9 names policies with rmw's short keys (``keep_last``, ``reliable``,
``transient_local``, ``automatic``; ``unknown`` where rmw reports none); versions <= 8 wrote
rmw's enum integers, which :func:`parse_profiles` also reads. Durations are ``{sec, nsec}``;
``RMW_DURATION_INFINITE`` (2**63 - 1 ns) is ``sec: 9223372036, nsec: 854775807``.
"""
from __future__ import annotations

from dataclasses import dataclass

import yaml

from .errors import RecordingError
from .yaml_emitter import dump

INFINITE_NS = 2**63 - 1
"""``RMW_DURATION_INFINITE`` in nanoseconds."""

# rmw enum order (rmw/types.h): index == integer value written by metadata versions <= 8.
HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown",
              "best_available")

# "Infinity" values that Foxy-era RMWs reported; rosbag2 reads them as infinite.
_FOXY_INFINITES = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF),
                   (INFINITE_NS // 10**9, INFINITE_NS % 10**9)}


def _duration_node(nanoseconds: int) -> dict:
    return {"sec": nanoseconds // 10**9, "nsec": nanoseconds % 10**9}


def _duration_ns(node, field: str) -> int:
    try:
        sec, nsec = int(node["sec"]), int(node["nsec"])
    except (KeyError, TypeError, ValueError) as exc:
        raise RecordingError(f"QoS profile field '{field}' must be a mapping with integer sec and nsec, "
                             f"got {node!r}") from exc
    if (sec, nsec) in _FOXY_INFINITES or sec * 10**9 + nsec >= INFINITE_NS:
        return INFINITE_NS
    return sec * 10**9 + nsec


def _policy(value, names: tuple[str, ...], field: str) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < len(names):
        return names[value]
    if isinstance(value, str) and value in names:
        return value
    raise RecordingError(f"QoS profile field '{field}' is {value!r}; allowed: {', '.join(names)} "
                         f"or their rmw integers 0..{len(names) - 1}")


@dataclass(frozen=True)
class QosProfile:
    """One publisher's offered QoS (rmw_qos_profile_t); durations in ns, INFINITE_NS = unspecified."""

    history: str = "unknown"
    depth: int = 0
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def to_node(self) -> dict:
        """The mapping rosbag2 writes for this profile (metadata version 9)."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _duration_node(self.deadline_ns),
            "lifespan": _duration_node(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _duration_node(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_node(cls, node) -> "QosProfile":
        """Read a profile mapping of any metadata version (string or integer policies)."""
        if not isinstance(node, dict):
            raise RecordingError(f"a QoS profile must be a mapping, got {node!r}")
        try:
            return cls(
                history=_policy(node["history"], HISTORY, "history"),
                depth=int(node["depth"]),
                reliability=_policy(node["reliability"], RELIABILITY, "reliability"),
                durability=_policy(node["durability"], DURABILITY, "durability"),
                deadline_ns=_duration_ns(node["deadline"], "deadline"),
                lifespan_ns=_duration_ns(node["lifespan"], "lifespan"),
                liveliness=_policy(node["liveliness"], LIVELINESS, "liveliness"),
                liveliness_lease_duration_ns=_duration_ns(node["liveliness_lease_duration"],
                                                          "liveliness_lease_duration"),
                avoid_ros_namespace_conventions=bool(node["avoid_ros_namespace_conventions"]),
            )
        except KeyError as exc:
            raise RecordingError(f"QoS profile lacks field {exc.args[0]!r}: {node!r}") from exc

    def same_compatibility(self, other: "QosProfile") -> bool:
        """Equal in every policy that affects matching (all but history, depth and lifespan)."""
        return (self.reliability, self.durability, self.deadline_ns, self.liveliness,
                self.liveliness_lease_duration_ns) == (
                other.reliability, other.durability, other.deadline_ns, other.liveliness,
                other.liveliness_lease_duration_ns)


def serialize_profiles(profiles) -> str:
    """``offered_qos_profiles`` channel-metadata text, as ``serialize_rclcpp_qos_vector`` (v9)."""
    return dump([profile.to_node() for profile in profiles])


def parse_profiles(text_or_nodes) -> tuple[QosProfile, ...]:
    """Profiles from channel-metadata text or an inline YAML sequence (any metadata version)."""
    nodes = text_or_nodes
    if isinstance(text_or_nodes, str):
        if not text_or_nodes.strip():
            return ()
        try:
            nodes = yaml.safe_load(text_or_nodes)
        except yaml.YAMLError as exc:
            raise RecordingError(f"offered_qos_profiles is not valid YAML: {exc}") from exc
    if nodes is None:
        return ()
    if not isinstance(nodes, (list, tuple)):
        raise RecordingError(f"offered_qos_profiles must be a YAML sequence, got {nodes!r}")
    return tuple(QosProfile.from_node(node) for node in nodes)


PLAYER_DEPTH = 1000
"""keep_last depth the player offers where the recording does not know the publisher's history."""


def playback_profile(profiles) -> QosProfile:
    """The QoS a player offers for a topic (rosbag2 ``adapt_offer_to_recorded_offers``).

    If every recorded publisher offered effectively the same QoS, offer that; otherwise (or with
    no record) rosbag2's default offer: keep_last 10, reliable, volatile. The history differs
    from rosbag2's fixed keep_last 10: the deepest the recorded publishers had (keep_all if one
    kept all), and keep_last ``PLAYER_DEPTH`` where the record does not say (DDS reports
    history "unknown", as it does for every topic ``ros2 bag record`` sees). Depth 10 holds only
    a few milliseconds of the rig's probe blocks at high pace, so a subscriber starved of CPU for
    a moment would lose blocks it never loses live; ``PLAYER_DEPTH`` is the simulator's own depth
    (README, Figures behind the design).
    """
    default = QosProfile(history="keep_last", depth=10)
    profiles = tuple(profiles)
    if profiles and all(p.same_compatibility(profiles[0]) for p in profiles[1:]):
        first = profiles[0]
        keep_all = any(p.history == "keep_all" for p in profiles)
        known = [p.depth for p in profiles if p.history == "keep_last" and p.depth > 0]
        depth = max(known) if known else PLAYER_DEPTH
        return QosProfile(history="keep_all" if keep_all else "keep_last", depth=0 if keep_all else depth,
                          reliability=first.reliability,
                          durability=first.durability, deadline_ns=first.deadline_ns,
                          lifespan_ns=first.lifespan_ns, liveliness=first.liveliness,
                          liveliness_lease_duration_ns=first.liveliness_lease_duration_ns,
                          avoid_ros_namespace_conventions=first.avoid_ros_namespace_conventions)
    return default


def subscription_profile(offers, depth: int) -> QosProfile:
    """The QoS a recorder requests (rosbag2 ``adapt_request_to_offers``): keep_last ``depth``,
    or keep_all for ``depth`` 0 (a reliable publisher then waits rather than lose messages).

    Reliable only if every publisher offers reliable, transient_local only if every publisher
    offers it, so the subscription matches all publishers. Deadline/liveliness unspecified.
    """
    offers = tuple(offers)
    reliable = bool(offers) and all(o.reliability == "reliable" for o in offers)
    latched = bool(offers) and all(o.durability == "transient_local" for o in offers)
    return QosProfile(history="keep_last" if depth else "keep_all", depth=depth,
                      reliability="reliable" if reliable or not offers else "best_effort",
                      durability="transient_local" if latched else "volatile",
                      liveliness="system_default")
