"""The QoS profiles of the rig's topics (docs/design.md, Topics)."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

PROBE_QUEUE_DEPTH = 1000
"""messages: keep_last depth of the probe and bearing-force topics, writer and readers."""

PROBE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PROBE_QUEUE_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
"""Probe blocks and bearing forces: reliable with a deep queue, so a busy subscriber rides out
scheduling hiccups; a sustained overload shows as gaps in ProbeBlock.sequence."""

STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE)
"""Rig state and /clock-rate topics."""

LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The latest value is kept for late joiners (the curve, the speed set-point)."""

EVENT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Events (fault_events): the last 100 kept for late joiners, so a recorder has every one."""

SETPOINT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Speed set-points: the publishers' (the ramp controller, the fleet) and the subscriber's that needs
every one, not only the latest (the analysis node: its curve starts at the RAMP one). The writer
keeps the last 100 for a reader that matches late: under load a new subscription can match the
controller's publisher a second after the ramp began, and at max pace a ramp lasts a tenth of a
wall second, so with the writer's depth 1 the reader got only the DWELL set-point that followed
and never started the curve. With the reader's depth 1, a node busy with a backlog of probe
blocks could likewise find only the DWELL one. The simulator reads with LATCHED_QOS: only the
latest set-point matters to it."""

PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""``probe_progress`` as a consumer publishes it: its latest report, also for a producer that starts later."""

PROGRESS_SUBSCRIPTION_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                                       reliability=ReliabilityPolicy.RELIABLE,
                                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""``probe_progress`` as a producer takes it. The topic has no key, so a reader's keep_last depth
holds the newest reports of all consumers together: with depth 1 the analysis node's report
could overwrite the recorder's before the simulator took it, and the simulator would wait for
ever for a recorder that had long caught up."""
