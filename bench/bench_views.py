"""Per-block cost of the run views pipeline (RunUpSession + RunUpViews), and against an older package.

``analyze_recording`` (theory curve off: it is a one-off, not per block) runs on a recording, with
and without the .rrd, with the working tree and, given ``--before REV``, with the ersfd_rig
package as it was at REV (BEFORE is the commit before the views' speed-up; a package that old
cannot decode recordings made since, whose BearingForces carry the ring's fields as arrays, so
it needs a recording of its own time). Each case runs in its own process, ``--repeat`` times; the fastest run
counts (the machine is shared). Printed per case: ms per probe block, and the real-time factor
that cost allows at 50 blocks per simulated second (20 ms blocks), i.e. 20 ms / cost. The MCAP
read + decode alone (no session) is printed too: it is in every figure, and the live node does
not pay it (it gets its messages from DDS).

Make a recording first (about 1 min):

    source scripts/env.sh
    ROS_DOMAIN_ID=91 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python -m ersfd_rig.cli run-up \\
        --from 112 --to 134 --rate 1 --output /tmp/views_rec --no-views --no-report
    python bench/bench_views.py /tmp/views_rec/run_up_*/recording

``--smoke`` (no recording argument) checks that the bench runs: the first SMOKE_BLOCKS probe
blocks of the committed sample recording, copied with the recording core, one run per case;
its figures are not the README's.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "ersfd_rig" / "ersfd_rig"
PACKAGE_PATH = "src/ersfd_rig/ersfd_rig"
BEFORE = "85cf627"          # the last commit with the per-block logging and double order tracking
BLOCK_SECONDS = 0.02        # 50 blocks per simulated second
SMOKE_SAMPLE = REPO / "recordings" / "table1_sfd_run_up.mcap"
SMOKE_BLOCKS = 250          # probe blocks of the sample in the --smoke recording (5 s simulated)


def package_at(rev: str, root: Path) -> Path:
    """The ersfd_rig package as it was at ``rev``, extracted under ``root``; its sys.path entry."""
    root.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", rev, PACKAGE_PATH], cwd=REPO, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(root)], input=archive, check=True)
    return root / Path(PACKAGE_PATH).parent


def smoke_recording(sample: Path, blocks: int, path: Path) -> str:
    """The first ``blocks`` probe blocks of ``sample`` and every message logged up to the last of
    them, with the sample's topics and rig parameters (custom_data), as a new .mcap at ``path``."""
    sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
    from ersfd_rig.recording import BagReader, BagWriter, MessageDefinition, TopicMetadata
    from ersfd_rig.recording.message_types import PROBE_TYPE

    reader = BagReader(sample)
    metadata = reader.files[0].rosbag2_metadata
    bag = BagWriter(path, custom_data=dict(metadata.custom_data) if metadata else {})
    for info in reader.topics.values():
        bag.create_topic(TopicMetadata(info.name, info.type),
                         MessageDefinition(info.type, info.schema_encoding, info.schema_text))
    for m in reader.messages():
        if m.type == PROBE_TYPE:
            if blocks == 0:
                break
            blocks -= 1
        bag.write(m.topic, m.data, m.log_time, m.publish_time)
    bag.close()
    return str(path)


def _analyze(recording: str, rrd):
    """The package's offline analysis with views: this tree's entry point, or, in a package from
    before the pipeline moved into analysis/, ``ersfd_rig.offline.analyze_recording``."""
    try:
        from ersfd_rig.commands.analyze import analyze_with_views
    except ImportError:
        from ersfd_rig.offline import analyze_recording as analyze_with_views
    return analyze_with_views(recording, rrd=rrd or False, theory=False)


def child(recording: str, rrd: str | None, repeat: int, decode_only: bool) -> None:
    """Run in the measuring process: print JSON {seconds: [...], blocks: n}."""
    PROBE_TYPE = "ersfd_msgs/msg/ProbeBlock"   # literal: the package at --before may not name it

    times, blocks = [], 0
    for _ in range(repeat):
        if decode_only:
            from ersfd_rig.recording import BagReader
            try:
                from ersfd_rig.analysis.samples import ForceSample, ProbeBlockData
            except ImportError:   # a package from before the samples moved into analysis/
                from ersfd_rig.views.samples import ForceSample, ProbeBlockData

            reader = BagReader(recording)
            probe = next(t.name for t in reader.topics.values() if t.type == PROBE_TYPE)
            t0 = time.perf_counter()
            blocks = 0
            for raw, msg in reader.decoded(list(reader.topics)):
                if raw.topic == probe:
                    ProbeBlockData.from_message(msg)
                    blocks += 1
                elif hasattr(msg, "support_force_x"):
                    ForceSample.from_message(msg)     # a block's samples
            times.append(time.perf_counter() - t0)
            continue
        t0 = time.perf_counter()
        analysis = _analyze(recording, rrd)
        times.append(time.perf_counter() - t0)
        blocks = analysis.session.analyzer.blocks_received
        assert analysis.session.first_block is not None
    print(json.dumps({"seconds": times, "blocks": blocks, "module": __import__("ersfd_rig").__file__}))


def measure(path_entry: Path, recording: str, rrd: Path | None, repeat: int, decode_only: bool = False) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(path_entry), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, __file__, "--child", recording, "--repeat", str(repeat)]
    if rrd is not None:
        cmd += ["--rrd", str(rrd)]
    if decode_only:
        cmd.append("--decode-only")
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    result = json.loads(out.strip().splitlines()[-1])
    if not Path(result["module"]).resolve().is_relative_to(path_entry.resolve()):
        raise RuntimeError(f"the measuring process imported {result['module']}, not the tree under {path_entry}")
    return result


def _row(label: str, result: dict, decode_ms: float | None = None) -> str:
    ms = 1e3 * min(result["seconds"]) / result["blocks"]
    line = f"  {label:34s} {ms:7.3f} ms/block   real-time factor {1e3 * BLOCK_SECONDS / ms:6.1f}"
    if decode_ms is not None:
        views = ms - decode_ms
        line += f"   without read+decode {views:6.3f} ms/block (x{1e3 * BLOCK_SECONDS / views:6.1f})"
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("recording", nargs="?", help="a rig recording (bag directory or .mcap)")
    parser.add_argument("--smoke", action="store_true",
                        help="check that the bench runs: a short cut of the committed sample, one run per case")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest counts")
    parser.add_argument("--before", help=f"git revision of an older package to compare (e.g. {BEFORE}, "
                                         "the one before the views' speed-up, with a recording it can read)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--rrd", help=argparse.SUPPRESS)
    parser.add_argument("--decode-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.smoke:
        args.repeat = 1
    elif args.recording is None:
        parser.error("recording: required without --smoke (see the module docstring to make one)")
    if args.repeat < 1:
        parser.error(f"--repeat: must be >= 1, got {args.repeat}")
    if args.child:
        child(args.recording, args.rrd, args.repeat, args.decode_only)
        return
    if not args.smoke and not Path(args.recording).exists():
        parser.error(f"recording: {args.recording} does not exist (see the module docstring to make one)")
    with tempfile.TemporaryDirectory(prefix="bench_views_") as tmp:
        tmp = Path(tmp)
        if args.smoke:
            args.recording = smoke_recording(SMOKE_SAMPLE, SMOKE_BLOCKS, tmp / "smoke.mcap")
        before = package_at(args.before, tmp / "before") if args.before else None
        after = REPO / "src" / "ersfd_rig"
        decode = measure(after, args.recording, None, args.repeat, decode_only=True)
        decode_ms = 1e3 * min(decode["seconds"]) / decode["blocks"]
        print(f"recording {args.recording}: {decode['blocks']} probe blocks; best of {args.repeat} runs per case")
        print(_row("MCAP read + decode only", decode))
        for label, rrd in (("without .rrd", None), ("with .rrd", tmp / "views.rrd")):
            if before is not None:
                print(_row(f"before ({args.before}), {label}", measure(before, args.recording, rrd, args.repeat),
                           decode_ms))
            print(_row(f"working tree, {label}", measure(after, args.recording, rrd, args.repeat), decode_ms))


if __name__ == "__main__":
    main()
