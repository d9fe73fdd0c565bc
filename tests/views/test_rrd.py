"""A recorded run's .rrd holds the Bode series the analysis computed, the theory and the blueprint."""
import re

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from conftest import THEORY_POINTS
from ersfd_rig.commands.analyze import analyze_with_views
from ersfd_rig.views import paths
from ersfd_rig.views.rerun_views import COLORS, speed_index
from ersfd_rig.analysis.theory import theory_curves


@pytest.fixture(scope="module")
def analyzed(recording, tmp_path_factory):
    rrd = tmp_path_factory.mktemp("rrd") / "run.rrd"
    return analyze_with_views(recording["path"], rrd=rrd, theory_points=THEORY_POINTS), rrd


def _series(rrd, entity: str, timeline: str = "speed_rpm") -> tuple[np.ndarray, np.ndarray]:
    """(index on ``timeline``, scalar) of every row logged to ``entity``, sorted by index
    (``speed_rpm``: integer rpm; ``sim_time``: ns)."""
    idx, val = [], []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        idx += batch.column(names.index(timeline)).cast(pa.int64()).to_pylist()
        val += [v[0] for v in batch.column(names.index("Scalars:scalars")).to_pylist()]
    order = np.argsort(idx, kind="stable")
    return np.asarray(idx)[order], np.asarray(val, dtype=float)[order]


def test_bode_series_hold_the_analysis_values(analyzed, recording):
    analysis, rrd = analyzed
    results = analysis.session.direction_results()
    assert set(results) == {"run_up", "run_down"}
    for direction, result in results.items():
        assert result.speeds.size > 200  # about one cell per revolution
        for name in recording["channels"]:
            ch = result.channel(name)
            idx, amp = _series(rrd, f"{paths.amplitude(name)}/{direction}")
            order = np.argsort(speed_index(result.speeds), kind="stable")
            assert idx.tolist() == speed_index(result.speeds)[order].tolist()
            # rows sharing one rpm index may come back in either order: compare sorted values per index
            expected = 2e6 * ch.amplitude_1x[order]
            for rpm in np.unique(idx):
                np.testing.assert_allclose(np.sort(amp[idx == rpm]), np.sort(expected[idx == rpm]), rtol=1e-12)
            _, phase = _series(rrd, f"{paths.phase(name)}/{direction}")
            assert np.sort(phase).tolist() == pytest.approx(np.sort(np.degrees(ch.phase_1x)).tolist(), rel=1e-12)


def test_theory_is_overlaid_and_agrees_with_the_quasi_steady_run(analyzed, recording):
    """The synthetic run is the steady orbit at each instant, so measured 1X must sit on the theory:
    amplitude within 2 % and phase lag within 2 deg wherever the response exceeds 20 % of its peak."""
    analysis, rrd = analyzed
    theory = analysis.theory
    for name in recording["channels"]:
        idx, amp = _series(rrd, f"{paths.amplitude(name)}/theory_run_up")
        assert idx.tolist() == speed_index(theory.speeds).tolist()
        np.testing.assert_allclose(amp, 2e6 * theory.channel(name).amplitude["run_up"], rtol=1e-12)
    # the theory at the measured speeds themselves (interpolating the coarse grid would cut the peak)
    result = analysis.session.direction_results()["run_up"]
    first = analysis.session.first_block
    fine = theory_curves(recording["params"], result.speeds, first.channel_names, first.axial_positions,
                         first.orientations, stability=False)
    for name in recording["channels"]:
        ch = result.channel(name)
        th_amp, th_phase = fine.channel(name).amplitude["run_up"], fine.channel(name).phase["run_up"]
        big = ch.amplitude_1x > 0.2 * ch.amplitude_1x.max()
        assert big.sum() > 50
        np.testing.assert_allclose(ch.amplitude_1x[big], th_amp[big], rtol=0.02)
        dphase = np.angle(np.exp(1j * (ch.phase_1x[big] - th_phase[big])))
        assert np.degrees(np.abs(dphase)).max() < 2.0


def test_blueprint_and_views_are_in_the_file(analyzed, recording):
    _, rrd = analyzed
    reader = RrdReader(rrd)
    (blueprint,) = reader.blueprints()
    bp_entities = {c.entity_path for c in reader.stream(store=blueprint)}
    assert "/viewport" in bp_entities
    assert sum(e.startswith("/view/") for e in bp_entities) >= 3 * len(recording["channels"])
    entities = {c.entity_path for c in reader.stream()}
    for pair in ("damper", "disk"):
        for d in ("run_up", "run_down"):
            assert f"{paths.orbit(pair)}/{d}/unfiltered" in entities
            assert f"{paths.orbit(pair)}/{d}/filtered_1x" in entities
            assert f"{paths.orbit(pair)}/{d}/keyphasor" in entities
            assert f"{paths.spectrum(pair)}/{d}" in entities
            assert f"{paths.cascade(pair)}/{d}" in entities
    for name in recording["channels"]:
        assert paths.waveform(name) in entities
        assert f"{paths.polar(name)}/run_up" in entities
    assert paths.ECCENTRICITY in entities and f"{paths.CONTACT}/rub_events" in entities


def test_the_cascade_tensor_names_its_frequency_axis(analyzed):
    """The Rerun cascade's columns are frequency bins: the axis name states the span and the bin
    width of the spectra the session computed (read back from the .rrd)."""
    analysis, rrd = analyzed
    pair = analysis.session.pairs[0].name
    spectra = [r for r in analysis.session.spectra if r.pair == pair and r.direction == "run_up"]
    [tensor] = [row for chunk in RrdReader(rrd).stream() if chunk.entity_path == f"{paths.cascade(pair)}/run_up"
                for row in chunk.to_record_batch().column(1).to_pylist()]
    rows, cols = tensor[0]["shape"]
    assert rows == len(spectra)
    freq = spectra[0].frequency_hz
    kept = freq[np.abs(freq) <= 4.0 * max(r.speed for r in spectra) / (2 * np.pi)]
    assert cols == kept.size
    name = tensor[0]["names"][1]
    lo, hi, step = (float(v) for v in re.match(r"frequency (\S+)\.\.(\S+) Hz, (\S+) Hz/bin", name).groups())
    assert (lo, hi) == pytest.approx((kept[0], kept[-1]), abs=0.05)
    assert step == pytest.approx(freq[1] - freq[0], rel=1e-2)
    assert tensor[0]["names"][0].startswith("speed ") and tensor[0]["names"][0].endswith(f"({rows} spectra)")


def test_rub_events_are_counted(analyzed, recording):
    analysis, _ = analyzed
    contacts = analysis.session.contacts()
    assert contacts.events == recording["events"] == 2
    assert contacts.max_eccentricity_ratio > 0.3


def test_time_series_hold_every_kept_sample(analyzed, recording):
    """Waveforms and forces are sent in batches: every sample the session kept is in the file, once,
    at its time (the last batch is sent at the end of the run)."""
    analysis, rrd = analyzed
    t, _, x = analysis.session.history.waveforms()
    for c, name in enumerate(recording["channels"]):
        times, values = _series(rrd, paths.waveform(name), "sim_time")
        assert times.tolist() == (t * 1e9).astype(np.int64).tolist()
        np.testing.assert_array_equal(values, x[c] * 1e6)
    forces = analysis.session.history.forces
    times, ecc = _series(rrd, paths.ECCENTRICITY, "sim_time")
    assert times.tolist() == [round(f.t * 1e9) for f in forces]
    np.testing.assert_array_equal(ecc, [f.eccentricity_ratio for f in forces])


def test_each_spectrum_is_in_the_file_on_its_static_frequency_axis(analyzed):
    """A spectrum entity holds the frequency axis and colour once, static, and every spectrum the
    session kept as a row of amplitudes at its time (um, read back from the .rrd)."""
    analysis, rrd = analyzed
    for pair in analysis.session.pairs:
        for direction in ("run_up", "run_down"):
            entity = f"{paths.spectrum(pair.name)}/{direction}"
            spectra = [r for r in analysis.session.spectra if r.pair == pair.name and r.direction == direction]
            static, rows = [], []
            for chunk in RrdReader(rrd).stream():
                if chunk.entity_path != entity:
                    continue
                batch = chunk.to_record_batch()
                (static if chunk.is_static else rows).append(batch)
            [axis] = static
            assert "BarChart:values" not in axis.schema.names
            [[abscissa]] = axis.column(axis.schema.names.index("BarChart:abscissa")).to_pylist()
            np.testing.assert_array_equal(abscissa["buffer"], spectra[0].frequency_hz)
            r, g, b = COLORS[direction]
            assert axis.column(axis.schema.names.index("BarChart:color")).to_pylist() == [[(r << 24) | (g << 16) | (b << 8) | 255]]
            assert all("BarChart:abscissa" not in b.schema.names for b in rows)
            times = [t for b in rows for t in b.column(b.schema.names.index("sim_time")).cast(pa.int64()).to_pylist()]
            values = [v[0]["buffer"] for b in rows for v in b.column(b.schema.names.index("BarChart:values")).to_pylist()]
            assert len(values) == len(spectra) > 5
            order = np.argsort(times, kind="stable")
            assert [times[i] for i in order] == [round(s.t * 1e9) for s in spectra]
            for i, s in zip(order, spectra):
                np.testing.assert_array_equal(values[i], s.amplitude * 1e6)
