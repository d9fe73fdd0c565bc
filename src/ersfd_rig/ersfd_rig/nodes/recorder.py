"""The recorder node: rig topics to MCAP in rosbag2's format (like ``ros2 bag record -s mcap``).

Parameters
    ``output`` (str): ``.mcap`` file, or a bag directory (rosbag2 layout, allows splitting);
        default ``recordings/rig_<UTC time>`` (a bag directory).
    ``topics`` (str[]): topics to record; empty (default) = every topic it discovers
        (hidden ``/_...`` topics excluded, as rosbag2 ``-a``); in a namespace (``-r __ns:=/NAME``),
        every topic under ``/NAME/`` only: its own rig's, never another rig's of the same graph
        (the shared ``/diagnostics`` and ``/rosout`` are not its rig's alone and stay out).
    ``max_bagfile_size`` (int, B) / ``max_bagfile_duration`` (float, s): split; 0 = never.
    ``compression`` (str): ``zstd`` (default), ``lz4`` or ``none`` chunk compression.
    ``chunk_size`` (int, B, default 1 MiB), ``chunk_interval`` (float, s, default 1.0):
        a chunk is closed and flushed (and fsync'ed) at this size or age, whichever first.
    ``queue_depth`` (int, default 0 = keep_all): subscription history. rosbag2 uses
        keep_last 10; a Python executor falls behind for moments at kHz rates, and with
        keep_last N the middleware then overwrites unread messages. With keep_all a reliable
        publisher's own history holds them until the recorder takes them: none lost
        (bench/bench_recording.py measures both).
    ``discovery_period`` (float, s, default 0.1): topic polling period (rosbag2's 100 ms).
    ``heap_reserve`` (int, B, default 0): heap taken at start for the blocks in its queue
        (:mod:`ersfd_rig.ros.heap_reserve`; glibc); 0 = the C library's defaults.
    ``custom_data`` (str[]): ``KEY=VALUE`` pairs stored in the bag metadata's ``custom_data``
        (rosbag2 ``--custom-data``); the run-up stores the rig parameters there.

A topic seen before any publisher (only subscribers so far) is subscribed at once, so that its
first messages are recorded, with the QoS guessed for no offers (reliable, volatile); once
publishers appear, it is made again, best effort, if one of them offers only best effort (it
never matches a reliable subscription: the topic would be lost). The volatile durability is kept
(it matches every publisher; a transient-local history would repeat what was recorded). The
recorded offered QoS of such a topic stays empty, as rosbag2's for a topic it subscribed without
publishers.

The first ProbeBlock topic is the one whose progress the recorder reports on ``probe_progress``
(ersfd_msgs/ConsumerProgress, consumer = the node's name), for the simulator's back-pressure: a
block counts as taken once the writer thread has written it (the writer thread reports it).

Each subscription takes the serialized CDR bytes (``raw=True``) and only enqueues them with
``log_time`` = the middleware's receive timestamp and ``publish_time`` = the publisher's
source timestamp, from rclpy's message info, exactly as rosbag2 Jazzy does (with
``use_sim_time``, ``log_time`` is the node's ROS time, also as rosbag2). A writer thread does
the rest (:class:`~ersfd_rig.recording.QueuedBagWriter`). SIGINT/SIGTERM: the node takes
what the middleware already received (until 0.3 s pass without a message), then finalizes.
"""
from __future__ import annotations

import sys
import time
from collections import deque
from dataclasses import replace
from datetime import datetime, timezone
from functools import partial

from ersfd_rig.pacing.back_pressure import probe_sequence
from ersfd_rig.recording.definitions import DefinitionSource
from ersfd_rig.recording.installed_types import message_class
from ersfd_rig.recording.message_types import PROBE_TYPE
from ersfd_rig.recording import rig_namespace
from ersfd_rig.recording.metadata import TopicMetadata
from ersfd_rig.recording.qos import subscription_profile
from ersfd_rig.recording.queued_writer import QueuedBagWriter
from ersfd_rig.recording.writer import DEFAULT_CHUNK_INTERVAL, DEFAULT_CHUNK_SIZE, BagWriter
from ersfd_rig.ros.draining_subscription import create_draining_subscription
from ersfd_rig.ros.heap_reserve import keep_heap
from ersfd_rig.ros.lean_node import LeanNode
from ersfd_rig.ros.node_process import run
from ersfd_rig.ros.progress_reporter import ProgressReporter
from ersfd_rig.ros.recorded_qos import from_rclpy, to_rclpy

SHUTDOWN_QUIET = 0.3
"""s (wall): at shutdown, stop taking messages once none arrived for this long."""
SHUTDOWN_DRAIN_TIMEOUT = 5.0
"""s (wall): at shutdown, never take the middleware's last messages for longer than this."""


def _default_output() -> str:
    return f"recordings/rig_{datetime.now(timezone.utc):%Y_%m_%d-%H_%M_%S}"


def _type_hash(endpoints) -> str:
    """The type hash all publishers agree on, else "" (rosbag2 type_description_hash_for_topic)."""
    hashes = {str(e.topic_type_hash) for e in endpoints if e.topic_type_hash.version > 0}
    return hashes.pop() if len(hashes) == 1 else ""


class Recorder(LeanNode):
    """Subscribes to the rig's topics as they appear and records them; ``close()`` finalizes."""

    def __init__(self, **node_kwargs):
        super().__init__("recorder", **node_kwargs)
        p = self.declare_parameter
        output = p("output", _default_output()).value
        self._wanted = set(p("topics", [""]).value) - {""}
        self._rig = rig_namespace.from_node_namespace(self.get_namespace())
        chunk_interval = float(p("chunk_interval", DEFAULT_CHUNK_INTERVAL).value)
        self._depth = int(p("queue_depth", 0).value)
        if self._depth < 0:
            raise ValueError(f"recorder parameter queue_depth = {self._depth}; must be >= 0 (0 = keep_all)")
        keep_heap(int(p("heap_reserve", 0).value))
        custom_data = {}
        for item in p("custom_data", [""]).value:
            if not item:
                continue
            key, sep, value = item.partition("=")
            if not sep or not key:
                raise ValueError(f"recorder parameter custom_data entry {item[:40]!r}: expected KEY=VALUE")
            custom_data[key] = value
        bag = BagWriter(output, custom_data=custom_data,
                        max_bagfile_size=int(p("max_bagfile_size", 0).value),
                        max_bagfile_duration=float(p("max_bagfile_duration", 0.0).value),
                        compression=str(p("compression", "zstd").value),
                        chunk_size=int(p("chunk_size", DEFAULT_CHUNK_SIZE).value),
                        chunk_interval=chunk_interval)
        self._closed = False
        self.progress = ProgressReporter(self, self.get_name())
        self._unwritten = deque()   # (enqueued count after it, sequence) of probe blocks not yet on disk
        self.writer = QueuedBagWriter(bag, poll_interval=chunk_interval / 4, on_written=self._report_written)
        self._definitions = DefinitionSource()
        self._subscriptions_by_topic = {}
        self._guessed: dict[str, object] = {}   # topic -> QosProfile chosen before any publisher offered
        self._probe_topic = None
        self._warned: set[str] = set()
        self._discovery = self.create_timer(float(p("discovery_period", 0.1).value), self.discover)
        self.get_logger().info(f"recording to {bag.uri} "
                               f"({'topics ' + ', '.join(sorted(self._wanted)) if self._wanted else self._scope()})")
        self.discover()

    def _scope(self) -> str:
        return f"all topics under {self.get_namespace()}/" if self._rig else "all topics"

    @property
    def recorded_topics(self) -> list[str]:
        return sorted(self._subscriptions_by_topic)

    def discover(self) -> None:
        """Subscribe to every wanted topic that has appeared since the last poll."""
        for name, types in self.get_topic_names_and_types():
            if name in self._guessed:
                self._adapt(name, types[0])
            if name in self._subscriptions_by_topic:
                continue
            if self._wanted and name not in self._wanted:
                continue
            if not self._wanted and (name.split("/")[-1].startswith("_")
                                     or not rig_namespace.in_namespace(self._rig, name)):
                continue
            self._subscribe(name, types[0])
        if self._wanted and self._wanted <= set(self._subscriptions_by_topic) and not self._guessed:
            self._discovery.cancel()

    def _subscribe(self, name: str, type_name: str) -> None:
        cls = message_class(type_name)
        if cls is None:
            if name not in self._warned:
                self._warned.add(name)
                self.get_logger().warning(f"not recording {name}: type {type_name} is not installed")
            return
        endpoints = self.get_publishers_info_by_topic(name)
        offers = tuple(from_rclpy(e.qos_profile) for e in endpoints)
        topic = TopicMetadata(name, type_name, "cdr", offers, _type_hash(endpoints))
        self.writer.create_topic(topic, self._definitions.definition(type_name))
        probes = type_name == PROBE_TYPE and self.progress.subscription is None
        if probes:
            self._probe_topic = name
        profile = subscription_profile(offers, self._depth)
        self._create_subscription(name, cls, profile)
        if not offers:
            self._guessed[name] = profile
        self.get_logger().info(f"subscribed to {name} ({type_name})")

    def _create_subscription(self, name: str, cls, profile) -> None:
        probes = name == self._probe_topic
        callback = self._on_probes if probes else partial(self._on_message, name)
        self._subscriptions_by_topic[name] = create_draining_subscription(
            self, cls, name, callback, to_rclpy(profile), raw=True, with_info=True)
        if probes:
            self.progress.subscription = self._subscriptions_by_topic[name]

    def _adapt(self, name: str, type_name: str) -> None:
        """Once publishers of a topic subscribed without offers appear: subscribe again, best
        effort, if the guessed reliable subscription cannot match one of them."""
        offers = tuple(from_rclpy(e.qos_profile) for e in self.get_publishers_info_by_topic(name))
        if not offers:
            return
        guess = self._guessed.pop(name)
        if subscription_profile(offers, self._depth).reliability == guess.reliability:
            return
        self.destroy_subscription(self._subscriptions_by_topic.pop(name))
        self._create_subscription(name, message_class(type_name), replace(guess, reliability="best_effort"))
        self.get_logger().info(f"subscribed to {name} again, best effort: a publisher offers no more")

    def _on_probes(self, data: bytes, info: dict) -> None:
        try:   # noted before it is queued: the writer thread may write it at once
            self._unwritten.append((self.writer.enqueued + 1, probe_sequence(data)))
        except ValueError as exc:
            self.get_logger().warning(f"{self._probe_topic}: {exc}", throttle_duration_sec=5.0)
        self._on_message(self._probe_topic, data, info)

    def _report_written(self, written: int, idle: bool) -> None:
        """In the writer thread, after each message written: progress counts the probe blocks on
        disk, so the back-pressure also bounds the recorder's queue to the disk (and the time its
        shutdown takes to write it); ``idle``: the queue is empty, report now."""
        if self._closed:   # shutting down: no producer waits any more
            return
        while self._unwritten and self._unwritten[0][0] <= written:
            self.progress.taken(self._unwritten.popleft()[1])
        if idle:
            self.progress.flush()

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        if self._use_sim_time():
            log_time = self.get_clock().now().nanoseconds
        else:
            log_time = info.get("received_timestamp") or time.time_ns()
        self.writer.enqueue(topic, data, log_time, info.get("source_timestamp") or log_time)

    def _use_sim_time(self) -> bool:
        return bool(self.get_parameter("use_sim_time").value)

    def drain(self, executor, quiet: float = SHUTDOWN_QUIET, limit: float = SHUTDOWN_DRAIN_TIMEOUT) -> None:
        """Take messages still queued in the middleware: spin until none arrived for ``quiet`` s
        (or ``limit`` s passed)."""
        self._discovery.cancel()
        end = time.monotonic() + limit
        last_count, last_change = self.writer.enqueued, time.monotonic()
        while time.monotonic() < end and time.monotonic() - last_change < quiet:
            executor.spin_once(timeout_sec=quiet / 4)
            if self.writer.enqueued != last_count:
                last_count, last_change = self.writer.enqueued, time.monotonic()

    def close(self):
        """Stop subscribing, write what is queued and finalize the recording; returns its metadata."""
        if self._closed:
            return None
        self._closed = True
        self._discovery.cancel()
        for subscription in self._subscriptions_by_topic.values():
            self.destroy_subscription(subscription)
        metadata = self.writer.close()
        text = (f"recorded {metadata.message_count} messages on {len(metadata.topics)} topics "
                f"to {self.writer.bag.uri}")
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after SIGINT/SIGTERM the context is shut down and /rosout is gone
            print(f"[recorder] {text}", file=sys.stderr, flush=True)
        return metadata


def main(args=None) -> int:
    """Spin the recorder until SIGINT/SIGTERM, take what the middleware still holds, finalize.

    A signal only ends the spin (:class:`~ersfd_rig.ros.shutdown.ShutdownSignals`): the
    context stays up while :meth:`Recorder.drain` takes the messages DDS has received but the
    recorder not yet taken, which a context shut down at once would lose.
    """
    return run(Recorder, args, after_spin=lambda recorder, executor: recorder.drain(executor))


if __name__ == "__main__":
    raise SystemExit(main())
