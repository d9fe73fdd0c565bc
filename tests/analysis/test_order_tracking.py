"""Order tracking against synthetic probe signals of known nX amplitude and phase."""

import numpy as np
import pytest

from ersfd_rig.analysis.order_tracking import (
    OrderTracker,
    OrderTrackResult,
    slow_roll_runout,
    track_orders,
)

FS = 10_000.0  # Hz


def ramp(w0, w1, duration, phi0=0.0):
    """Linear speed ramp: t (s), phi (rad), omega (rad/s) sampled at FS."""
    t = np.arange(0.0, duration, 1.0 / FS)
    alpha = (w1 - w0) / duration
    return t, phi0 + w0 * t + 0.5 * alpha * t**2, w0 + alpha * t


# two channels: (1X amplitude m, 1X lag rad, 2X amplitude m, 2X lag rad)
CHANNELS = [(80e-6, 0.7, 25e-6, 2.1), (40e-6, 5.9, 10e-6, 4.0)]


def probe_signals(phi):
    return np.vstack(
        [a1 * np.cos(phi - p1) + a2 * np.cos(2 * phi - p2) + 3e-6 for a1, p1, a2, p2 in CHANNELS]
    )


def streamed(t, phi, omega, x, block_lengths):
    tracker = OrderTracker(x.shape[0], orders=(1, 2))
    parts, i = [], 0
    for n in block_lengths:
        parts.append(tracker.update(t[i:i + n], phi[i:i + n], omega[i:i + n], x[:, i:i + n]))
        i += n
    assert i == t.size
    return OrderTrackResult.concatenate(parts)


def angle_error(a_rad, b_rad):
    return np.abs(np.angle(np.exp(1j * (a_rad - b_rad))))


def test_ramp_recovers_amplitude_and_phase_batch_and_streaming():
    t, phi, omega = ramp(50.0, 150.0, 4.0)
    x = probe_signals(phi)
    batch = track_orders(t, phi, omega, x)
    assert len(batch) == int(phi[-1] // (2 * np.pi))  # every whole revolution, from phi = 0
    for c, (a1, p1, a2, p2) in enumerate(CHANNELS):
        for k, (amp, lag) in enumerate([(a1, p1), (a2, p2)]):
            # tolerance (brief): 1e-3 relative amplitude, 1e-3 rad phase
            assert np.max(np.abs(batch.amplitude_0pk[:, c, k] / amp - 1)) < 1e-3
            assert np.allclose(batch.amplitude_pp[:, c, k], 2 * batch.amplitude_0pk[:, c, k])
            assert np.max(angle_error(np.deg2rad(batch.phase_lag_deg[:, c, k]), lag)) < 1e-3

    stream = streamed(t, phi, omega, x, [200] * (t.size // 200))
    assert np.array_equal(stream.revolution, batch.revolution)
    assert np.array_equal(stream.samples, batch.samples)
    # the same revolutions to rounding: 1e-12 of the largest amplitude, 1e-12 s, 1e-12 rad/s
    assert np.max(np.abs(stream.vectors - batch.vectors)) < 1e-12 * 80e-6
    assert np.max(np.abs(stream.t_mid - batch.t_mid)) < 1e-12
    assert np.max(np.abs(stream.omega_mean - batch.omega_mean)) < 1e-9


def test_ragged_blocks_including_empty_and_single_samples_match_batch():
    t, phi, omega = ramp(60.0, 140.0, 1.5, phi0=1.234)
    x = probe_signals(phi)
    batch = track_orders(t, phi, omega, x)
    rng = np.random.default_rng(3)
    lengths = []
    while sum(lengths) < t.size:
        lengths.append(int(rng.choice([0, 1, 2, 7, 200, 1333])))
    lengths[-1] -= sum(lengths) - t.size
    stream = streamed(t, phi, omega, x, lengths)
    assert np.array_equal(stream.revolution, batch.revolution)
    assert np.max(np.abs(stream.vectors - batch.vectors)) < 1e-12 * 80e-6
    # phi starts mid-revolution: the partial revolution 0 is dropped, revolution 1 is first
    assert batch.revolution[0] == 1


def test_mean_speed_and_mid_time_of_each_revolution():
    t, phi, omega = ramp(50.0, 150.0, 2.0)
    res = track_orders(t, phi, omega, probe_signals(phi))
    alpha = 50.0
    # exact keyphasor times of a linear ramp: phi(t) = 2 pi m
    t_key = (-50.0 + np.sqrt(50.0**2 + 2 * alpha * 2 * np.pi * np.arange(len(res) + 1))) / alpha
    t_a, t_b = t_key[:-1], t_key[1:]
    # time average of a linear omega(t) over [t_a, t_b] is exactly 2 pi / (t_b - t_a)
    assert np.max(np.abs(res.omega_mean / (2 * np.pi / (t_b - t_a)) - 1)) < 1e-7
    assert np.max(np.abs(res.t_mid - 0.5 * (t_a + t_b))) < 1e-7  # s (interpolated boundaries)


def test_integrating_over_angle_removes_the_sample_weighting_bias():
    """Averaging over samples (not angle) weights slow parts of a revolution more; with a hard
    ramp that bias exceeds the 1e-3 tolerance, and the angle integral must not show it."""
    t, phi, omega = ramp(20.0, 200.0, 2.0)
    x = probe_signals(phi)[:1]
    res = track_orders(t, phi, omega, x, orders=(1,))
    a1 = CHANNELS[0][0]
    assert np.max(np.abs(res.amplitude_0pk[:, 0, 0] / a1 - 1)) < 1e-3
    m = 1  # a slow, strongly accelerating early revolution
    inside = (phi >= 2 * np.pi * m) & (phi < 2 * np.pi * (m + 1))
    naive = 2 * np.mean(x[0, inside] * np.exp(-1j * phi[inside]))
    assert abs(abs(naive) / a1 - 1) > 1e-3


def test_phase_lag_is_angle_from_keyphasor_to_next_positive_peak():
    """Hand-built: sin(phi) peaks 90 deg after the keyphasor, -cos(phi) 180 deg, and a 2X
    cos(2 (phi - 30 deg)) peaks 30 deg of shaft rotation after it (60 deg of 2X)."""
    t = np.arange(0.0, 1.0, 1.0 / FS)
    phi = 100.0 * t
    x = np.vstack([np.sin(phi), -np.cos(phi), 0.2 * np.cos(2 * (phi - np.deg2rad(30.0)))]) * 1e-5
    res = track_orders(t, phi, np.full_like(t, 100.0), x, orders=(1, 2))
    assert np.allclose(res.phase_lag_deg[:, 0, 0], 90.0, atol=1e-3)
    assert np.allclose(res.phase_lag_deg[:, 1, 0], 180.0, atol=1e-3)
    assert np.allclose(res.phase_lag_deg[:, 2, 1], 60.0, atol=1e-3)
    # independent check on the raw samples: the shaft angle of the largest sample of each
    # revolution (tolerance: one sample = 0.01 rad = 0.57 deg)
    for m in res.revolution:
        inside = (phi >= 2 * np.pi * m) & (phi < 2 * np.pi * (m + 1))
        peak_angle = np.rad2deg(phi[inside][np.argmax(x[0, inside])] - 2 * np.pi * m)
        assert abs(peak_angle - res.phase_lag_deg[m, 0, 0]) < 0.6


def test_phase_lag_stays_in_0_360():
    t = np.arange(0.0, 0.5, 1.0 / FS)
    phi = 100.0 * t
    res = track_orders(t, phi, np.full_like(t, 100.0), np.cos(phi)[None] * 1e-5, orders=(1,))
    lag = res.phase_lag_deg
    assert np.all((lag >= 0.0) & (lag < 360.0))
    assert np.all(np.minimum(lag, 360.0 - lag) < 1e-3)  # a cosine has zero lag


def test_record_starting_exactly_on_a_keyphasor_keeps_revolution_zero():
    t, phi, omega = ramp(100.0, 100.0, 0.2)
    res = track_orders(t, phi, omega, probe_signals(phi))
    assert res.revolution[0] == 0 and phi[0] == 0.0
    assert np.all(np.diff(res.revolution) == 1)


def test_slow_roll_compensation_leaves_the_dynamic_response():
    """Runout R (fixed to the shaft, speed independent) plus a dynamic 1X D(w) = c w^2 e^{-i psi}.
    After subtracting the vector measured at slow roll only D(w) - D(w_sr) remains."""
    t = np.arange(0.0, 7.0, 1.0 / FS)
    ramping = np.clip(t - 3.0, 0.0, None)  # 3 s slow roll at 8 rad/s, then 30 rad/s^2
    omega = 8.0 + 30.0 * ramping
    phi = 8.0 * t + 15.0 * ramping**2
    runout = 12e-6 * np.exp(-1j * 1.1)
    c, psi = 2e-9, 0.4
    dyn = c * omega**2 * np.exp(-1j * psi)
    x = np.real((runout + dyn) * np.exp(1j * phi))[None]
    res = track_orders(t, phi, omega, x, orders=(1,))
    sr = slow_roll_runout(res, slow_roll_speed=8.0, tolerance=0.1)
    sel = np.abs(res.omega_mean - 8.0) <= 0.8
    expected_sr = runout + c * np.mean(res.omega_mean[sel] ** 2) * np.exp(-1j * psi)
    assert abs(sr[0, 0] - expected_sr) < 1e-3 * abs(runout)  # revolution means of w^2 vs w_mean^2
    comp = res.compensated(sr)
    # linearity: the compensated track equals the track of the dynamic part alone minus its
    # slow-roll value, up to the trapezoid error of tracking the runout at speed (~1e-7 of it;
    # tolerance 1e-6 of the runout)
    dyn_only = track_orders(t, phi, omega, np.real(dyn * np.exp(1j * phi))[None], orders=(1,))
    expected = dyn_only.vectors[:, 0, 0] - dyn_only.vectors[sel, 0, 0].mean()
    assert np.max(np.abs(comp.vectors[:, 0, 0] - expected)) < 1e-6 * abs(runout)
    # physics: what is left is c (w^2 - w_sr^2) e^{-i psi}. Tolerance 1 %: D grows by
    # c 2 alpha 2 pi per revolution, and a linear drift over the revolution leaks
    # ~ that / (2 pi) into the 1X vector (here ~6e-8 m against 7e-6..3e-5 m).
    fast = res.omega_mean > 60.0
    physical = c * (res.omega_mean[fast] ** 2 - np.mean(res.omega_mean[sel] ** 2)) * np.exp(-1j * psi)
    assert np.max(np.abs(comp.vectors[fast, 0, 0] - physical) / np.abs(physical)) < 1e-2
    with pytest.raises(ValueError, match="slow_roll_speed"):
        slow_roll_runout(res, slow_roll_speed=500.0)


def test_bode_curve_of_one_channel_and_order():
    t, phi, omega = ramp(50.0, 150.0, 1.0)
    res = track_orders(t, phi, omega, probe_signals(phi), channel_names=["x_d", "y_d"])
    bode = res.bode("y_d", order=2)
    assert bode.channel == "y_d 2X"
    assert np.allclose(bode.amplitude, res.amplitude_0pk[:, 1, 1])
    assert np.allclose(bode.speeds, res.omega_mean)
    with pytest.raises(ValueError, match="order"):
        res.bode(0, order=3)
    with pytest.raises(ValueError, match="channel"):
        res.bode("z")
    d = res.to_dict()
    assert len(d["amplitude_0pk_m"]) == len(res) and d["orders"] == [1, 2]


@pytest.mark.parametrize(
    "change, name",
    [
        (lambda a: a.update(phi=a["phi"][:-1]), "phi"),
        (lambda a: a.update(omega=a["omega"][:-1]), "omega"),
        (lambda a: a.update(channels=a["channels"][:, :-1]), "channels"),
        (lambda a: a.update(channels=a["channels"][0]), "channels"),
        (lambda a: a["phi"].__setitem__(500, a["phi"][400]), "phi"),
        (lambda a: a["t"].__setitem__(10, a["t"][9]), "t"),
        (lambda a: a["channels"].__setitem__((1, 77), np.nan), "channels"),
        (lambda a: a["omega"].__setitem__(3, np.inf), "omega"),
        (lambda a: a["phi"].__setitem__(3, np.nan), "phi"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(change, name):
    t, phi, omega = ramp(50.0, 60.0, 0.1)
    args = {"t": t.copy(), "phi": phi.copy(), "omega": omega.copy(), "channels": probe_signals(phi)}
    change(args)
    with pytest.raises(ValueError, match=rf"^{name}:"):
        OrderTracker(2).update(**args)


def test_blocks_must_continue_forwards():
    t, phi, omega = ramp(50.0, 60.0, 0.1)
    x = probe_signals(phi)
    tracker = OrderTracker(2)
    tracker.update(t[:500], phi[:500], omega[:500], x[:, :500])
    with pytest.raises(ValueError, match="^t:"):
        tracker.update(t[400:], phi[400:], omega[400:], x[:, 400:])
    with pytest.raises(ValueError, match="^channels:"):
        tracker.update(t[500:], phi[500:], omega[500:], x[:1, 500:])
    with pytest.raises(ValueError, match="^orders:"):
        OrderTracker(2, orders=(1, 0))


# --- the numba kernels against the numpy reference --------------------------------------------

def varying_speed_record(duration=1.5, fs=FS):
    """A run-up from 20 to 1000 rad/s with a 4 Hz speed wobble: from 500 samples per revolution down
    to 63, so blocks of 200 samples complete none, one or several revolutions. Six channels: 1X and
    2X with noise, and one channel that is exactly zero."""
    t = 3.0 + np.arange(int(duration * fs)) / fs
    tau = t - t[0]
    omega = 20.0 + 980.0 * (tau / duration) ** 2 + 15.0 * np.sin(2 * np.pi * 4.0 * tau)
    phi = 0.77 + np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / fs)))
    rng = np.random.default_rng(11)
    x = np.vstack([a * np.cos(phi - p) + 0.3 * a * np.cos(2 * phi - 2 * p) + 1e-7 * rng.standard_normal(t.size)
                   for a, p in [(8e-5, 0.3), (5e-5, 1.9), (2e-5, 4.0), (1e-4, 5.5), (3e-6, 2.2)]])
    return t, phi, omega, np.vstack([x, np.zeros(t.size)])


def fed_in_blocks(tracker, record, lengths):
    t, phi, omega, x = record
    parts, i = [], 0
    for n in lengths:
        parts.append(tracker.update(t[i:i + n], phi[i:i + n], omega[i:i + n], x[:, i:i + n]))
        i += n
    return parts


@pytest.mark.parametrize("lengths", ["1", "7", "200", "10000", "mixed"])
def test_kernels_equal_the_numpy_reference_block_by_block(lengths):
    """Revolutions, samples exactly; t_mid, omega_mean, vectors to 1e-12 of the largest value of each
    (the kernel does numpy's operations in numpy's order: on this platform they agree bit for bit)."""
    from ersfd_rig.analysis.order_tracking import _NumpyOrderTracker

    record = varying_speed_record()
    size = record[0].size
    if lengths == "mixed":
        rng = np.random.default_rng(5)
        blocks = [int(n) for n in rng.choice([0, 1, 2, 7, 200, 1333, 10000], size=400)]
    else:
        blocks = [int(lengths)] * (size // int(lengths) + 1)
    ends = np.minimum(np.cumsum(blocks), size)
    blocks = np.diff(ends, prepend=0)
    fast = fed_in_blocks(OrderTracker(6, orders=(1, 2, 3)), record, blocks)
    ref = fed_in_blocks(_NumpyOrderTracker(6, orders=(1, 2, 3)), record, blocks)
    per_block = [len(p) for p in ref]
    assert [len(p) for p in fast] == per_block
    if lengths in ("200", "mixed"):
        assert 0 in per_block and max(per_block) >= 2     # blocks that close none and several
    a, b = OrderTrackResult.concatenate(fast), OrderTrackResult.concatenate(ref)
    assert len(b) > 75
    assert np.array_equal(a.revolution, b.revolution) and np.array_equal(a.samples, b.samples)
    for name in ("t_mid", "omega_mean", "vectors"):
        got, want = getattr(a, name), getattr(b, name)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want)), name


def test_kernels_raise_what_the_reference_raises():
    from ersfd_rig.analysis.order_tracking import _NumpyOrderTracker

    t = np.arange(0.0, 0.05, 1.0 / FS)
    phi = 300.0 * t     # 0.03 rad per sample, then a jump past two keyphasor events
    phi[300:] += 4.0 * np.pi
    x = probe_signals(phi)
    messages = []
    for cls in (OrderTracker, _NumpyOrderTracker):
        tracker = cls(2)
        tracker.update(t[:200], phi[:200], t[:200] * 0 + 300.0, x[:, :200])
        with pytest.raises(ValueError, match="^phi: advances past two keyphasor events") as err:
            tracker.update(t[200:], phi[200:], t[200:] * 0 + 300.0, x[:, 200:])
        messages.append(str(err.value))
    assert messages[0] == messages[1]


def test_lists_and_strided_arrays_give_what_contiguous_arrays_give():
    t, phi, omega = ramp(50.0, 90.0, 0.5)
    x = probe_signals(phi)
    wide = np.repeat(x, 2, axis=0)[::2]    # the same values, every other row of a wider array
    assert np.array_equal(wide, x) and not wide.flags.c_contiguous
    ref = track_orders(t, phi, omega, x)
    for args in [(t.tolist(), phi.tolist(), omega.tolist(), x.tolist()), (t, phi, omega, wide)]:
        res = track_orders(*args)
        assert np.array_equal(res.vectors, ref.vectors) and np.array_equal(res.t_mid, ref.t_mid)


def test_compile_kernels_leaves_trackers_unchanged():
    """The node's warm-up runs on its own tracker: a tracker made before it gives the same result."""
    from ersfd_rig.analysis.order_tracking import OrderTracker, compile_kernels

    t = np.arange(2000) / 1000.0
    phi = 50.0 * t
    x = np.vstack([1e-5 * np.cos(phi - 0.4)])
    before = OrderTracker(1)
    compile_kernels()
    a = before.update(t, phi, np.full(t.size, 50.0), x)
    b = OrderTracker(1).update(t, phi, np.full(t.size, 50.0), x)
    np.testing.assert_array_equal(a.vectors, b.vectors)
    np.testing.assert_allclose(np.abs(a.vectors[:, 0, 0]), 1e-5, rtol=1e-3)
