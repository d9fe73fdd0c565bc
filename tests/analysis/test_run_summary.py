"""The run-up summary both ``run-up`` and ``analyze`` print, against numbers worked out by hand."""
import math

import numpy as np
import pytest

from ersfd_rig.analysis.curve_features import CriticalSpeed, SeparationMargin
from ersfd_rig.analysis.run_summary import BOTH, TheoryPeak, margin_range, summarize
from ersfd_rig.analysis.run_up import ChannelCurve, ChannelPeak, RunUpResult, curve_result

W1 = 100.0  # rad/s


def critical(channel, speed, amplitude, af):
    sep = SeparationMargin("below", 100.0 * (160.0 - speed) / 160.0, 16.0, True)
    return CriticalSpeed(channel, speed, amplitude, speed - 3.0, speed + 3.0, af, "two-sided", 90.0, sep)


def hand_made_result(criticals, peaks, speeds=(90.0, 120.0, 150.0)):
    speeds = np.asarray(speeds)
    flat = np.full(speeds.size, 1e-6)
    channels = tuple(ChannelCurve(p.name, flat, flat, flat, flat) for p in peaks)
    return RunUpResult(speeds=speeds, channels=channels, critical_speeds=tuple(criticals), peaks=tuple(peaks),
                       operating_range=(160.0, 185.0), revolutions=370, blocks_received=924, blocks_lost=6,
                       samples_received=924 * 40, t_end=12.5)


def test_figures_of_a_hand_made_result():
    crit = critical("damper_x", 120.0, 5e-5, 20.0)
    result = hand_made_result([crit], [ChannelPeak("damper_x", 120.0, 5e-5, 20.0),
                                       ChannelPeak("disk_x", 150.0, 8e-5, None)])
    s = summarize(result, W1, {"damper_x": TheoryPeak(118.0, 4e-5)})

    assert s.w1_rpm == pytest.approx(100.0 * 60.0 / (2.0 * math.pi), rel=1e-15)   # 954.93 rpm
    assert s.speed_range == (90.0, 150.0) and s.operating_range == (160.0, 185.0)
    [row] = s.critical_speeds
    assert row.direction == BOTH and row.critical is crit
    assert row.omega_1 == pytest.approx(1.2, rel=1e-15)
    assert row.peak_pp_um == pytest.approx(100.0, rel=1e-15)          # 2 x 50 um 0-peak

    damper, disk = s.peaks
    assert damper.speed_rpm == pytest.approx(1145.9155902616465, rel=1e-15)   # 120 x 60 / (2 pi)
    assert damper.omega_1 == pytest.approx(1.2) and damper.amplitude_pp_um == pytest.approx(100.0)
    assert damper.theory_omega_1 == pytest.approx(1.18) and damper.theory_pp_um == pytest.approx(80.0)
    assert damper.speed_error_percent == pytest.approx(100.0 * 2.0 / 118.0, rel=1e-14)   # +1.695 %
    assert damper.amplitude_error_percent == pytest.approx(25.0, rel=1e-14)              # 100 vs 80 um
    assert disk.theory is None and disk.speed_error_percent is None and disk.amplitude_error_percent is None
    assert disk.peak.amplification_factor is None and disk.amplitude_pp_um == pytest.approx(160.0)

    assert (s.revolutions, s.blocks_received, s.blocks_lost) == (370, 924, 6)
    assert s.blocks_published == 930 and s.samples_per_block == 40 and s.samples_lost == 240


def test_direction_rows_follow_the_whole_curve_sorted_by_direction():
    both = hand_made_result([critical("x", 120.0, 5e-5, 20.0)], [ChannelPeak("x", 120.0, 5e-5, 20.0)])
    down = hand_made_result([critical("x", 118.0, 6e-5, 15.0)], [ChannelPeak("x", 118.0, 6e-5, 15.0)])
    up = hand_made_result([critical("x", 121.0, 4e-5, 25.0)], [ChannelPeak("x", 121.0, 4e-5, 25.0)])
    s = summarize(both, W1, directions={"run_up": up, "run_down": down})
    assert s.directions == ("run_down", "run_up")
    assert [(r.direction, r.critical.speed) for r in s.critical_speeds] == [
        (BOTH, 120.0), ("run_down", 118.0), ("run_up", 121.0)]
    assert [r.critical.speed for r in s.critical_speeds_of("run_up")] == [121.0]
    with pytest.raises(ValueError, match="directions"):
        summarize(both, W1, directions={BOTH: up})


def test_zero_theory_amplitude_gives_no_error_and_bad_w1_is_named():
    result = hand_made_result([], [ChannelPeak("x", 120.0, 5e-5, None)])
    [p] = summarize(result, W1, {"x": TheoryPeak(120.0, 0.0)}).peaks
    assert p.amplitude_error_percent is None and p.speed_error_percent == 0.0
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="w1"):
            summarize(result, bad)


def test_empty_result_has_no_speed_range_and_no_rows():
    empty = np.zeros(0)
    result = curve_result(empty, [ChannelCurve("x", empty, empty, empty, empty)], None)
    s = summarize(result, W1)
    assert s.speed_range is None and s.critical_speeds == () and s.peaks == ()
    assert s.blocks_published == 0 and s.samples_per_block == 0


def test_curve_of_a_single_dof_resonance_gives_its_peak_and_q():
    # steady SDOF unbalance response r^2 / |1 - r^2 + 2 i zeta r|, r = w / wn: the peak of r^2|H| lies at
    # wn / sqrt(1 - 2 zeta^2) and the half-power amplification factor is 1 / (2 zeta) for light damping
    wn, zeta = 120.0, 0.02
    speeds = np.arange(100.0, 140.0, 0.1)
    r = speeds / wn
    h = 100e-6 * r * r / (1.0 - r * r + 2j * zeta * r)
    flat = np.full(speeds.size, 1e-6)
    resonant = ChannelCurve("x", np.abs(h), np.mod(-np.angle(h), 2 * np.pi), flat, flat)
    still = ChannelCurve("y", np.linspace(1e-6, 2e-6, speeds.size), flat, flat, flat)
    result = curve_result(speeds, [resonant, still], (160.0, 185.0), revolutions=5, blocks_received=7,
                             blocks_lost=1, samples_received=1400, t_end=3.0)
    [crit] = result.critical_speeds
    assert crit.channel == "x"
    assert crit.speed == pytest.approx(wn / math.sqrt(1.0 - 2.0 * zeta**2), rel=2e-4)
    assert crit.amplification_factor == pytest.approx(1.0 / (2.0 * zeta), rel=0.03)
    assert crit.separation.position == "below"
    x, y = result.peaks
    assert (x.speed, x.amplitude, x.amplification_factor) == (crit.speed, crit.peak_amplitude, crit.amplification_factor)
    assert (y.speed, y.amplitude, y.amplification_factor) == (speeds[-1], 2e-6, None)   # no peak: the largest point
    assert (result.revolutions, result.blocks_received, result.blocks_lost, result.samples_received,
            result.t_end) == (5, 7, 1, 1400, 3.0)
    with pytest.raises(ValueError, match="channels: x"):
        curve_result(speeds[:-1], [resonant], None)


def test_margin_range_is_none_without_an_operating_range():
    assert margin_range([0.0, 0.0]) is None
    assert margin_range((160, 185)) == (160.0, 185.0)
