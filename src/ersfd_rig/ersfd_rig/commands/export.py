"""``ersfd-rig export RECORDING --format csv|tdms|hdf5|mat|uff58 --output FILE [--units si|volts] [--json]``.

The recording's probe channels (m, or the probes' volts), a keyphasor pulse channel and the speed,
for people who work in MATLAB or LabVIEW; a channel map beside the file imports it again
(:mod:`ersfd_rig.daq.exporter`).
"""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag, add_namespace_option, progress_bar
from ersfd_rig.daq.formats import EXPORT_FORMATS, EXPORT_UNITS


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "export", help="export a recording's probe channels, keyphasor and speed to csv/tdms/hdf5/mat/uff58",
        description="Write a recording's probe blocks as a DAQ file (one channel per probe, Time, Keyphasor, "
                    "Speed) and FILE.map.yaml, the channel map that imports it again.")
    parser.add_argument("path", metavar="RECORDING", help=".mcap file or rosbag2 bag directory")
    parser.add_argument("--format", required=True, choices=EXPORT_FORMATS, help="output format")
    parser.add_argument("--output", "-o", required=True, metavar="FILE", help="output file")
    parser.add_argument("--units", choices=EXPORT_UNITS, default="si",
                        help="probe channels as displacement in m (si, default) or probe voltage in V (volts)")
    add_namespace_option(parser, "the rig to export from a recording of several (its topics under /NAME/); "
                                 "default: the recording's only probe topic")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    # lazy: the writers load h5py, npTDMS and pyuff, the reader mcap (commands' --help stays fast)
    from ersfd_rig.daq.exporter import export_recording
    from ersfd_rig.recording.errors import RecordingError

    try:
        with progress_bar("export", quiet=args.json) as progress:
            return export_recording(args.path, args.format, args.output, units=args.units, progress=progress,
                                    namespace=args.namespace)
    except (RecordingError, OSError) as exc:
        raise CommandError(str(exc)) from exc
