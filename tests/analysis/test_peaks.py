"""analysis.peaks against scipy.signal.find_peaks(x, prominence=p) on the same inputs: the same
indices exactly, the same prominences to 1e-12 (relative), on resonance curves, noise and
integer-valued curves full of plateaus and ties."""
import numpy as np
import pytest
from scipy.signal import find_peaks as scipy_find_peaks
from scipy.signal import peak_prominences

from ersfd_rig.analysis.peaks import find_peaks, local_maxima, prominences


def _curves():
    rng = np.random.default_rng(7)
    s = np.linspace(50.0, 300.0, 2001)
    for zeta in (0.02, 0.1):   # two-mode forced response with measurement noise
        r1, r2 = s / 120.0, s / 240.0
        clean = r1**2 / np.abs(1 - r1**2 + 2j * zeta * r1) + 0.5 * r2**2 / np.abs(1 - r2**2 + 2j * zeta * r2)
        yield clean
        yield clean + rng.normal(0.0, 0.02, s.size)
    for n in (3, 4, 10, 257):
        yield rng.normal(size=n)
        yield rng.integers(0, 4, size=n).astype(float)   # plateaus, ties between peaks and bases
    yield np.array([0.0, 1.0, 1.0, 1.0, 0.0, 2.0, 2.0, 1.0, 3.0, 3.0])   # a plateau at the end is no peak
    yield np.ones(20)
    yield np.arange(20.0)


@pytest.mark.parametrize("x", list(_curves()), ids=lambda x: f"n{x.size}")
def test_peaks_and_prominences_equal_scipy(x):
    expected, _ = scipy_find_peaks(x)
    mine = local_maxima(x)
    np.testing.assert_array_equal(mine, expected)
    if expected.size:
        np.testing.assert_allclose(prominences(x, mine), peak_prominences(x, expected)[0], rtol=1e-12, atol=0.0)
    top = float(np.max(np.abs(x))) or 1.0
    for fraction in (0.0, 1e-3, 0.1, 0.5, 0.999):
        np.testing.assert_array_equal(find_peaks(x, fraction * top), scipy_find_peaks(x, prominence=fraction * top)[0])


def test_short_curves_have_no_peaks():
    for x in (np.zeros(0), np.array([1.0]), np.array([0.0, 1.0])):
        assert find_peaks(x, 0.0).size == 0 == scipy_find_peaks(x, prominence=0.0)[0].size
