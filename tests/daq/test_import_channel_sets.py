"""Imports beyond the rig's own channel set: probe pairs with a physical rig's names (brg1, brg2) at
an axial position in m, and a speed channel [rpm] instead of a keyphasor (no 1X phase reference)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import formats
import jeffcott

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.cli import main
from ersfd_rig.daq.channel_map import parse_map
from ersfd_rig.daq.importer import import_recording
from ersfd_rig.physics.units import RPM_PER_RAD_S
from ersfd_rig.recording import BagReader


def brg_map(**extra) -> dict:
    node = jeffcott.map_node(**extra)
    node["probes"][0]["name"] = "brg1"
    node["probes"][1].update(name="brg2", station=0.35)
    return node


@pytest.fixture(scope="module")
def clean_run():
    return jeffcott.run(runout=0.0)


def check_against_closed_form(analysis, channels):
    truth = jeffcott.closed_form()
    found = {c["channel"]: c for c in analysis.summary()["critical_speeds"] if c["direction"] == "both"}
    assert sorted(found) == channels
    for c in found.values():
        assert c["speed_rad_s"] == pytest.approx(truth["peak_speed"], rel=3e-3)
        assert c["amplification_factor"] == pytest.approx(truth["af"], rel=3e-2)
        assert c["peak_amplitude_pp_um"] * 0.5e-6 == pytest.approx(truth["peak_amplitude"], rel=2e-2)


def test_non_rig_probe_names_and_positions(clean_run, tmp_path):
    path = formats.write_csv(tmp_path / "run.csv", clean_run["channels"])
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(brg_map()))
    assert main(["import", str(path), "--map", str(tmp_path / "map.yaml"), "--output", str(tmp_path / "rec")]) == 0
    reader = BagReader(tmp_path / "rec")
    _, msg = next(iter(reader.decoded(["/probes"])))
    assert list(msg.channel_names) == ["brg1_x", "brg1_y", "brg2_x", "brg2_y"]
    assert list(msg.station_names) == ["brg1", "brg1", "brg2", "brg2"]
    assert msg.axial_positions[2] == 0.35 and msg.orientations[1] == pytest.approx(np.radians(135.0))
    custom = reader.files[0].rosbag2_metadata.custom_data
    assert "ersfd_rig.parameters" not in custom   # no rig file in the map: no rig in the recording
    provenance = yaml.safe_load(custom["ersfd_rig.import"])
    assert provenance["source"] == str(path) and provenance["probe_channels"]["brg2_y"] == "Prox 2Y"
    analysis = analyze_recording(tmp_path / "rec")   # theory asked for: none without a rig
    check_against_closed_form(analysis, ["brg1_x", "brg1_y", "brg2_x", "brg2_y"])
    summary = analysis.summary()
    assert summary["rig_model_missing"] and summary["w1_rad_s"] is None and summary["theory"] is None


def test_a_direction_the_speeds_contradict_is_noted(clean_run, tmp_path):
    path = formats.write_csv(tmp_path / "run.csv", clean_run["channels"])
    result = import_recording(path, parse_map(brg_map(direction="run_down")), tmp_path / "rec")
    assert any("says direction run_down" in n and "(a run_up)" in n for n in result.notes)


def test_a_rig_file_named_in_the_map_goes_into_the_recording(clean_run, tmp_path):
    path = formats.write_csv(tmp_path / "run.csv", clean_run["channels"])
    node = brg_map(rig="paper_table1.yaml", operating_range=[160, 185])
    import_recording(path, parse_map(node), tmp_path / "rec")
    summary = analyze_recording(tmp_path / "rec", theory=False).summary()
    assert summary["parameters_from"] == "recording" and summary["w1_rad_s"] > 0
    margins = [c["separation_margin_percent"] for c in summary["critical_speeds"]]
    assert margins and all(m == pytest.approx(100 * (160 - c["speed_rad_s"]) / 160)
                           for m, c in zip(margins, summary["critical_speeds"]))
    custom = BagReader(tmp_path / "rec").files[0].rosbag2_metadata.custom_data
    assert "damper:" in custom["ersfd_rig.parameters"]
    assert yaml.safe_load(custom["ersfd_rig.import"])["operating_range_rad_s"] == [160, 185]
    assert yaml.safe_load(custom["ersfd_rig.operating_range"]) == [160, 185]


def test_a_speed_channel_instead_of_a_keyphasor(clean_run, tmp_path, capsys):
    channels = dict(clean_run["channels"], RPM=clean_run["omega"] * RPM_PER_RAD_S)
    del channels["Keyphasor"]
    path = formats.write_csv(tmp_path / "run.csv", channels)
    node = brg_map()
    node["keyphasor"] = {"speed_channel": "RPM", "speed_unit": "rpm"}
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(node))
    assert main(["import", str(path), "--map", str(tmp_path / "map.yaml"), "--output", str(tmp_path / "rec"),
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["keyphasor_pulses"] == 0 and any("1X phase is not available" in n for n in result["notes"])
    assert not any("direction" in n for n in result["notes"])
    check_against_closed_form(analyze_recording(tmp_path / "rec", theory=False),
                              ["brg1_x", "brg1_y", "brg2_x", "brg2_y"])
    node["slow_roll"] = [20, 26]
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(node))
    assert main(["import", str(path), "--map", str(tmp_path / "map.yaml"), "--output", str(tmp_path / "rec2")]) == 2
    assert "slow_roll needs a keyphasor" in capsys.readouterr().err


def test_a_speed_channel_at_its_own_rate_is_interpolated(clean_run, tmp_path):
    """A TDMS whose RPM channel is logged at 1/16 of the probes' rate (its own wf_increment)."""
    from nptdms import ChannelObject, TdmsWriter

    step = 16
    path = tmp_path / "run.tdms"
    with TdmsWriter(path) as writer:
        objects = [ChannelObject("Rig", name, values, properties={"wf_increment": 1.0 / jeffcott.SAMPLE_RATE})
                   for name, values in clean_run["channels"].items() if name not in ("Time", "Keyphasor")]
        objects.append(ChannelObject("Rig", "RPM", clean_run["omega"][::step] * RPM_PER_RAD_S,
                                     properties={"wf_increment": step / jeffcott.SAMPLE_RATE}))
        writer.write_segment(objects)
    node = brg_map()
    del node["time"], node["sample_rate"]
    node["keyphasor"] = {"speed_channel": "RPM", "speed_unit": "rpm"}
    result = import_recording(path, parse_map(node), tmp_path / "rec")
    assert result.samples == clean_run["t"].size and any("at its own rate 128 Hz" in n for n in result.notes)
    check_against_closed_form(analyze_recording(tmp_path / "rec", theory=False),
                              ["brg1_x", "brg1_y", "brg2_x", "brg2_y"])
