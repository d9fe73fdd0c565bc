"""Recording and replay throughput on the main job's own messages, printed.

The payloads are the real ones: by default the bench first runs the main job itself, the default
run-up (0.5 -> 1.5 w1 at 1 rad/s^2, views off) as fast as the node set goes
(``--real-time-factor max``), recorded, and uses every message of that recording: ProbeBlocks of
distinct noisy samples in the lengths the simulator gives them at that pace (up to 1 s of 6
channels at 10 kHz), BearingForces, RigState, /clock, curves and curve updates, diagnostics. So
the message mix and the compression are the main job's, not those of one repeated payload.
``--sample FILE`` takes another recording instead (e.g. ``recordings/table1_ersfd_run_up.mcap``,
recorded at 9x in 20 ms blocks).

1. Writer core alone (no ROS): the sample's messages written again, in its order, as many
   passes as make ``--passes``: messages/s, MB/s, compression ratio, and the probe data per
   wall second as a real-time factor of the main job (simulated seconds of the blocks written).
2. The recorder node in its own process, fed by ``ersfd-rig play`` of the sample at
   increasing ``--rate`` (rate R offers R times the sample's own pace): probe blocks lost (gaps
   in the recorded ProbeBlock sequences), factor offered. The last line replays as fast as
   possible with ``--paced-by recorder`` (the rig's back-pressure: the player waits for the
   recorder's progress), which loses nothing by construction.
3. Replay as fast as possible (``play --rate 1e6``) of the sample.

The load average of the machine is printed beside each section (the machine may be shared).

    source scripts/env.sh && python bench/bench_recording.py [--passes 5] [--rates 1 2 5] [--sample FILE] [--smoke]

``--smoke`` checks that the bench runs: the committed sample recording (SMOKE_SAMPLE), one pass,
only the recorder paced by the player; its figures are not the README's. A failed play ends the
bench with exit code 1.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "ersfd_rig"))
sys.path.insert(0, str(REPO / "tests"))
import conftest  # noqa: E402,F401  (claims a ROS domain as the tests do)

from ersfd_rig.recording.message_types import PROBE_TYPE  # noqa: E402
SMOKE_SAMPLE = REPO / "recordings" / "table1_sfd_run_up.mcap"


def load() -> str:
    return f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"


def env() -> dict:
    """The node processes' environment (this ersfd_rig on PYTHONPATH, their DDS transports)."""
    from ersfd_rig.ros.launcher import child_environment

    return child_environment()


def record_sample(tmp: Path) -> Path:
    """A recording of the main job at its fastest: the default run-up at max pace, views off."""
    from ersfd_rig.commands.run_up import RunUpOptions, execute

    report = execute(RunUpOptions(real_time_factor=0.0, output=str(tmp / "sample"), record=True, views=False,
                                  report=False))
    if not report.success or not report.recording_paths:
        raise SystemExit(f"the sample run-up failed: {report.message} (logs in {report.output_dir})")
    print(f"sample: the default run-up at max pace ({report.pace['achieved']:.1f}x achieved), recorded; {load()}")
    return Path(report.recording_paths[0])


def describe(sample: Path) -> float:
    """Print the sample's message mix; return the simulated seconds its probe blocks span."""
    from collections import Counter

    from ersfd_rig.recording import BagReader

    reader = BagReader(sample)
    topics = [t.name for t in reader.topics.values() if t.type == PROBE_TYPE]
    counts, lengths, simulated = Counter(), Counter(), 0.0
    for raw in reader.messages():
        counts[raw.topic] += 1
    for _, msg in reader.decoded(topics):
        lengths[msg.samples_per_channel / msg.sample_rate] += 1
        simulated += msg.samples_per_channel / msg.sample_rate
    mix = ", ".join(f"{topic} {n}" for topic, n in counts.most_common())
    blocks = ", ".join(f"{n} x {1e3 * s:.0f} ms" for s, n in sorted(lengths.items(), key=lambda kv: -kv[1])[:4])
    print(f"  {sum(counts.values())} messages: {mix}")
    print(f"  probe blocks: {blocks}{' ...' if len(lengths) > 4 else ''}; {simulated:.1f} s simulated")
    return simulated


def writer_core(sample: Path, simulated: float, tmp: Path, passes: int) -> None:
    from ersfd_rig.recording import BagReader, BagWriter, MessageDefinition, TopicMetadata

    reader = BagReader(sample)
    messages = list(reader.messages())
    path = tmp / "core.mcap"
    bag = BagWriter(path)
    wanted = set()
    for info in reader.topics.values():   # the stored schema: every topic, installed type or not
        bag.create_topic(TopicMetadata(info.name, info.type),
                         MessageDefinition(info.type, info.schema_encoding, info.schema_text))
        wanted.add(info.name)
    span = messages[-1].log_time - messages[0].log_time + 1
    count = size = probes = 0
    t0 = time.perf_counter()
    for k in range(passes):
        for m in messages:
            if m.topic not in wanted:
                continue
            bag.write(m.topic, m.data, m.log_time + k * span, m.publish_time + k * span)
            count += 1
            size += len(m.data)
            probes += m.type == PROBE_TYPE
    bag.close()
    dt = time.perf_counter() - t0
    ratio = size / path.stat().st_size
    print(f"  {count} messages ({probes} probe blocks, {size / 1e6:.1f} MB) in {dt:.2f} s: {count / dt:8.0f} msg/s, "
          f"{size / dt / 1e6:6.1f} MB/s, compression {ratio:.2f}:1; probe blocks {probes / dt:.0f}/s = "
          f"{passes * simulated / dt:.0f}x real time of the main job")


def probe_sequences(path: Path) -> list[int]:
    from ersfd_rig.pacing.back_pressure import probe_sequence
    from ersfd_rig.recording import BagReader

    reader = BagReader(path)
    topics = [t.name for t in reader.topics.values() if t.type == PROBE_TYPE]
    return sorted(probe_sequence(m.data) for m in reader.messages(topics))


def record_replay(sample: Path, simulated: float, tmp: Path, rate: float, paced: bool = False) -> None:
    output = tmp / f"rec_{rate:g}{'_paced' if paced else ''}.mcap"
    recorder = subprocess.Popen([sys.executable, "-m", "ersfd_rig.nodes.recorder", "--ros-args",
                                 "-p", f"output:={output}"],
                                env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)   # the recorder up before the player's topics appear
    play = [sys.executable, "-m", "ersfd_rig.cli", "play", str(sample), "--rate", f"{rate:g}", "--delay", "3",
            "--json"] + (["--paced-by", "recorder"] if paced else [])
    played = subprocess.run(play, env=env(), capture_output=True, text=True, timeout=600)
    recorder.send_signal(signal.SIGINT)
    recorder.communicate(timeout=120)
    if played.returncode != 0:
        raise SystemExit(f"  play failed: {played.stderr.strip()[-300:]}")
    result = json.loads(played.stdout)
    wall = result["wall_time_s"]
    sent = probe_sequences(sample)
    got = probe_sequences(output)
    lost = len(set(sent) - set(got))
    label = "as fast as the recorder allows (--paced-by recorder)" if paced else f"--rate {rate:g}"
    print(f"  {label:52s}: {lost:5d} of {len(sent)} probe blocks lost; {simulated / wall:6.0f}x real "
          f"time offered ({result['published'] / wall:6.0f} msg/s); {load()}", flush=True)


def replay(path: Path) -> None:
    result = subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "play", str(path), "--rate", "1e6", "--json"],
                            env=env(), capture_output=True, text=True, timeout=300)
    played = json.loads(result.stdout)
    print(f"  {played['published']} messages in {played['wall_time_s']:.3f} s = "
          f"{played['published'] / played['wall_time_s']:.0f} msg/s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=5, help="passes over the sample for the writer core (default 5)")
    ap.add_argument("--rates", type=float, nargs="+", default=[1, 2, 5], help="play rates (default 1 2 5)")
    ap.add_argument("--sample", type=Path, help="recording to use (default: record the main job at max pace first)")
    ap.add_argument("--smoke", action="store_true", help="check that the bench runs: the committed sample, one pass, "
                                                         "the paced recorder only")
    opts = ap.parse_args()
    if opts.smoke:
        opts.sample, opts.passes, opts.rates = opts.sample or SMOKE_SAMPLE, 1, []
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        sample = opts.sample or record_sample(tmp)
        simulated = describe(sample)
        print(f"writer core (zstd, 1 MiB chunks, fsync per chunk), the sample's messages x {opts.passes}; {load()}:")
        writer_core(sample, simulated, tmp, opts.passes)
        print(f"recorder node fed by `ersfd-rig play` of the sample (loopback DDS, ROS_DOMAIN_ID="
              f"{os.environ['ROS_DOMAIN_ID']}):")
        for rate in opts.rates:
            record_replay(sample, simulated, tmp, rate)
        record_replay(sample, simulated, tmp, 1e6, paced=True)
        print(f"replay of the sample at full speed; {load()}:")
        replay(sample)


if __name__ == "__main__":
    main()
