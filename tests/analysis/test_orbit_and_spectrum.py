"""Probe rotation, forward/backward 1X and the full spectrum of probe pairs."""

import numpy as np
import pytest

from ersfd_rig.analysis.order_tracking import track_orders
from ersfd_rig.analysis.orbit import forward_backward, probes_to_machine_xy
from ersfd_rig.analysis.spectrum import cascade, full_spectrum, periodic_hann

FS = 10_000.0  # Hz
R = 30e-6  # m, orbit radius


def constant_speed(omega, duration):
    t = np.arange(0.0, duration, 1.0 / FS)
    return t, omega * t, np.full_like(t, omega)


@pytest.mark.parametrize("theta_a, theta_b", [(np.pi / 4, 3 * np.pi / 4), (np.deg2rad(30), np.deg2rad(100))])
def test_probe_readings_rotate_back_to_machine_xy(theta_a, theta_b):
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(2, 50)) * 1e-5
    read_a = x * np.cos(theta_a) + y * np.sin(theta_a)
    read_b = x * np.cos(theta_b) + y * np.sin(theta_b)
    gx, gy = probes_to_machine_xy(read_a, read_b, theta_a, theta_b)
    assert np.max(np.abs(gx - x)) < 1e-18 and np.max(np.abs(gy - y)) < 1e-18  # m, rounding
    # linear, so complex nX vectors rotate the same way
    vx, vy = 3e-6 * np.exp(-0.4j), 5e-6 * np.exp(-2.0j)
    va, vb = (vx * np.cos(th) + vy * np.sin(th) for th in (theta_a, theta_b))
    cx, cy = probes_to_machine_xy(va, vb, theta_a, theta_b)
    assert abs(cx - vx) < 1e-18 and abs(cy - vy) < 1e-18


def test_parallel_probes_are_rejected():
    with pytest.raises(ValueError, match="^theta_b:"):
        probes_to_machine_xy(np.zeros(3), np.zeros(3), 0.3, 0.3 + np.pi)


@pytest.mark.parametrize("sense", [+1, -1])
def test_tracked_circular_orbit_is_forward_or_backward(sense):
    t, phi, omega = constant_speed(100.0, 1.0)
    lag = 0.8
    x = R * np.cos(phi - lag)
    y = sense * R * np.sin(phi - lag)
    res = track_orders(t, phi, omega, np.vstack([x, y]), orders=(1,))
    comp = forward_backward(res.vectors[:, 0, 0], res.vectors[:, 1, 0])
    big, small = (comp.forward, comp.backward) if sense > 0 else (comp.backward, comp.forward)
    # tolerance 1e-6 of R (trapezoid error of the track is ~1e-7 R)
    assert np.max(np.abs(np.abs(big) - R)) < 1e-6 * R
    assert np.max(np.abs(small)) < 1e-6 * R
    assert np.all(comp.is_forward == (sense > 0))


def test_ellipse_axes_from_forward_and_backward_components():
    t, phi, omega = constant_speed(120.0, 0.5)
    a, b, tilt = 40e-6, 15e-6, 0.6  # semi-axes (m) and orientation (rad), forward precession
    u, v = a * np.cos(phi), b * np.sin(phi)
    x = u * np.cos(tilt) - v * np.sin(tilt)
    y = u * np.sin(tilt) + v * np.cos(tilt)
    res = track_orders(t, phi, omega, np.vstack([x, y]), orders=(1,))
    comp = forward_backward(res.vectors[:, 0, 0], res.vectors[:, 1, 0])
    assert np.allclose(comp.semi_major, a, rtol=1e-6) and np.allclose(comp.semi_minor, b, rtol=1e-6)
    assert np.allclose(np.abs(comp.forward), (a + b) / 2, rtol=1e-6)
    assert np.allclose(np.abs(comp.backward), (a - b) / 2, rtol=1e-6)


def on_bin_tone(n, bin_index):
    t = np.arange(n) / FS
    return t, bin_index * FS / n  # Hz


@pytest.mark.parametrize("sense", [+1, -1])
def test_full_spectrum_of_circular_orbits_on_the_right_side(sense):
    n = 4096
    t, f = on_bin_tone(n, 41)
    z = R * np.exp(sense * 2j * np.pi * f * t + 0.3j)
    spec = full_spectrum(z.real, z.imag, FS)
    # Hann on-bin: exact amplitude (tolerance 1e-9 R), nothing on the mirror side (1e-9 R)
    assert abs(spec.amplitude_at(sense * f) - R) < 1e-9 * R
    assert spec.amplitude_at(-sense * f) < 1e-9 * R
    assert spec.frequency_hz[np.argmax(spec.amplitude)] == pytest.approx(sense * f)
    assert np.allclose(spec.angular_frequency, 2 * np.pi * spec.frequency_hz)


def test_line_orbit_splits_evenly_and_flattop_handles_off_bin_tones():
    n = 4096
    t, f = on_bin_tone(n, 41)
    f_off = f + 0.37 * FS / n  # between bins
    x = R * np.cos(2 * np.pi * f_off * t)
    spec = full_spectrum(x, np.zeros(n), FS, window="flattop")
    # a straight line is half forward, half backward; flat-top scalloping < 1e-3 (tolerance)
    assert abs(spec.amplitude_at(f_off) / (R / 2) - 1) < 1e-3
    assert abs(spec.amplitude_at(-f_off) / (R / 2) - 1) < 1e-3


def test_cascade_follows_1x_through_a_run_up():
    duration, w0, w1 = 8.0, 60.0, 300.0
    t = np.arange(0.0, duration, 1.0 / FS)
    alpha = (w1 - w0) / duration
    omega = w0 + alpha * t
    phi = w0 * t + 0.5 * alpha * t**2
    z = R * np.exp(1j * phi)  # forward 1X circle
    cas = cascade(t, omega, z.real, z.imag, n_fft=4096, window="flattop")
    assert np.all(np.diff(cas.speeds) > 0) and cas.amplitude.shape == (len(cas.speeds), 4096)
    df = FS / 4096
    for speed, row in zip(cas.speeds, cas.amplitude):
        f_peak = cas.frequency_hz[np.argmax(row)]
        assert abs(f_peak - speed / (2 * np.pi)) <= df  # at 1X, forward (within one bin)
        # the 1X sweeps ~0.3 Hz inside a segment: 2 % amplitude tolerance
        assert abs(row.max() / R - 1) < 0.02
    ords = cas.orders[np.arange(len(cas.speeds)), np.argmax(cas.amplitude, axis=1)]
    assert np.all(np.abs(ords - 1.0) <= 2 * np.pi * df / cas.speeds)  # 1X within one bin
    thinned = cascade(t, omega, z.real, z.imag, n_fft=1024, speed_step=20.0)
    assert np.all(np.diff(thinned.speeds) >= 20.0)


@pytest.mark.parametrize("n", [2, 7, 256, 1000])
def test_the_default_hann_window_is_scipys(n):
    """The closed-form periodic Hann equals scipy.signal's (DFT-even, fftbins=True) to rounding."""
    from scipy.signal import get_window

    np.testing.assert_allclose(periodic_hann(n), get_window("hann", n, fftbins=True), rtol=0, atol=1e-15)


def test_spectrum_bad_input():
    t = np.arange(1000) / FS
    with pytest.raises(ValueError, match="^y:"):
        full_spectrum(np.zeros(10), np.zeros(9), FS)
    with pytest.raises(ValueError, match="^x:"):
        full_spectrum(np.array([0.0, np.nan]), np.zeros(2), FS)
    with pytest.raises(ValueError, match="^sample_rate:"):
        full_spectrum(np.zeros(10), np.zeros(10), -1.0)
    with pytest.raises(ValueError, match="^window:"):
        full_spectrum(np.zeros(10), np.zeros(10), FS, window="nope")
    uneven = t.copy()
    uneven[500] += 1e-5
    with pytest.raises(ValueError, match="^t:"):
        cascade(uneven, np.ones(1000), np.zeros(1000), np.zeros(1000), n_fft=256)
    with pytest.raises(ValueError, match="^n_fft:"):
        cascade(t, np.ones(1000), np.zeros(1000), np.zeros(1000), n_fft=5000)
    with pytest.raises(ValueError, match="^omega:"):
        cascade(t, np.ones(999), np.zeros(1000), np.zeros(1000), n_fft=256)
