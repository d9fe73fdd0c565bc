"""Recording and replay throughput on the main job's own messages, printed.

The payloads are the real ones: every message of ``recordings/table1_ersfd_run_up.mcap``, a
recorded run-up of the rig (ProbeBlocks of 6 x 200 distinct noisy samples, BearingForces,
RigState, /clock, curves and curve updates, diagnostics), so the message mix and the
compression are the main job's, not those of one repeated payload.

1. Writer core alone (no ROS): the recording's messages written again, in its order, as many
   passes as make ``--passes`` (each chunk holds distinct payloads: a pass is 3.9 MB compressed,
   several chunks): messages/s, MB/s, compression ratio, and the probe blocks per second as a
   real-time factor of the main job (a block is 20 ms simulated).
2. The recorder node in its own process, fed by ``ersfd-rig play`` of the same recording at
   increasing ``--rate`` (the sample ran at about 9x real time, so rate R is about 9R x real
   time): probe blocks lost (gaps in the recorded ProbeBlock sequences), achieved factor. The
   last line replays as fast as possible with ``--paced-by recorder`` (the rig's back-pressure:
   the player waits for the recorder's progress), which loses nothing by construction.
3. Replay as fast as possible (``play --rate 1e6``) of the sample.

The load average of the machine is printed beside each section (the machine may be shared).

    source scripts/env.sh && python bench/bench_recording.py [--passes 5] [--rates 1 2 5 10]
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

SAMPLE = REPO / "recordings" / "table1_ersfd_run_up.mcap"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO / "src" / "ersfd_rig"), os.environ.get("PYTHONPATH", "")])}
PROBE_TYPE = "ersfd_msgs/msg/ProbeBlock"
BLOCK_S = 0.02   # simulated s per probe block


def load() -> str:
    return f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"


def writer_core(tmp: Path, passes: int) -> None:
    from ersfd_rig.recording import BagReader, BagWriter, MessageDefinition, TopicMetadata

    reader = BagReader(SAMPLE)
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
          f"{probes * BLOCK_S / dt:.0f}x real time of the main job")


def probe_sequences(path: Path) -> list[int]:
    from ersfd_rig.back_pressure import probe_sequence
    from ersfd_rig.recording import BagReader

    reader = BagReader(path)
    topics = [t.name for t in reader.topics.values() if t.type == PROBE_TYPE]
    return sorted(probe_sequence(m.data) for m in reader.messages(topics))


def record_replay(tmp: Path, rate: float, paced: bool = False) -> None:
    output = tmp / f"rec_{rate:g}{'_paced' if paced else ''}.mcap"
    recorder = subprocess.Popen([sys.executable, "-m", "ersfd_rig.nodes.recorder", "--ros-args",
                                 "-p", f"output:={output}"],
                                env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)   # the recorder up before the player's topics appear
    play = [sys.executable, "-m", "ersfd_rig.cli", "play", str(SAMPLE), "--rate", f"{rate:g}", "--delay", "3",
            "--json"] + (["--paced-by", "recorder"] if paced else [])
    played = subprocess.run(play, env=ENV, capture_output=True, text=True, timeout=600)
    recorder.send_signal(signal.SIGINT)
    recorder.communicate(timeout=120)
    if played.returncode != 0:
        print(f"  play failed: {played.stderr.strip()[-300:]}")
        return
    result = json.loads(played.stdout)
    wall = result["wall_time_s"]
    sent = probe_sequences(SAMPLE)
    got = probe_sequences(output)
    lost = len(set(sent) - set(got))
    label = "as fast as the recorder allows (--paced-by recorder)" if paced else f"--rate {rate:g}"
    print(f"  {label:52s}: {lost:5d} of {len(sent)} probe blocks lost; {len(sent) * BLOCK_S / wall:6.0f}x real "
          f"time offered ({result['published'] / wall:6.0f} msg/s); {load()}", flush=True)


def replay(path: Path) -> None:
    result = subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "play", str(path), "--rate", "1e6", "--json"],
                            env=ENV, capture_output=True, text=True, timeout=300)
    played = json.loads(result.stdout)
    print(f"  {played['published']} messages in {played['wall_time_s']:.3f} s = "
          f"{played['published'] / played['wall_time_s']:.0f} msg/s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=5, help="passes over the sample for the writer core (default 5)")
    ap.add_argument("--rates", type=float, nargs="+", default=[1, 2, 5, 10], help="play rates (default 1 2 5 10)")
    opts = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        print(f"writer core (zstd, 1 MiB chunks, fsync per chunk), the sample's messages x {opts.passes}; {load()}:")
        writer_core(tmp, opts.passes)
        print(f"recorder node fed by `ersfd-rig play` of the sample (loopback DDS, ROS_DOMAIN_ID="
              f"{os.environ['ROS_DOMAIN_ID']}):")
        for rate in opts.rates:
            record_replay(tmp, rate)
        record_replay(tmp, 1e6, paced=True)
        print(f"replay of the sample at full speed; {load()}:")
        replay(SAMPLE)


if __name__ == "__main__":
    main()
