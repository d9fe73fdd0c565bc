"""The ring's state sequence against speed: fractions per speed bin against a direct count."""
import numpy as np
import pytest

from ersfd_rig.analysis.contact_states import sample_speeds, state_sequence


def test_fractions_per_speed_bin_equal_a_direct_count():
    rng = np.random.default_rng(3)
    speeds = rng.uniform(60.0, 180.0, 5000)
    states = np.where(speeds < 100.0, 0, np.where(speeds < 140.0, rng.integers(0, 4, speeds.size), 3))
    seq = state_sequence(states, speeds, bins=12)
    assert seq.edges[0] == speeds.min() and seq.edges[-1] == speeds.max()
    for i in range(12):
        inside = (speeds >= seq.edges[i]) & ((speeds < seq.edges[i + 1]) | (i == 11))
        assert seq.counts[i] == inside.sum()
        for code in range(4):
            assert seq.fractions[code, i] == pytest.approx(np.mean(states[inside] == code), abs=1e-15)
    np.testing.assert_allclose(seq.fractions.sum(axis=0), 1.0)
    low = seq.centres < 95.0
    assert np.all(seq.fractions[0, low] == 1.0)


def test_sample_speeds_interpolate_the_probe_speeds():
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(sample_speeds(np.array([0.05, 5.0, 9.95]), t, 60.0 + 10.0 * t),
                               [60.5, 110.0, 159.5])


def test_no_samples_give_empty_bins():
    seq = state_sequence(np.zeros(0, int), np.zeros(0), bins=5)
    assert seq.counts.sum() == 0 and seq.fractions.shape == (4, 5)
