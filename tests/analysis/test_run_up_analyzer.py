"""RunUpAnalyzer (the analysis node's ROS-free core) on synthetic probe blocks."""
import numpy as np
import pytest

from ersfd_rig.analysis.run_up import RunUpAnalyzer

FS = 10_000.0   # Hz
BLOCK = 200     # samples per block (20 ms)


def blocks(duration, w_start, w_end, signal, n_channels):
    """Linear speed ramp w_start -> w_end (rad/s) over duration (s), cut into 20 ms blocks."""
    t = np.arange(0.0, duration, 1.0 / FS)
    alpha = (w_end - w_start) / duration
    omega = w_start + alpha * t
    phi = w_start * t + 0.5 * alpha * t * t
    x = signal(phi, omega)
    for seq, i in enumerate(range(0, t.size, BLOCK)):
        s = slice(i, i + BLOCK)
        yield dict(t0=t[i], sample_rate=FS, displacements=x[:, s], shaft_angles=phi[s],
                   shaft_speeds=omega[s], sequence=seq)


def test_1x_amplitude_and_phase_of_a_ramped_synthetic_signal():
    # amplitude varies with speed (a known Bode curve), phase lag fixed per channel
    lags = (0.7, 5.9)

    def amplitude(omega):
        return 50e-6 * (1.0 + 0.01 * (omega - 100.0))

    def signal(phi, omega):
        a = amplitude(omega)
        return np.vstack([a * np.cos(phi - lags[0]) + 8e-6 * np.cos(2 * phi - 1.0),
                          0.5 * a * np.cos(phi - lags[1])])

    an = RunUpAnalyzer(["a", "b"], speed_resolution=0.5)
    for b in blocks(20.0, 90.0, 110.0, signal, 2):
        an.feed(**b)
    res = an.result()
    assert res.blocks_lost == 0 and res.blocks_received == 1000 and res.samples_received == 200_000
    assert res.revolutions > 300 and res.speeds.size == 40   # 90..110 rad/s on a 0.5 rad/s grid
    a, b = res.channel("a"), res.channel("b")
    expected = amplitude(res.speeds)   # linear in omega: the cell mean equals the value at the mean speed
    np.testing.assert_allclose(a.amplitude_1x, expected, rtol=1e-3)
    np.testing.assert_allclose(b.amplitude_1x, 0.5 * expected, rtol=1e-3)
    np.testing.assert_allclose(a.phase_1x, lags[0], atol=1e-3)
    np.testing.assert_allclose(b.phase_1x, lags[1], atol=1e-3)
    np.testing.assert_allclose(a.amplitude_2x, 8e-6, rtol=1e-3)
    np.testing.assert_allclose(a.phase_2x, 1.0, atol=1e-3)


def test_resonance_peak_af_and_margin_of_a_single_dof_run_up():
    # steady SDOF unbalance response |H| = r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2), r = w / wn
    wn, zeta = 120.0, 0.02

    def response(omega):
        r = omega / wn
        return r * r / (1.0 - r * r + 2j * zeta * r)

    def signal(phi, omega):
        h = 100e-6 * response(omega)   # x = Re(h e^{i phi})
        return np.vstack([np.abs(h) * np.cos(phi + np.angle(h))])

    an = RunUpAnalyzer(["x"], operating_range=(160.0, 185.0))
    for b in blocks(30.0, 100.0, 140.0, signal, 1):
        an.feed(**b)
    [crit] = an.result().critical_speeds
    w_peak = wn / np.sqrt(1.0 - 2.0 * zeta**2)        # peak of r^2 |H|
    assert crit.speed == pytest.approx(w_peak, rel=2e-4)
    assert crit.amplification_factor == pytest.approx(1.0 / (2.0 * zeta), rel=0.03)
    assert crit.separation.position == "below"
    assert crit.separation.margin_percent == pytest.approx(100 * (160.0 - crit.speed) / 160.0)
    [peak] = an.result().peaks
    assert peak.amplitude == pytest.approx(crit.peak_amplitude)


def test_sequence_gap_counts_lost_blocks_and_restarts_tracking():
    def signal(phi, omega):
        return np.vstack([20e-6 * np.cos(phi - 2.0)])

    an = RunUpAnalyzer(["x"])
    for b in blocks(4.0, 100.0, 100.0 + 1e-9, signal, 1):
        if b["sequence"] in (50, 51, 52):
            continue
        an.feed(**b)
    res = an.result()
    assert res.blocks_lost == 3 and res.blocks_received == 197
    np.testing.assert_allclose(res.channel("x").amplitude_1x, 20e-6, rtol=1e-6)
    an.reset()
    assert an.result().revolutions == 0 and an.result().speeds.size == 0


def test_bad_block_is_rejected_with_its_name():
    an = RunUpAnalyzer(["x", "y"])
    with pytest.raises(ValueError, match="displacements: has 1 channels"):
        an.feed(0.0, FS, np.zeros((1, 10)), np.zeros(10), np.zeros(10))
    with pytest.raises(ValueError, match="sample_rate"):
        an.feed(0.0, -1.0, np.zeros((2, 10)), np.zeros(10), np.zeros(10))
    with pytest.raises(ValueError, match="displacements: must be finite"):
        an.feed(0.0, FS, np.full((2, 10), np.nan), np.zeros(10), np.zeros(10))


def test_updates_carry_exactly_the_changed_cells():
    """Replacing cells with each take_update() as they come rebuilds curve() exactly; the
    sequence counts from 0 per curve, and reset starts a new one."""
    def signal(phi, omega):
        return np.vstack([40e-6 * np.cos(phi - 0.3), 20e-6 * np.cos(2 * phi)])

    an = RunUpAnalyzer(["a", "b"], speed_resolution=0.5)
    assert an.take_update() is None                     # nothing fed, nothing changed
    held, sequences, sizes = {}, [], []
    for b in blocks(4.0, 90.0, 100.0, signal, 2):
        an.feed(**b)
        update = an.take_update()
        if update is None:
            continue
        sequences.append(update.sequence)
        sizes.append(update.cells.size)
        assert update.t_end == pytest.approx(b["t0"] + (BLOCK - 1) / FS, abs=1e-12)
        for j, cell in enumerate(update.cells.tolist()):
            assert np.floor(update.speeds[j] / 0.5) == cell
            held[cell] = (update.speeds[j], update.counts[j], [c.amplitude_1x[j] for c in update.channels],
                          [c.phase_2x[j] for c in update.channels])
    assert an.take_update() is None                     # taken: nothing changed since
    assert sequences == list(range(len(sequences))) and len(sequences) > 50
    assert max(sizes) <= 2                              # one block of a ramp touches one or two cells
    speeds, channels = an.curve()
    cells = sorted(held)
    np.testing.assert_array_equal([held[c][0] for c in cells], speeds)
    assert sum(held[c][1] for c in cells) == an.revolutions
    for k, ch in enumerate(channels):
        np.testing.assert_array_equal([held[c][2][k] for c in cells], ch.amplitude_1x)
        np.testing.assert_array_equal([held[c][3][k] for c in cells], ch.phase_2x)
    an.reset()
    assert an.take_update() is None
    for b in blocks(0.5, 90.0, 91.0, signal, 2):
        an.feed(**b)
    assert an.take_update().sequence == 0               # a new curve's first update


def test_curve_cells_are_the_whole_curve_at_those_cells():
    """curve_cells(keys) and mean_speeds(keys) give curve()'s values at those cells, exactly."""
    def signal(phi, omega):
        return np.vstack([40e-6 * np.cos(phi - 0.3) + 5e-6 * np.cos(2 * phi), 20e-6 * np.cos(phi + 1.0)])

    an = RunUpAnalyzer(["a", "b"], speed_resolution=0.5)
    for b in blocks(3.0, 90.0, 100.0, signal, 2):
        an.feed(**b)
    speeds, channels = an.curve()
    keys = an.cell_keys()
    assert len(keys) == speeds.size > 10
    np.testing.assert_array_equal(an.mean_speeds(keys), speeds)
    pick = [1, 4, len(keys) - 1]
    part_speeds, part = an.curve_cells([keys[i] for i in pick])
    np.testing.assert_array_equal(part_speeds, speeds[pick])
    for whole, some in zip(channels, part):
        assert whole.name == some.name
        for field in ("amplitude_1x", "phase_1x", "amplitude_2x", "phase_2x"):
            np.testing.assert_array_equal(getattr(some, field), getattr(whole, field)[pick])
