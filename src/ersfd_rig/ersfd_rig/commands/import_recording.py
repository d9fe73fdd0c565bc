"""``ersfd-rig import FILE --map MAP.yaml --output DIR [--format F] [--namespace NAME] [--json]``: a DAQ
file as a recording.

Reads a physical rig's run-up (NI TDMS, CSV/TSV, HDF5, MATLAB .mat v5/v7.3, UFF 58, ASAM MDF4)
through the channel map (:mod:`ersfd_rig.daq.channel_map`) and writes a rosbag2 recording
directory that ``info``, ``analyze``, ``report`` and ``play`` read as a rig recording
(:mod:`ersfd_rig.daq.importer`). Defects found (NaN/Inf, saturation) are counted and printed.
"""
from __future__ import annotations

from ersfd_rig.commands.common import CommandError, add_json_flag, add_namespace_option, progress_bar
from ersfd_rig.daq.formats import IMPORT_FORMATS


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "import", help="import a DAQ file (TDMS, CSV, HDF5, MAT, UFF58, MDF4) as a recording",
        description="Convert a measured run-up into a rosbag2 recording directory (metadata.yaml + MCAP) "
                    "with the rig's probe blocks, speed and keyphasor information, using a channel map.")
    parser.add_argument("path", metavar="FILE", help="the DAQ file")
    parser.add_argument("--map", required=True, metavar="MAP.yaml", help="the channel map (YAML)")
    parser.add_argument("--output", "-o", required=True, metavar="DIR", help="recording directory to create")
    parser.add_argument("--format", choices=IMPORT_FORMATS, default=None, help="file format (default: from the extension)")
    parser.add_argument("--compression", choices=("none", "zstd", "lz4"), default="none",
                        help="MCAP chunk compression (default none, rosbag2's default: measured probe samples "
                             "shrink by about 7 %% with zstd, for 1.5x the CPU)")
    add_namespace_option(parser, "write the rig's topics under /NAME/ (/NAME/probes, ...), as a rig run with "
                                 "run-up --namespace NAME records them, so recordings of several machines replay "
                                 "side by side (play --namespace NAME) (default: none, /probes)")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def run(args):
    # lazy: the readers load scipy, h5py, npTDMS, pyuff and asammdf (commands' --help stays fast)
    from ersfd_rig.daq.channel_map import load_map
    from ersfd_rig.daq.importer import import_recording
    from ersfd_rig.recording.errors import RecordingError

    channel_map = load_map(args.map)
    try:
        with progress_bar("import", quiet=args.json) as progress:
            return import_recording(args.path, channel_map, args.output, args.format,
                                    compression=args.compression, progress=progress,
                                    namespace=args.namespace or "")
    except (RecordingError, OSError) as exc:
        raise CommandError(str(exc)) from exc
