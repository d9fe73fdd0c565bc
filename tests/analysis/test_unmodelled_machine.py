"""The analysis of a measured machine the rig does not model: any probe pairs, no rig parameters.

Three probe pairs brg1..brg3 at non-rig positions on a single-mass rotor with a closed-form 1X
response (tests/measured_run.py). Truth: the closed form's peak speed, half-power AF and peak
amplitude, and API 684's separation-margin rules applied to them by hand. Tolerances: peak speed
0.3 %, AF 3 %, amplitude 2 % (the speed grid is 0.1 rad/s, the noise 0.015 % of the peak).
"""
import json
from pathlib import Path

import pytest

import measured_run as run
from ersfd_rig.analysis.offline import NO_RIG_MODEL, OPERATING_RANGE_KEY, analyze_recording, recorded_operating_range
from ersfd_rig.cli import main
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.recording import BagReader, RecordingError

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return run.write_recording(tmp_path_factory.mktemp("measured") / "run.mcap")


@pytest.fixture(scope="module")
def analysis(recording):
    return analyze_recording(recording["path"])


def _cli(capsys, *args) -> tuple[int, str, str]:
    """The command line in this process (its numba kernels are compiled already): (exit code, stdout, stderr)."""
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_every_channel_of_the_stream_gets_a_curve(analysis, recording):
    result = analysis.result
    assert [c.name for c in result.channels] == recording["channels"]
    assert result.blocks_received == recording["blocks"] and result.blocks_lost == 0
    assert [p.name for p in analysis.session.pairs] == list(run.PAIRS)
    for ch in result.channels:
        assert ch.amplitude_1x.size == result.speeds.size > 300
        assert ch.amplitude_2x.size == result.speeds.size


def test_critical_speed_and_af_come_from_the_measured_curve(analysis):
    peak, af = run.peak_speed(), run.amplification_factor()
    criticals = analysis.result.critical_speeds
    assert sorted(c.channel for c in criticals) == sorted(run.channels())   # one per channel
    for c in criticals:
        mode = run.MODE[run.PAIRS.index(c.channel[:-2])]
        assert c.speed == pytest.approx(peak, rel=3e-3), c.channel
        assert c.amplification_factor == pytest.approx(af, rel=0.03), c.channel
        assert c.peak_amplitude == pytest.approx(run.peak_amplitude(mode), rel=0.02), c.channel


def test_separation_margin_is_against_the_recorded_operating_range(analysis, recording):
    n_min, _ = recording["operating_range"]
    peak, af = run.peak_speed(), run.amplification_factor()
    margin = 100.0 * (n_min - peak) / n_min             # API 684, a critical below the range
    required = min(16.0, 17.0 * (1.0 - 1.0 / (af - 1.5)))
    assert analysis.result.operating_range == (170.0, 190.0)
    for c in analysis.result.critical_speeds:
        assert c.separation.position == "below"
        assert c.separation.margin_percent == pytest.approx(margin, abs=0.3)
        assert c.separation.required_percent == pytest.approx(required, abs=0.3)
        assert c.separation.passes is False              # 11.7 % < 15.9 %: this machine fails


def test_nothing_of_the_rig_model_is_reported(analysis):
    assert analysis.params is None and analysis.w1 is None and analysis.theory is None
    s = analysis.summary()
    assert s["parameters_from"] == "none" and s["damper_type"] is None
    assert s["w1_rad_s"] is None and s["w1_rpm"] is None and s["theory"] is None
    assert s["rig_model_missing"] == NO_RIG_MODEL
    assert s["contacts"] is None        # no forces were recorded: none are reported
    assert all(c["omega_1"] is None for c in s["critical_speeds"])
    assert all(p["omega_1"] is None and p["theory_speed_rad_s"] is None for p in s["peaks"])
    assert "no_separation_margins" not in s


def test_without_an_operating_range_there_are_no_margins_and_it_says_so(tmp_path):
    path = run.write_recording(tmp_path / "run.mcap", operating_range=None)["path"]
    s = analyze_recording(path).summary()
    assert s["operating_range_rad_s"] is None and s["critical_speeds"]
    assert all(c["separation_margin_percent"] is None for c in s["critical_speeds"])
    assert s["no_separation_margins"] == "no operating range given with the recording"


def test_analyze_command_says_what_is_missing(recording, capsys):
    code, text, err = _cli(capsys, "analyze", recording["path"], "--no-rrd")
    assert code == 0, err
    assert NO_RIG_MODEL in text and "w1 =" not in text
    assert "operating range: 170.0 .. 190.0 rad/s" in text
    for name in run.channels():
        assert f" {name} " in text
    code, out, err = _cli(capsys, "analyze", recording["path"], "--no-rrd", "--json")
    assert code == 0, err
    summary = json.loads(out)["summary"]
    assert summary["rig_model_missing"] == NO_RIG_MODEL and summary["w1_rad_s"] is None
    assert len(json.loads(out)["curve"]["channels"]) == 6


def test_a_rig_file_given_by_the_user_brings_the_model_back(recording, capsys):
    code, out, err = _cli(capsys, "analyze", recording["path"], "--no-rrd", "--json", "--no-theory",
                          "--config", REPO / "src" / "ersfd_rig" / "config" / "paper_table1.yaml")
    assert code == 0, err
    summary = json.loads(out)["summary"]
    assert summary["parameters_from"] == "command line" and summary["w1_rad_s"] > 0
    assert "rig_model_missing" not in summary
    assert summary["operating_range_rad_s"] == [170.0, 190.0]   # the recording's own range wins


def test_a_malformed_operating_range_is_refused_by_name(tmp_path):
    path = run.write_recording(tmp_path / "run.mcap", operating_range=(190.0, 170.0))["path"]
    with pytest.raises(RecordingError, match=OPERATING_RANGE_KEY + r".*0 < N_min < N_max"):
        recorded_operating_range(BagReader(path))


def test_an_import_names_its_operating_range_in_its_provenance(tmp_path):
    """The importer's provenance (custom_data ersfd_rig.import) carries the map's operating range."""
    provenance = {"source": "run.tdms", "operating_range_rad_s": [160.0, 185.0]}
    path = run.write_recording(tmp_path / "run.mcap", operating_range=None, provenance=provenance)["path"]
    analysis = analyze_recording(path, theory=False)
    assert analysis.result.operating_range == (160.0, 185.0)
    assert all(c.separation is not None for c in analysis.result.critical_speeds)


def test_an_import_at_rig_station_names_still_has_no_rig_model(tmp_path):
    """Probes mapped to the rig's stations (damper, disk, support3 at the Table 1 z) do not make a
    physical machine the Table 1 rig: the import's provenance says it was measured."""
    table1 = load_parameters()
    stations = tuple((name, table1.station_z(name)) for name in ("damper", "disk", "support3"))
    imported = run.write_recording(tmp_path / "imported.mcap", operating_range=None, stations=stations,
                                   provenance={"source": "run.csv"})
    s = analyze_recording(imported["path"], theory=False).summary()
    assert s["rig_model_missing"] == NO_RIG_MODEL and s["w1_rad_s"] is None
    assert [p["channel"] for p in s["peaks"]] == imported["channels"]
    rig = run.write_recording(tmp_path / "rig.mcap", operating_range=None, stations=stations)
    s = analyze_recording(rig["path"], theory=False).summary()   # the rig's own (ros2 launch)
    assert s["parameters_from"] == "command line" and s["w1_rad_s"] > 0 and "rig_model_missing" not in s
