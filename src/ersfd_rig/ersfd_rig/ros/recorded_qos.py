"""rosbag2's QoS records (:class:`ersfd_rig.recording.qos.QosProfile`) as rclpy QoS profiles, and back.

The recorder and the Foxglove bridge subscribe with what the publishers offer, and the player
offers what a recording's publishers offered: both ways go through these two functions.
"""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from ersfd_rig.recording.qos import INFINITE_NS, QosProfile as RecordedQos


def _settable(policy: str) -> str:
    """rmw reports ``unknown`` (and Foxy's ``manual_by_node``), which no endpoint can request."""
    return "system_default" if policy in ("unknown", "manual_by_node") else policy


def to_rclpy(profile: RecordedQos) -> QoSProfile:
    """An ``rclpy.qos.QoSProfile`` equal to ``profile``; unknown policies become system defaults
    (history: keep_last, depth at least 1)."""
    def duration(ns: int) -> Duration:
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


def from_rclpy(qos: QoSProfile) -> RecordedQos:
    """The rosbag2 record of an ``rclpy.qos.QoSProfile`` (e.g. a publisher's endpoint QoS)."""
    return RecordedQos(
        history=qos.history.short_key, depth=int(qos.depth),
        reliability=qos.reliability.short_key, durability=qos.durability.short_key,
        deadline_ns=qos.deadline.nanoseconds, lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=qos.liveliness.short_key,
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )
