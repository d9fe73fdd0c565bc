"""A recording's measured 1X: its ramp (rate, origin, direction) and the refusals."""
import numpy as np
import pytest

import twin_recordings as tr

RIG = tr.machine({}, noise=0.0)
SIGNALS = tr.run_up([RIG], rate=5.0)[0]


def test_the_ramp_and_the_station_map():
    m = tr.measured(RIG, SIGNALS)
    assert m.ramp.alpha == pytest.approx(5.0) and m.ramp.direction == "run_up"
    assert m.ramp.origin == pytest.approx(tr.BAND[0], abs=0.01)
    names, z, angles = RIG.probe_channels()
    assert m.channels == tuple(names)
    np.testing.assert_allclose(m.axial_positions, z)
    np.testing.assert_allclose(m.orientations, angles)
    # the 1X convention: the probe reads Re(C exp(i phi)), so its lag is its own angle plus the
    # rotor's lag behind the unbalance (phase 0), the same for every probe of a circular orbit;
    # at 110 rad/s, below the critical (122.9 rad/s), that lag is under 90 deg
    rotor_lag = (np.degrees(-np.angle(m.response[:, 0]) - m.orientations)) % 360
    assert np.ptp(rotor_lag) < 1.0 and 0.0 < rotor_lag.mean() < 90.0


def test_a_ramp_that_is_not_straight_is_refused():
    t, phi, omega, x = SIGNALS
    bent = omega + 3.0 * np.sin(np.pi * (t - t[0]) / (t[-1] - t[0]))     # 3 rad/s bulge
    with pytest.raises(ValueError, match="departs .* from a straight ramp"):
        tr.measured(RIG, (t, phi, bent, x))


def test_a_speed_range_with_too_few_speeds_is_refused():
    with pytest.raises(ValueError, match="need >= 8"):
        tr.measured(RIG, SIGNALS, band=(120.0, 120.3))
