"""``ersfd-rig export RECORDING --format csv|tdms|hdf5|mat|uff58 --output FILE [--units si|volts] [--json]``.

The recording's probe channels (m, or the probes' volts), a keyphasor pulse channel and the speed,
for people who work in MATLAB or LabVIEW; a channel map beside the file imports it again
(:mod:`ersfd_rig.daq.exporter`).
"""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag


def register(subparsers) -> None:
    from ersfd_rig.daq.exporter import EXPORT_FORMATS, UNITS

    parser = subparsers.add_parser(
        "export", help="export a recording's probe channels, keyphasor and speed to csv/tdms/hdf5/mat/uff58",
        description="Write a recording's probe blocks as a DAQ file (one channel per probe, Time, Keyphasor, "
                    "Speed) and FILE.map.yaml, the channel map that imports it again.")
    parser.add_argument("path", metavar="RECORDING", help=".mcap file or rosbag2 bag directory")
    parser.add_argument("--format", required=True, choices=EXPORT_FORMATS, help="output format")
    parser.add_argument("--output", "-o", required=True, metavar="FILE", help="output file")
    parser.add_argument("--units", choices=UNITS, default="si",
                        help="probe channels as displacement in m (si, default) or probe voltage in V (volts)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    from ersfd_rig.daq.exporter import export_recording
    from ersfd_rig.progress import Progress
    from ersfd_rig.recording import BagReader
    from ersfd_rig.recording.errors import RecordingError
    from ersfd_rig.recording.message_types import PROBE_TYPE

    try:
        total = sum(t.message_count for t in BagReader(args.path).topics.values()
                    if t.type == PROBE_TYPE)
        with Progress("export", total, quiet=args.json) as bar:
            return export_recording(args.path, args.format, args.output, units=args.units, bar=bar)
    except (RecordingError, OSError) as exc:
        raise CommandError(str(exc)) from exc
