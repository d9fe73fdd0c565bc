"""Replaying a recording into ROS 2 with rclpy, as ``ros2 bag play`` does.

One publisher per recorded topic, offering the recorded QoS (rosbag2's
``adapt_offer_to_recorded_offers``), publishing the recorded CDR bytes unchanged
(``publisher.publish(bytes)``), on the timing of :mod:`.playback`. A topic recorded with another
definition of its type than the installed one (a recording made before a message changed) is
decoded with the stored schema and published as the installed type
(:func:`.recorded_types.to_installed`), never as bytes a subscriber would misread: the fields the
recording cannot fill keep their defaults and are listed in ``converted`` (a warning is logged
once per topic). With a clock rate,
``/clock`` (rosgraph_msgs/Clock, best effort, depth 1 like rclcpp's ``ClockQoS``) carries the
bag time so nodes with ``use_sim_time`` follow the recording.

Topics whose type is not installed cannot get an rclpy publisher (it needs the Python type):
they are listed in ``skipped`` with the reason, a warning is logged, and they are not
replayed. ``ersfd-rig info`` still lists them; the reader can decode them from their schema.

With ``paced_by`` consumers (e.g. ``analysis``), the player applies the rig's back-pressure
(:mod:`ersfd_rig.pacing.back_pressure`) to ProbeBlock topics: it waits for each of those consumers to
report on ``probe_progress`` and never publishes a block more than ``window`` blocks ahead of the
slowest, so a consumer starved of CPU loses nothing; the replay then runs late rather than
overflowing its queues. The node must be spun (in another thread) for the reports to arrive.
"""
from __future__ import annotations

from ersfd_msgs.msg import ConsumerProgress
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from ersfd_rig.pacing.back_pressure import DEFAULT_WINDOW_BLOCKS, ConsumerWindow, probe_sequence
from ersfd_rig.recording.installed_types import message_class
from ersfd_rig.recording.message_types import PROBE_TYPE
from ersfd_rig.recording.playback import PlaybackStats, check_options, play_messages
from ersfd_rig.recording.qos import playback_profile
from ersfd_rig.recording.reader import BagReader, RawMessage
from ersfd_rig.recording.timing_priority import TimingPriority

from .qos_profiles import PROGRESS_SUBSCRIPTION_QOS
from .recorded_qos import to_rclpy
from ersfd_rig.recording import rig_namespace

from .recorded_types import to_installed

ACK_TIMEOUT = 10.0
"""Longest wait for reliable subscribers to acknowledge the last messages (s); it returns as soon
as they have, so only a subscriber still working through a deep queue makes it wait long."""


class RosPlayer:
    """Publishers for the recorded topics of ``reader`` on ``node`` (an ``rclpy.node.Node``).

    :param topics: topics to replay (default: all recorded); unknown names raise ValueError.
    :param clock_hz: publish ``/clock`` at this rate (Hz, > 0); None = no clock.
    :param rig: the rig namespace replayed (``rig_a``; "" = none): the clock goes to its
        ``/rig_a/clock`` and the consumers' progress is read on its ``/rig_a/probe_progress``.
    """

    def __init__(self, node, reader: BagReader, topics=None, clock_hz: float | None = None,
                 paced_by=(), window: int = DEFAULT_WINDOW_BLOCKS, stop=None, rig: str = ""):
        self.node = node
        self.reader = reader
        wanted = list(reader.topics) if not topics else list(topics)
        unknown = [t for t in wanted if t not in reader.topics]
        if unknown:
            raise ValueError(f"{reader.path}: topics {', '.join(unknown)} are not in the recording; "
                             f"recorded: {', '.join(sorted(reader.topics))}")
        check_options(clock_hz=clock_hz)
        self.skipped: dict[str, str] = {}
        self.converted: dict[str, list[str]] = {}   # topic -> installed fields left at their defaults
        self._converters = {}
        self.publishers = {}
        for name in wanted:
            info = reader.topics[name]
            cls = message_class(info.type)
            if cls is None:
                self.skipped[name] = f"type {info.type or '(no schema)'} is not installed"
                node.get_logger().warning(f"not replaying {name}: {self.skipped[name]}")
                continue
            self.publishers[name] = node.create_publisher(
                cls, name, to_rclpy(playback_profile(info.offered_qos_profiles)))
            if not reader.installed_matches(name):
                self._converters[name] = (reader.decoder(name), cls)
        self.gate = ConsumerWindow(tuple(paced_by), window)
        self._stop = stop
        self._paced_topics = {name for name in self.publishers
                              if reader.topics[name].type == PROBE_TYPE} if self.gate.required else set()
        if self.gate.required:
            node.create_subscription(ConsumerProgress, rig_namespace.topic(rig, "probe_progress"),
                                     lambda m: self.gate.update(m.consumer, m.next_sequence, m.blocks_taken),
                                     PROGRESS_SUBSCRIPTION_QOS)
        self.clock_hz = clock_hz
        self.realtime = False   # whether the last play() ran at real-time priority
        self._clock_type = Clock
        self._clock_publisher = None
        if clock_hz is not None:
            self._clock_publisher = node.create_publisher(
                Clock, rig_namespace.clock_topic(rig), QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def publish(self, message: RawMessage) -> None:
        payload = message.data
        if message.topic in self._converters:
            payload = self._convert(message)
        if message.topic in self._paced_topics:
            sequence = probe_sequence(payload) if isinstance(payload, bytes) else payload.sequence
            self.gate.wait_for(sequence, self._stop)
        self.publishers[message.topic].publish(payload)

    def _convert(self, message: RawMessage):
        """The recorded message as the installed type (module docstring)."""
        decode, cls = self._converters[message.topic]
        msg, left = to_installed(decode(message.data), cls)
        if message.topic not in self.converted:
            self.converted[message.topic] = left
            self.node.get_logger().warning(
                f"replaying {message.topic} as the installed {self.reader.topics[message.topic].type}, which "
                f"differs from the recorded definition; left at defaults: {', '.join(left) or 'none'}")
        return msg

    def publish_clock(self, bag_time_ns: int) -> None:
        msg = self._clock_type()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_time_ns, 10**9)
        self._clock_publisher.publish(msg)

    def play(self, rate: float = 1.0, start_offset: float = 0.0, loop: bool = False,
             should_stop=lambda: False, ack_timeout: float = ACK_TIMEOUT) -> PlaybackStats:
        """Replay (blocking) until the end, or forever with ``loop``, or until ``should_stop()``.

        The release loop runs at real-time priority where the OS permits
        (:class:`~ersfd_rig.recording.timing_priority.TimingPriority`; ``self.realtime`` says
        whether it did), so a loaded machine does not make it late.

        Then wait up to ``ack_timeout`` s for reliable subscribers to acknowledge the last
        messages (``ros2 bag play --wait-for-all-acked``), so leaving does not cut them off.
        """
        topics = list(self.publishers)
        with TimingPriority() as priority:
            self.realtime = priority.realtime
            stats = play_messages(
                lambda: self.reader.messages(topics=topics), self.publish, rate=rate,
                start_offset=start_offset, loop=loop,
                clock=self.publish_clock if self._clock_publisher is not None else None,
                clock_period=1.0 / self.clock_hz if self.clock_hz else 0.025, should_stop=should_stop)
        for publisher in self.publishers.values() if self.node.context.ok() else ():
            publisher.wait_for_all_acked(Duration(nanoseconds=int(ack_timeout * 1e9)))
        return stats
