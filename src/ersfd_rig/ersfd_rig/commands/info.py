"""``ersfd-rig info FILE``: what a recording holds, like ``ros2 bag info``."""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "info", help="list a recording's topics, types, counts, duration and compression",
        description="Summarize an MCAP recording (a .mcap file or a rosbag2 bag directory), "
                    "ours or rosbag2's, whole or cut short.")
    parser.add_argument("path", metavar="FILE", help=".mcap file or rosbag2 bag directory")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    # lazy: the recording core loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording.errors import RecordingError
    from ersfd_rig.recording.info import BagInfo
    from ersfd_rig.recording.reader import BagReader

    try:
        return BagInfo.of(BagReader(args.path))
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc
