"""CSV import of a measured run-up from a model that is not the rig's (a Jeffcott rotor) against its
closed form, and the slow-roll compensation of its 1X runout."""
from __future__ import annotations

import numpy as np
import pytest

import jeffcott
from formats import write_csv

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.daq.channel_map import parse_map
from ersfd_rig.daq.importer import import_recording

SLOW_ROLL = (20.0, 26.0)   # rad/s: r <= 0.26, |X| there < 7 % of EPS


def peaks(analysis) -> dict:
    return {c["channel"]: c for c in analysis.summary()["critical_speeds"] if c["direction"] == "both"}


@pytest.fixture(scope="module")
def run():
    return jeffcott.run()


@pytest.fixture(scope="module")
def compensated(run, tmp_path_factory):
    d = tmp_path_factory.mktemp("csv")
    path = write_csv(d / "run.csv", run["channels"])
    result = import_recording(path, parse_map(jeffcott.map_node(slow_roll=list(SLOW_ROLL))), d / "rec")
    return result, analyze_recording(d / "rec", theory=False)


def test_the_imported_curve_matches_the_closed_form(compensated):
    """Peak speed within 0.3 %, AF within 3 %, peak 1X within 2 % of the Jeffcott closed form (the
    expected peak is that of X - mean X over the slow-roll band, which compensation also removes)."""
    result, analysis = compensated
    truth = jeffcott.closed_form()
    band = np.mean(jeffcott.response(np.linspace(*SLOW_ROLL, 2001)))
    grid = np.linspace(90, 110, 20001)
    expected_peak = float(np.max(np.abs(jeffcott.response(grid) - band)))
    found = peaks(analysis)
    assert sorted(found) == ["damper_x", "damper_y", "disk_x", "disk_y"]
    for channel, c in found.items():
        assert c["speed_rad_s"] == pytest.approx(truth["peak_speed"], rel=3e-3), channel
        assert c["amplification_factor"] == pytest.approx(truth["af"], rel=3e-2), channel
        assert c["peak_amplitude_pp_um"] * 1e-6 / 2 == pytest.approx(expected_peak, rel=2e-2), channel
    assert result.defects == [] and result.blocks == int(np.ceil(result.samples / 41))


def test_slow_roll_removes_the_runout(run, compensated, tmp_path):
    """The band's 1X vector is the runout (4 um, plus the small response there); without it the
    peak 1X is off by up to the runout."""
    result, _ = compensated
    band = np.mean(jeffcott.response(np.linspace(*SLOW_ROLL, 2001)))
    for (name, ax, ay, phase) in jeffcott.STATIONS:
        for axis, angle in (("x", ax), ("y", ay)):
            theta = np.radians(angle)
            runout = jeffcott.RUNOUT * np.exp(-1j * (phase + theta)) + band * np.exp(-1j * theta)
            got = complex(*result.slow_roll["vectors_m"][f"{name}_{axis}"])
            assert abs(got - runout) < 0.05 * jeffcott.RUNOUT, (name, axis, got, runout)
    path = write_csv(tmp_path / "run.csv", run["channels"])
    import_recording(path, parse_map(jeffcott.map_node()), tmp_path / "rec")
    raw = peaks(analyze_recording(tmp_path / "rec", theory=False))
    truth = jeffcott.closed_form()["peak_amplitude"]
    assert max(abs(c["peak_amplitude_pp_um"] * 0.5e-6 / truth - 1) for c in raw.values()) > 0.02


def test_an_import_into_a_namespace_is_that_rig_s_and_the_same_curve(run, compensated, tmp_path):
    """``import --namespace rig_b``: every topic under /rig_b/, found by the rig's name as a
    namespaced rig run's recording is (info's and analyze's ``--namespace``), and the curve is the
    one imported without a namespace."""
    from ersfd_rig.recording import BagReader
    from ersfd_rig.recording.rig_namespace import recorded_rigs

    path = write_csv(tmp_path / "run.csv", run["channels"])
    result = import_recording(path, parse_map(jeffcott.map_node(slow_roll=list(SLOW_ROLL))), tmp_path / "rec",
                              namespace="rig_b")
    reader = BagReader(tmp_path / "rec")
    assert sorted(reader.topics) == ["/rig_b/probe_voltages", "/rig_b/probes", "/rig_b/speed_setpoint"]
    assert recorded_rigs(reader) == ["rig_b"]
    assert result.to_dict()["probe_topic"] == "/rig_b/probes" and result.to_dict()["namespace"] == "rig_b"
    namespaced = peaks(analyze_recording(tmp_path / "rec", theory=False, namespace="rig_b"))
    assert namespaced == peaks(compensated[1])


def test_a_namespace_that_is_no_ros_name_is_refused_before_anything_is_written(run, tmp_path):
    from ersfd_rig.daq.source import DaqError

    path = write_csv(tmp_path / "run.csv", run["channels"])
    with pytest.raises(DaqError, match=r"--namespace.*'2rig'"):
        import_recording(path, parse_map(jeffcott.map_node()), tmp_path / "rec", namespace="2rig")
    assert not (tmp_path / "rec").exists()
