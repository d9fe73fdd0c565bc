"""A rig recording exported to each format and imported again gives the original analysis.

The re-import rebuilds the shaft angle from the exported keyphasor pulse (its edge is linear over 3
samples, so the pulse time is exact up to the curvature of phi there: alpha (3 / f_s)^2 / 8 =
3e-7 rad at this run's 1 rad/s^2 and 2 kHz, about 5e-8 of a revolution). That resolution, with the
cubic spline's speed between pulses, bounds the agreement: speeds and 1X amplitudes within 1e-6
relative, AF within 1e-5, 1X phase lags within 1e-5 rad. The imported curve also holds the
spin-up that the rig's RAMP set-point left out of the original, so the comparison is over the
original curve's speeds from 2 rad/s above its start; and the last 0.2 rad/s are left out, where
the ramp stops at once (a kink in omega(t), which the spline through the pulses rounds over a
revolution: 5e-6 in speed, 6e-5 in 1X amplitude there; a real machine's speed has no kink).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.daq.channel_map import load_map
from ersfd_rig.daq.exporter import EXPORT_FORMATS, export_recording
from ersfd_rig.daq.importer import import_recording
from ersfd_rig.recording import BagReader

RIG_RECORDING = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"


@pytest.fixture(scope="module")
def original():
    return analyze_recording(RIG_RECORDING, theory=False)


def critical(analysis) -> dict:
    return {c["channel"]: c for c in analysis.summary()["critical_speeds"] if c["direction"] == "both"}


# every format once; the probe units are format-independent, so one format carries "si"
CASES = [(fmt, "si" if fmt == "tdms" else "volts") for fmt in EXPORT_FORMATS]


@pytest.mark.parametrize("fmt,units", CASES)
def test_export_then_import_gives_the_original_analysis(fmt, units, original, tmp_path):
    exported = export_recording(RIG_RECORDING, fmt, tmp_path / f"run.{fmt}", units=units)
    assert exported.blocks == BagReader(RIG_RECORDING).topics["/probes"].message_count
    result = import_recording(exported.output, load_map(exported.map_path), tmp_path / "rec", fmt)
    assert result.defects == []
    again = analyze_recording(tmp_path / "rec", theory=False)
    a, b = critical(original), critical(again)
    assert sorted(a) == sorted(b)
    for channel in a:
        assert b[channel]["speed_rad_s"] == pytest.approx(a[channel]["speed_rad_s"], rel=1e-6)
        assert b[channel]["peak_amplitude_pp_um"] == pytest.approx(a[channel]["peak_amplitude_pp_um"], rel=1e-6)
        assert b[channel]["amplification_factor"] == pytest.approx(a[channel]["amplification_factor"], rel=1e-5)
    ra, rb = original.result, again.result
    keep = (ra.speeds > ra.speeds.min() + 2.0) & (ra.speeds < ra.speeds.max() - 0.2)
    idx = np.searchsorted(rb.speeds, ra.speeds[keep] - 1e-3)   # the same speed cell
    np.testing.assert_allclose(rb.speeds[idx], ra.speeds[keep], rtol=1e-6)
    for ca, cb in zip(ra.channels, rb.channels):
        assert ca.name == cb.name
        np.testing.assert_allclose(cb.amplitude_1x[idx], ca.amplitude_1x[keep], rtol=1e-6)
        dphase = np.angle(np.exp(1j * (cb.phase_1x[idx] - ca.phase_1x[keep])))
        assert np.max(np.abs(dphase)) < 1e-5
