"""``ersfd-rig info FILE``: what a recording holds, like ``ros2 bag info``."""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag, add_namespace_option


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "info", help="list a recording's topics, types, counts, duration and compression",
        description="Summarize an MCAP recording (a .mcap file or a rosbag2 bag directory), "
                    "ours or rosbag2's, whole or cut short.")
    parser.add_argument("path", metavar="FILE", help=".mcap file or rosbag2 bag directory")
    add_namespace_option(parser, "list only the topics of the rig in this namespace (a recording of several rigs); "
                                 "the rigs found are listed either way")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    # lazy: the recording core loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording.errors import RecordingError
    from ersfd_rig.recording.info import BagInfo
    from ersfd_rig.recording.reader import BagReader
    from ersfd_rig.recording.rig_namespace import recorded_rig

    try:
        reader = BagReader(args.path)
        rig = None if args.namespace is None else recorded_rig(reader, args.namespace)
        return BagInfo.of(reader, rig)
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc
