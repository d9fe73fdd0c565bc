"""ProbeMonitor: the overall pk-pk of a known sinusoid, the 1X level and phase of a known vector,
the zone at the block's speed, and STALE after the wall-time limit."""
import math

import numpy as np
import pytest

from ersfd_rig.analysis.probe_monitor import ProbeMonitor
from ersfd_rig.analysis.vibration_zones import ZoneLimits

LIMITS = ZoneLimits(zone_ab=4800.0, zone_bc=9000.0, zone_cd=13200.0, min_speed_rpm=1000.0, alert=1.0, danger=2.0)
FS = 10_000.0
OMEGA = 3600 * 2 * math.pi / 60   # rad/s: boundaries 80 / 150 / 220 um pk-pk


def _feed(monitor, amplitudes, t0, n=200, wall=0.0):
    t = t0 + np.arange(n) / FS
    x = np.array([a * np.sin(OMEGA * t) for a in amplitudes])
    monitor.feed_block(t0, FS, x, np.full(n, OMEGA), wall)


def test_overall_level_is_the_pk_pk_over_the_window_and_judged_at_the_speed():
    m = ProbeMonitor(["a", "b"], LIMITS, window=0.1)
    for k in range(10):                             # 0.2 s of a 60 Hz sine: many whole periods
        _feed(m, [50e-6, 100e-6], 0.02 * k, wall=1.0)
    a, b = m.status(1.5, stale_after=2.0)
    assert a.overall_pp == pytest.approx(100e-6, rel=1e-3) and b.overall_pp == pytest.approx(200e-6, rel=1e-3)
    assert (a.severity.zone, b.severity.zone) == ("B", "C")   # 100 um in [80, 150), 200 um in [150, 220)
    assert not a.stale and a.speed == OMEGA


def test_the_window_forgets_older_blocks():
    m = ProbeMonitor(["a"], LIMITS, window=0.1)
    _feed(m, [300e-6], 0.0)
    for k in range(1, 8):
        _feed(m, [10e-6], 0.02 * k)
    [a] = m.status(0.0, 2.0)
    assert a.overall_pp == pytest.approx(20e-6, rel=1e-3) and a.severity.zone == "A"


def test_1x_level_and_phase_from_the_revolution_vector():
    m = ProbeMonitor(["a"], LIMITS)
    _feed(m, [1e-6], 0.0)
    m.feed_revolution(np.array([30e-6 * np.exp(-1j * math.radians(40.0))]))
    [a] = m.status(0.0, 2.0)
    assert a.amplitude_1x_pp == pytest.approx(60e-6) and math.degrees(a.phase_1x) == pytest.approx(40.0)


def test_stale_when_blocks_stop_and_before_any():
    m = ProbeMonitor(["a"], LIMITS)
    [before] = m.status(0.0, 2.0)
    assert before.stale and before.severity is None
    _feed(m, [1e-6], 0.0, wall=10.0)
    assert not m.status(11.9, 2.0)[0].stale
    assert m.status(12.1, 2.0)[0].stale


def test_output_voltage_outside_the_ok_band_and_a_channel_without_a_probe_voltage():
    """V = gap - S mean(x): -10 V - 7874 V/m x 1 mm = -17.9 V is inside [-18, -2] V, 2 mm (-25.7 V)
    is not; a channel of sensitivity 0 (a displacement channel of a DAQ import) has no voltage to judge."""
    m = ProbeMonitor(["in", "out", "displacement"], LIMITS, gap_voltages=[-10.0, -10.0, 0.0],
                     sensitivities=[7874.0, 7874.0, 0.0], ok_band=(-18.0, -2.0))
    t = np.arange(500) / FS                         # three whole periods: the sine's mean is 0
    wave = 10e-6 * np.sin(OMEGA * t)
    m.feed_block(0.0, FS, np.array([1e-3 + wave, 2e-3 + wave, 2e-3 + wave]), np.full(500, OMEGA), 0.0)
    inside, outside, displacement = m.status(0.0, 2.0)
    assert inside.fault == "" and inside.voltage == pytest.approx(-10.0 - 7.874, abs=1e-3)
    assert "outside its OK band" in outside.fault and outside.voltage == pytest.approx(-10.0 - 15.748, abs=1e-3)
    assert displacement.fault == "" and displacement.voltage is None
