"""``ersfd-rig play FILE``: republish a recording with its timing and QoS, like ``ros2 bag play``."""
from __future__ import annotations

import threading
from dataclasses import dataclass

from ersfd_rig.commands.common import CommandError, add_json_flag, add_namespace_option
from ersfd_rig.pacing.back_pressure import DEFAULT_WINDOW_BLOCKS, check_window
from ersfd_rig.recording.errors import RecordingError
from ersfd_rig.recording.playback import DEFAULT_CLOCK_HZ, PlaybackOptionError, check_options
from ersfd_rig.recording.reader import BagReader
from ersfd_rig.recording import rig_namespace

OPTIONS = {"rate": "rate", "start_offset": "start", "clock_hz": "clock"}
"""playback's option names -> this command's flags."""


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "play", help="replay a recording into ROS 2 (original timing scaled by --rate, recorded QoS)",
        description="Publish the recorded serialized messages on their topics at their recorded "
                    "receive times. Topics whose message type is not installed are listed and skipped; "
                    "topics recorded with an older definition of their type are converted to the "
                    "installed one (the fields it cannot fill are listed).")
    parser.add_argument("path", metavar="FILE", help=".mcap file or rosbag2 bag directory")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor, > 0 (default 1)")
    parser.add_argument("--loop", action="store_true", help="replay again and again until interrupted")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", default=None,
                        help="replay only these topics (default: all)")
    parser.add_argument("--start", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds of the recording (default 0)")
    parser.add_argument("--clock", type=float, nargs="?", const=DEFAULT_CLOCK_HZ, default=None,
                        metavar="HZ", help=f"publish /clock at HZ (default {DEFAULT_CLOCK_HZ:g} Hz) "
                                           "for nodes with use_sim_time")
    parser.add_argument("--paced-by", nargs="+", metavar="CONSUMER", default=(),
                        help="wait for these consumers' progress (probe_progress, e.g. analysis): never more "
                             "than --window probe blocks ahead of the slowest, so none is lost")
    parser.add_argument("--window", type=int, default=DEFAULT_WINDOW_BLOCKS, metavar="N",
                        help=f"probe blocks ahead of the slowest --paced-by consumer (default {DEFAULT_WINDOW_BLOCKS})")
    add_namespace_option(parser, "replay the rig in this namespace (its topics under /NAME/, its clock on "
                                 "/NAME/clock, its consumers' progress on /NAME/probe_progress); needed for a "
                                 "recording of several rigs without --topics")
    parser.add_argument("--delay", type=float, default=0.0, metavar="S",
                        help="wait S seconds after creating publishers, for discovery (default 0)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


@dataclass(frozen=True)
class PlayResult:
    path: str
    published: int
    loops: int
    wall_time_s: float
    replayed_topics: list
    skipped_topics: dict
    converted_topics: dict       # topic -> installed fields left at defaults (recorded with another definition)
    subscribers_at_start: dict   # topic -> subscriptions matched when the replay began
    corrupt_chunks: list         # CorruptChunk.to_dict() of each chunk skipped (its messages not sent)
    waited_s: dict               # --paced-by consumer -> wall s the replay waited for it
    max_lateness_s: float = 0.0  # wall s the latest message went out after its deadline
    realtime_scheduling: bool = False   # the release loop ran at real-time priority (OS permitting)

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    def format_text(self) -> str:
        lines = [f"published {self.published} messages from {self.path} in {self.wall_time_s:.3f} s"
                 f" ({self.loops} loops completed)"]
        lines += [f"skipped {topic}: {reason}" for topic, reason in self.skipped_topics.items()]
        lines += [f"converted {topic} to the installed definition; left at defaults: {', '.join(left) or 'none'}"
                  for topic, left in self.converted_topics.items()]
        lines += [f"skipped corrupt {chunk['description']}" for chunk in self.corrupt_chunks]
        lines += [f"waited {w:.2f} s for consumer {name}" for name, w in self.waited_s.items()]
        lines.append(f"the latest message went out {self.max_lateness_s * 1e3:.1f} ms after its deadline "
                     f"({'real-time' if self.realtime_scheduling else 'default'} scheduling)")
        unheard = sorted(t for t, n in self.subscribers_at_start.items() if n == 0)
        if unheard:
            lines.append(f"no subscriber was matched when the replay began on: {', '.join(unheard)} "
                         "(their first messages reached no one; --delay gives discovery more time)")
        return "\n".join(lines)


def _spin(executor, stop, done) -> None:
    while not (stop.is_set() or done.is_set()) and executor.context.ok():
        executor.spin_once(timeout_sec=0.05)


def check_arguments(args) -> None:
    """The replay's options, checked by playback and the back-pressure window; ``--delay`` here."""
    try:
        check_options(rate=args.rate, start_offset=args.start, clock_hz=args.clock)
    except PlaybackOptionError as exc:
        raise CommandError(f"--{OPTIONS[exc.option]} = {exc.value}; must be {exc.allowed}", exit_code=2) from exc
    try:
        check_window(args.window)
    except ValueError as exc:
        raise CommandError(f"--{exc}", exit_code=2) from exc
    if not args.delay >= 0:
        raise CommandError(f"--delay = {args.delay}; must be >= 0 s", exit_code=2)


def replayed_rig(reader, namespace: str | None, topics: list[str] | None) -> tuple[str, list[str] | None]:
    """(the rig replayed, the topics to replay; None: all). Given ``topics`` are replayed as
    they are, for the rig ``namespace`` if given, else the one recorded rig they all sit in, else
    the root; without them, the rig's topics
    (:func:`~ersfd_rig.recording.rig_namespace.recorded_rig`: a recording of several rigs needs
    ``namespace``), or every topic for a rig without a namespace."""
    if topics:
        if namespace is not None:
            return rig_namespace.recorded_rig(reader, namespace), topics
        theirs = rig_namespace.namespaces_of(topics)
        one = len(theirs) == 1 and theirs[0] in rig_namespace.recorded_rigs(reader)
        return (theirs[0] if one else ""), topics
    rig = rig_namespace.recorded_rig(reader, namespace)
    if not rig:
        return "", None
    return rig, [t for t in reader.topics if rig_namespace.in_namespace(rig, t)]


def run(args):
    check_arguments(args)
    try:
        reader = BagReader(args.path)
        rig, topics = replayed_rig(reader, args.namespace, args.topics)
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc

    # lazy: the ROS side (rclpy, the player's message types) only for a replay
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ersfd_rig.recording.timing_priority import TimingPriority
    from ersfd_rig.ros.lean_node import LeanNode
    from ersfd_rig.ros.player import RosPlayer
    from ersfd_rig.ros.shutdown import ShutdownSignals

    # Real-time priority from before rclpy.init: the middleware's threads inherit it, so none
    # holds a lock the release loop's publish waits for while the load keeps it off the CPU
    # (priority inversion). Restored once the node is gone (a failed start-up exits anyway).
    priority = TimingPriority().__enter__()
    # SIGINT/SIGTERM end the replay as they stop a node: the context stays up so the last
    # messages are delivered.
    signals = ShutdownSignals()
    stop = signals.requested
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = LeanNode("ersfd_rig_player")
    signals.attach(node)
    done = threading.Event()   # set once the replay is over: the spin thread then ends
    spinner = None
    try:
        try:
            player = RosPlayer(node, reader, topics=topics, clock_hz=args.clock,
                               paced_by=args.paced_by, window=args.window, stop=stop, rig=rig)
        except ValueError as exc:
            raise CommandError(str(exc), exit_code=2) from exc
        if args.paced_by:   # the consumers' progress arrives through this node
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            spinner = threading.Thread(target=_spin, args=(executor, stop, done), daemon=True)
            spinner.start()
        stop.wait(args.delay)
        matched = {name: pub.get_subscription_count() for name, pub in player.publishers.items()}
        try:
            stats = player.play(rate=args.rate, start_offset=args.start, loop=args.loop,
                                should_stop=stop.is_set)
        except RecordingError as exc:
            raise CommandError(str(exc)) from exc
    finally:
        done.set()
        if spinner is not None:
            spinner.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
        priority.__exit__()
    return PlayResult(path=str(reader.path), published=stats.published, loops=stats.loops,
                      wall_time_s=stats.wall_time, replayed_topics=sorted(player.publishers),
                      skipped_topics=player.skipped, converted_topics=player.converted,
                      subscribers_at_start=matched,
                      corrupt_chunks=[c.to_dict() for c in reader.corrupt_chunks],
                      waited_s={c.name: round(c.waited, 3) for c in player.gate.consumers.values()},
                      max_lateness_s=stats.max_lateness, realtime_scheduling=priority.realtime)
