"""The sample recordings in recordings/ (made by scripts/make_samples.py): small, readable by the
independent ``mcap`` + ``mcap_ros2`` reader, and ``ersfd-rig analyze`` finds in them the first
critical speed of the physics library's steady-state curve and the curve the live node recorded."""
import json
from collections import Counter

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from conftest import REPO, run_cli_here
from ersfd_rig.analysis.offline import recorded_parameters
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state import harmonic_balance_curve
from ersfd_rig.recording import BagReader

SAMPLES = {"ersfd": REPO / "recordings" / "table1_ersfd_run_up.mcap",
           "sfd": REPO / "recordings" / "table1_sfd_run_up.mcap"}
MAX_BYTES = 5_000_000             # "a few MB at most" per sample
RIG_TOPICS = {"/probes": "ersfd_msgs/msg/ProbeBlock", "/speed_setpoint": "ersfd_msgs/msg/SpeedSetpoint",
              "/bearing_forces": "ersfd_msgs/msg/BearingForces",
              "/amplitude_frequency_curve": "ersfd_msgs/msg/AmplitudeFrequencyCurve"}
PEAK_TOLERANCE = 0.02             # critical speed vs the steady-state peak, relative (a 2 rad/s^2 ramp lags)
THEORY_STEP = 0.1                 # rad/s, speed grid of the harmonic-balance curve (0.08 % of w1)
MAPPING_DIFFERENCE = 0.025        # SFD of clearance c + h00 vs the ERSFD peak: 3.1 % higher at Table 1 (zeta1 = 0.02: the film adds little)


@pytest.fixture(scope="module")
def analyzed():
    """``ersfd-rig analyze --json`` of each sample (cli.main in this process), run once per module
    (damper -> output)."""
    cache = {}

    def get(damper):
        if damper not in cache:
            done = run_cli_here("analyze", SAMPLES[damper], "--json", "--no-rrd")
            assert done.returncode == 0, done.stderr
            cache[damper] = json.loads(done.stdout)
        return cache[damper]
    return get


@pytest.mark.parametrize("damper", sorted(SAMPLES))
def test_sample_is_small_and_decodes_with_the_independent_reader(damper):
    path = SAMPLES[damper]
    assert path.stat().st_size <= MAX_BYTES, f"{path.name}: {path.stat().st_size} B"
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            assert schema is not None and schema.encoding == "ros2msg" and schema.data, channel.topic
            assert channel.message_encoding == "cdr", channel.topic
        assert {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()
                if c.topic in RIG_TOPICS} == RIG_TOPICS
        assert any(m.name == "rosbag2" for m in reader.iter_metadata())
        counts = Counter()
        for _, channel, _, message in reader.iter_decoded_messages():
            assert message is not None
            counts[channel.topic] += 1
    assert sum(counts.values()) == summary.statistics.message_count
    assert counts == {summary.channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}


@pytest.mark.parametrize("damper", sorted(SAMPLES))
def test_analyze_finds_the_steady_state_peak_and_the_live_curve(damper, analyzed):
    summary = analyzed(damper)["summary"]
    assert summary["parameters_from"] == "recording" and summary["damper_type"] == damper
    assert summary["blocks_lost"] == 0 and summary["blocks_received"] > 0
    assert summary["live_curve"] is not None and summary["live_curve"]["equal"], summary["live_curve"]

    params = recorded_parameters(BagReader(SAMPLES[damper]))
    lo, hi = summary["speed_range_rad_s"]
    theory = harmonic_balance_curve(RotorModel.from_parameters(params), np.arange(lo, hi + 1e-9, THEORY_STEP))
    peak = theory.peak()["omega"]
    assert lo + THEORY_STEP < peak < hi - THEORY_STEP    # the run went through the peak
    found = [c for c in summary["critical_speeds"] if c["direction"] == "both"]
    assert {c["channel"] for c in found} == {f"{s}_{a}" for s in ("damper", "disk", "support3") for a in "xy"}
    for c in found:
        assert abs(c["speed_rad_s"] - peak) <= PEAK_TOLERANCE * peak, (c["channel"], c["speed_rad_s"], peak)


def test_an_sfd_under_the_boss_gap_mapping_differs_from_the_recorded_ersfd(analyzed):
    """Mapping A of ``ersfd-rig study fig4``: a plain SFD whose film takes the boss gap too
    (clearance c + h00, no ring) against the recorded ERSFD (clearance c). The recording's
    measured peak agrees with its own steady state and is clearly below that SFD's."""
    params = recorded_parameters(BagReader(SAMPLES["ersfd"]))
    d = params.damper
    sfd = params.replace(**{"damper.type": "sfd", "damper.clearance": d.clearance + d.boss_height})
    summary = analyzed("ersfd")["summary"]
    lo, hi = summary["speed_range_rad_s"]
    speeds = np.arange(lo, hi + 1e-9, THEORY_STEP)
    theory = {}
    for name, p in (("ersfd", params), ("sfd", sfd)):
        curve = harmonic_balance_curve(RotorModel.from_parameters(p), speeds)
        theory[name] = 2e6 * max(o.station_amplitudes["damper"] for s in curve.solutions for o in s.orbits)
    assert theory["sfd"] > (1 + MAPPING_DIFFERENCE) * theory["ersfd"], theory
    measured = {c["channel"]: c["peak_amplitude_pp_um"] for c in summary["critical_speeds"]
                if c["direction"] == "both"}
    for channel in ("damper_x", "damper_y"):
        assert measured[channel] == pytest.approx(theory["ersfd"], rel=PEAK_TOLERANCE), (channel, measured, theory)
        assert measured[channel] < (1 - PEAK_TOLERANCE) * theory["sfd"], (channel, measured, theory)


def _block_end(msg) -> float:
    """Simulated time (s) of a ProbeBlock's newest sample."""
    t0 = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return t0 + (msg.samples_per_channel - 1) / msg.sample_rate


@pytest.mark.parametrize("cut", [None, 0.6], ids=["whole", "cut-at-60%"])
def test_last_message_is_the_last_of_a_forward_read(tmp_path, cut):
    """``BagReader.last_message`` reads a whole file from its end; against reading every message
    in order (a cut file: up to the cut)."""
    path = SAMPLES["ersfd"]
    if cut is not None:
        data = path.read_bytes()
        path = tmp_path / "cut.mcap"
        path.write_bytes(data[:int(len(data) * cut)])
    reader = BagReader(path)
    assert reader.complete == (cut is None)
    for topic in ("/probes", "/amplitude_frequency_curve", "/speed_setpoint"):
        *_, forward = reader.messages([topic])
        assert reader.last_message(topic) == forward, topic
    assert reader.last_message("/no_such_topic") is None


def test_the_live_check_is_at_the_newest_curve_the_probe_blocks_reach(tmp_path):
    """A recording stopped while the rig ran on holds curves of blocks it never got (the recorder
    lags the analysis node). Here: the sample written again by the independent ``mcap`` writer
    without its probe blocks after a curve two thirds in. The check is at that curve, equal, and
    the curves after it are counted."""
    from mcap.writer import Writer

    from ersfd_rig.analysis.offline import analyze_recording

    decoder = DecoderFactory()
    with open(SAMPLES["ersfd"], "rb") as f:
        reader = make_reader(f, decoder_factories=[decoder])
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                  for _, channel, _, m in reader.iter_decoded_messages(topics=["/amplitude_frequency_curve"])
                  if len(m.speeds) and len(m.channels)]
    cut = stamps[2 * len(stamps) // 3]
    out = tmp_path / "stopped_early.mcap"
    with open(SAMPLES["ersfd"], "rb") as f, open(out, "wb") as g:
        reader = make_reader(f, decoder_factories=[decoder])
        writer = Writer(g)
        writer.start(profile="ros2", library="test")
        schemas, channels = {}, {}
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if channel.topic == "/probes" and _block_end(decoded) > cut + 1e-9:
                continue
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                               schemas[schema.id], channel.metadata)
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                               message.sequence)
        writer.finish()

    check = analyze_recording(out, rrd=False, theory=False).live_check
    assert check is not None
    assert check.stamp == pytest.approx(cut, abs=1e-9) and check.equal, check
    assert check.newer_curves == sum(s > cut + 1e-9 for s in stamps) > 0
