"""Every format, written by its own library, imports to the same curve as the CSV (relative 1e-9),
and that curve matches the Jeffcott closed form."""
from __future__ import annotations

import numpy as np
import pytest

import formats
import jeffcott

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.daq.channel_map import parse_map
from ersfd_rig.daq.importer import import_recording

# format -> (writer, file name, how the map names a channel, map keys the file replaces)
CASES = {
    "tsv_decimal_comma": (formats.write_tsv_decimal_comma, "run.tsv", lambda n: n, {}),
    "tdms": (formats.write_tdms, "run.tdms", lambda n: f"Rig/{n}", {"time": None, "sample_rate": None}),
    "tdms_float32": (formats.write_tdms_float32, "run32.tdms", lambda n: f"Rig/{n}", {"time": None, "sample_rate": None}),
    "hdf5": (formats.write_hdf5, "run.h5", lambda n: f"run/{n.replace(' ', '_')}", {"sample_rate": None}),
    "mat5": (formats.write_mat5, "run.mat", formats.mat_name, {}),
    "mat73": (formats.write_mat73, "run73.mat", formats.mat_name, {}),
    "uff58": (formats.write_uff58, "run.uff", lambda n: n, {"time": None, "sample_rate": None}),
    "mdf4": (formats.write_mdf4, "run.mf4", lambda n: n, {"time": None}),
}

# UFF58's abscissa increment (the sample rate) has 6 significant digits; float32 samples 24 bits
SINGLE_PRECISION = {"uff58": 1e-6, "tdms_float32": 1e-6}


def renamed(node: dict, name, replace: dict) -> dict:
    node = dict(node, **replace)
    node = {k: v for k, v in node.items() if v is not None}
    if "time" in node:
        node["time"] = name(node["time"])
    node["keyphasor"] = dict(node["keyphasor"], channel=name(node["keyphasor"]["channel"]))
    probes = []
    for p in node["probes"]:
        probes.append(dict(p, x=dict(p["x"], channel=name(p["x"]["channel"])),
                           y=dict(p["y"], channel=name(p["y"]["channel"]))))
    node["probes"] = probes
    return node


def curve(analysis) -> np.ndarray:
    r = analysis.result
    return np.concatenate([r.speeds] + [c.amplitude_1x for c in r.channels] + [c.phase_1x for c in r.channels])


@pytest.fixture(scope="module")
def run():
    return jeffcott.run()


@pytest.fixture(scope="module")
def reference(run, tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    formats.write_csv(d / "run.csv", run["channels"])
    import_recording(d / "run.csv", parse_map(jeffcott.map_node()), d / "rec")
    return analyze_recording(d / "rec", theory=False)


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_format_gives_the_csv_curve(case, run, reference, tmp_path):
    writer, file_name, name, replace = CASES[case]
    path = writer(tmp_path / file_name, run["channels"])
    result = import_recording(path, parse_map(renamed(jeffcott.map_node(), name, replace)), tmp_path / "rec")
    assert result.samples == run["t"].size and result.defects == []
    got = analyze_recording(tmp_path / "rec", theory=False)
    ref = curve(reference)
    assert got.result.speeds.shape == reference.result.speeds.shape
    rtol = SINGLE_PRECISION.get(case, 1e-9)
    np.testing.assert_allclose(curve(got), ref, rtol=rtol, atol=rtol * np.abs(ref).max())
    truth = jeffcott.closed_form()
    for c in got.summary()["critical_speeds"]:
        assert c["speed_rad_s"] == pytest.approx(truth["peak_speed"], rel=3e-3)
