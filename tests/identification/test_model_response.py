"""The model's 1X: the windowed demodulation against a closed form, and the model against a
recording of the ROS rig (the sample run-up, Table 1 at 2 rad/s^2) and against a tight machine."""
from pathlib import Path

import numpy as np

import twin_recordings as tr
from ersfd_rig.identification.measured_response import measured_response
from ersfd_rig.identification.model_response import model_responses, one_x
from ersfd_rig.physics.parameters import load_parameters

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1_ersfd_run_up.mcap"


def test_one_x_of_a_swept_cosine_is_its_phasor():
    t = np.arange(0.0, 8.0, 1.0 / 700.0)
    phi = 100.0 * t + t * t          # 100 rad/s ramping at 2 rad/s^2
    x = np.array([np.cos(phi - 0.3), 2.0 * np.cos(phi - 1.9)])
    c = one_x(t, phi, 100.0, 2.0, x, np.array([102.0, 108.5, 113.0]))
    expected = np.array([[np.exp(-0.3j)], [2.0 * np.exp(-1.9j)]])
    np.testing.assert_allclose(c, np.broadcast_to(expected, c.shape), atol=1e-4)


def test_the_model_meets_the_ros_rigs_own_recording():
    """The sample was made by the simulator node over ROS (spin-up, dwell, 2 rad/s^2 ramp); its
    Table 1 model on the recorded ramp gives the same 1X to 0.2 % of the peak (the rest is the
    recording's start, a dwell the model replaces by ten revolutions), 0.01 % at the peak."""
    m = measured_response(SAMPLE)
    assert abs(m.ramp.alpha - 2.0) < 1e-6
    assert abs(m.ramp.origin - 105.0) < 0.01
    [c] = model_responses([(load_parameters(), m)])
    err = np.abs(c - m.response) / m.peak_amplitudes[:, None]
    assert err.max() < 2e-3
    np.testing.assert_allclose(np.abs(c).max(axis=1) / m.peak_amplitudes, 1.0, atol=1e-4)


def test_the_model_meets_a_tight_machine_at_two_ramp_rates():
    rig = tr.machine({"unbalance.delta": 5e-3, "unbalance.phase": 1.2, "supports.zeta1": 0.03}, noise=0.0)
    for rate, band, tolerance in ((2.0, tr.BAND, 3e-4), (30.0, (95.0, 150.0), 1e-3)):
        m = tr.measured(rig, tr.run_up([rig], band=band, rate=rate)[0])
        [c] = model_responses([(rig, m)])
        assert (np.abs(c - m.response) / m.peak_amplitudes[:, None]).max() < tolerance, rate
