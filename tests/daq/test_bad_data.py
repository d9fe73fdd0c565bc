"""Bad DAQ data through ``ersfd-rig import``: a one-line error (exit non-zero, no traceback) naming
what and where, or a counted defect in the output; bad map keys name key, value, unit and range."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
import yaml

import formats
import jeffcott

from ersfd_rig.cli import main

SECONDS = 4.0   # 20 .. 44 rad/s: about 20 keyphasor pulses


@pytest.fixture(scope="module")
def channels():
    n = int(SECONDS * jeffcott.SAMPLE_RATE)
    return {k: v[:n].copy() for k, v in jeffcott.run()["channels"].items()}


def run_import(tmp_path, channels, node=None, writer=formats.write_csv, name="run.csv", capsys=None):
    path = writer(tmp_path / name, channels)
    map_path = tmp_path / "map.yaml"
    map_path.write_text(yaml.safe_dump(node or jeffcott.map_node()))
    code = main(["import", str(path), "--map", str(map_path), "--output", str(tmp_path / "rec"), "--json"])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err) -> str:
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_a_missing_channel_is_named_with_what_the_file_has(tmp_path, channels, capsys):
    node = jeffcott.map_node()
    node["probes"][0]["x"]["channel"] = "Prox 9X"
    line = one_line_error(*run_import(tmp_path, channels, node, capsys=capsys)[::2])
    assert "'Prox 9X' not in the file" in line and "'Prox 1X'" in line and "'Keyphasor'" in line
    assert not (tmp_path / "rec").exists()


def test_time_going_backwards_is_an_error_naming_where(tmp_path, channels, capsys):
    bad = dict(channels, Time=channels["Time"].copy())
    bad["Time"][1000] = bad["Time"][998]
    line = one_line_error(*run_import(tmp_path, bad, capsys=capsys)[::2])
    assert "goes backwards" in line and "sample 1000" in line


def test_a_time_gap_is_an_error_naming_where(tmp_path, channels, capsys):
    bad = dict(channels, Time=channels["Time"].copy())
    bad["Time"][3000:] += 0.25
    line = one_line_error(*run_import(tmp_path, bad, capsys=capsys)[::2])
    assert "gap of 0.25" in line and f"after t = {channels['Time'][2999]:.9g} s" in line


def test_nan_and_inf_samples_are_counted_defects(tmp_path, channels, capsys):
    bad = dict(channels, **{"Prox 1Y": channels["Prox 1Y"].copy()})
    bad["Prox 1Y"][[500, 501, 4000]] = [np.nan, np.inf, np.nan]
    code, out, err = run_import(tmp_path, bad, capsys=capsys)
    assert code == 0, err
    result = json.loads(out)
    defects = [d for d in result["defects"] if d["kind"] == "non_finite"]
    assert defects == [{"channel": "Prox 1Y", "kind": "non_finite", "samples": 3,
                        "first_time_s": pytest.approx(500 / jeffcott.SAMPLE_RATE),
                        "detail": "replaced by the last finite sample before each"}]
    assert result["defect_count"] == 3


def test_a_channel_of_nothing_but_nan_is_an_error(tmp_path, channels, capsys):
    bad = dict(channels, **{"Prox 2X": np.full_like(channels["Prox 2X"], np.nan)})
    line = one_line_error(*run_import(tmp_path, bad, capsys=capsys)[::2])
    assert "'Prox 2X'" in line and "NaN or Inf" in line


def test_a_probe_clipped_at_a_rail_is_a_counted_defect(tmp_path, channels, capsys):
    rail = float(np.percentile(channels["Prox 2Y"], 20))   # the most negative 20 % sit at the rail
    bad = dict(channels, **{"Prox 2Y": np.maximum(channels["Prox 2Y"], rail)})
    code, out, err = run_import(tmp_path, bad, capsys=capsys)
    assert code == 0, err
    sat = [d for d in json.loads(out)["defects"] if d["kind"] == "saturated"]
    clipped = int(np.sum(bad["Prox 2Y"] == rail))
    assert len(sat) == 1 and sat[0]["channel"] == "Prox 2Y" and "low rail" in sat[0]["detail"]
    # the noise makes short touches of the rail where the signal grazes it: those are not runs
    assert 0.75 * clipped < sat[0]["samples"] <= clipped
    assert sat[0]["first_time_s"] == pytest.approx(np.flatnonzero(bad["Prox 2Y"] == rail)[0] / jeffcott.SAMPLE_RATE,
                                                   abs=0.1)


def test_an_unclipped_probe_has_no_saturation_defect(tmp_path, channels, capsys):
    code, out, err = run_import(tmp_path, channels, capsys=capsys)
    assert code == 0, err
    assert json.loads(out)["defects"] == []


def test_a_keyphasor_without_pulses_is_an_error(tmp_path, channels, capsys):
    bad = dict(channels, Keyphasor=np.zeros_like(channels["Keyphasor"]))
    line = one_line_error(*run_import(tmp_path, bad, capsys=capsys)[::2])
    assert "'Keyphasor'" in line and "0 pulse(s) found" in line


def test_a_missed_pulse_is_an_irregular_keyphasor_named_where(tmp_path, channels, capsys):
    kp = channels["Keyphasor"].copy()
    edges = np.flatnonzero((kp[:-1] < 2.5) & (kp[1:] >= 2.5))
    kill = slice(edges[6] - 20, edges[6] + 200)   # the whole pulse (about 100 samples wide here)
    kp[kill] = 0.0
    line = one_line_error(*run_import(tmp_path, dict(channels, Keyphasor=kp), capsys=capsys)[::2])
    assert "too irregular" in line
    first = float(re.search(r"first at t = ([0-9.]+) s", line).group(1))
    assert first == pytest.approx(channels["Time"][edges[7]], abs=1.5 / jeffcott.SAMPLE_RATE)


def test_channels_at_different_rates_name_both(tmp_path, channels, capsys):
    from nptdms import ChannelObject, TdmsWriter

    path = tmp_path / "run.tdms"
    with TdmsWriter(path) as w:
        objects = []
        for name, values in channels.items():
            rate = 2 * jeffcott.SAMPLE_RATE if name == "Prox 2X" else jeffcott.SAMPLE_RATE
            objects.append(ChannelObject("Rig", name, values, properties={"wf_increment": 1.0 / rate}))
        w.write_segment(objects)
    node = jeffcott.map_node()
    del node["sample_rate"], node["time"]
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(node))
    code = main(["import", str(path), "--map", str(tmp_path / "map.yaml"), "--output", str(tmp_path / "rec")])
    line = one_line_error(code, capsys.readouterr()[1])
    assert "different rates" in line and "'Prox 2X' at 4096 Hz" in line and "at 2048 Hz" in line


@pytest.mark.parametrize("edit,expected", [
    (lambda n: n.update(sample_rte=2048), "sample_rte: unknown map key; known keys here: sample_rate, time"),
    (lambda n: n["probes"][1].update(sensitivity=-7.874), "probes[1].sensitivity = -7.874 V/mm: out of the allowed range (0, 1e+09] V/mm"),
    (lambda n: n["probes"][0].update(unit="V/inch"), "probes[0].unit = 'V/inch': must be one of V/mm, mV/um, V/mil"),
    (lambda n: n["keyphasor"].update(pulses_per_rev=0), "keyphasor.pulses_per_rev = 0 pulses/rev: out of the allowed range [1, 1024]"),
    (lambda n: n.update(slow_roll=[90, 60]), "slow_roll = [90, 60] rad/s: low must be < high"),
    (lambda n: n.update(sample_rate=2e7), "sample_rate = 20000000.0 Hz: out of the allowed range (0, 1e+07] Hz"),
    (lambda n: n["probes"][0]["x"].update(angel_deg=45), "probes[0].x.angel_deg: unknown map key; known keys here: channel, angle_deg"),
])
def test_bad_map_keys_name_key_value_unit_and_range(edit, expected, tmp_path, channels, capsys):
    node = jeffcott.map_node()
    edit(node)
    line = one_line_error(*run_import(tmp_path, channels, node, capsys=capsys)[::2])
    assert expected in line
