"""``ersfd-rig recover FILE [-o OUT]``: make a recording cut short (crash, kill -9) whole again."""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "recover", help="rewrite a truncated .mcap with every complete message and a valid summary",
        description="Read a .mcap file up to where it was cut (also inside a chunk) and write every "
                    "complete message to a new, whole file. The source is left untouched.")
    parser.add_argument("path", metavar="FILE", help="the truncated .mcap file")
    parser.add_argument("-o", "--output", metavar="OUT", default=None,
                        help="output .mcap (default: FILE with .recovered.mcap)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    # lazy: the recording core loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording.errors import RecordingError
    from ersfd_rig.recording.recover import recover_file

    try:
        return recover_file(args.path, args.output)
    except RecordingError as exc:
        raise CommandError(str(exc)) from exc
