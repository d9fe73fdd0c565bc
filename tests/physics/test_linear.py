"""Linear figures of the Table 1 rig (model.md's values) and independent checks of linear.py."""
import math

import numpy as np
import pytest

from ersfd_rig.physics import linear
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel


@pytest.fixture(scope="module")
def rotor():
    return RotorModel.from_parameters(load_parameters())


def test_linear_summary_equals_model_md(rotor):
    f = linear.linear_summary(rotor)
    assert f.omega_0 == pytest.approx(124.708, abs=5e-4)
    assert f.rest_frequencies == pytest.approx((122.827, 802.59), abs=5e-3)
    assert f.w1 == pytest.approx(122.914, abs=5e-4)
    assert round(f.w1_rpm) == 1174
    assert f.U == pytest.approx(0.01814, abs=5e-6)
    assert f.B == pytest.approx(0.00279, abs=5e-6)
    assert len(f.forward_criticals) == 1 and f.eta == 2.0  # eq. 25's second root is imaginary
    assert f.omega_1(1.5 * f.w1) == pytest.approx(1.5)


def test_w1_is_eq24s_root_in_the_papers_nondimensional_groups(rotor):
    # eq. 21 groups and the quadratic of eq. 24, coded from the paper independently of linear.py
    m, Jd, Jp, l2 = 643.0, 15.0, 30.0, 1.28
    K11, K12, K22 = 1.0e7, 1.68e6, 9.6552e6
    w0sq = K11 / m
    kappa, a1, a2, eta = K12 / (m * w0sq * l2), l2 * K12 / (w0sq * Jd), K22 / (w0sq * Jd), Jp / Jd
    A, B, C = 1 - eta, -(a2 + 1 - eta), a2 - kappa * a1
    disc = B * B - 4 * A * C
    lam = [(-B - math.sqrt(disc)) / (2 * A), (-B + math.sqrt(disc)) / (2 * A)]
    positive = [v for v in lam if v > 0]
    assert len(positive) == 1   # the other root is negative: omega_2 imaginary (model.md)
    assert linear.first_critical_speed(rotor) == pytest.approx(math.sqrt(positive[0] * w0sq), rel=1e-12)
    # eta = 0 (no gyroscopics) gives the rest frequencies
    rest = np.sqrt(np.roots([1, -(a2 + 1), a2 - kappa * a1]) * w0sq)
    assert sorted(rest) == pytest.approx(list(rotor.rest_frequencies()), rel=1e-12)


def test_complex_spectrum_is_the_real_8x8_spectrum(rotor):
    for w, kf, cf in ((0.0, 0, 0), (180.0, 0, 0), (150.0, 2e6 + 5e5j, 3e3)):
        real = np.linalg.eigvals(linear.state_matrix(rotor, w, kf, cf))
        cplx = np.linalg.eigvals(linear.complex_system(rotor, w, kf, cf).state_matrix())
        both = np.concatenate([cplx, cplx.conj()])
        for s in real:
            assert np.min(np.abs(both - s)) < 1e-9 * abs(s)


def test_campbell_forward_and_backward(rotor):
    speeds = np.linspace(0.0, 1.5 * 122.914 * 3, 7)
    c = linear.campbell(rotor, speeds)
    assert c.forward[0] == pytest.approx(c.backward[0], rel=1e-9)
    assert np.all(np.diff(c.forward[:, 1]) > 0) and np.all(np.diff(c.backward[:, 1]) < 0)
    assert np.all(c.forward[:, 1] > speeds)   # eta = 2: the forward conical mode never meets 1X
    # at 1.5 w1 the forward conical mode is near 1000 rad/s (model.md)
    fwd, _ = linear.modes(rotor, 1.5 * 122.914)
    assert fwd[1].frequency == pytest.approx(1000, rel=0.03)
    assert fwd[0].damping_ratio == pytest.approx(0.02, rel=0.01)


def test_mode_shapes_are_null_vectors_of_the_dynamic_stiffness(rotor):
    system = linear.complex_system(rotor, 150.0)
    fwd, bwd = linear.modes(rotor, 150.0)
    for m in fwd + bwd:
        D = system.dynamic_stiffness(m.eigenvalue)
        assert np.linalg.norm(D @ m.shape) < 1e-9 * np.linalg.norm(D) * np.linalg.norm(m.shape)
    assert fwd[0].station_amplitude(rotor.damper_z) == pytest.approx(1.0)  # normalised at the damper


def _real_forced(rotor, w, force_dof):
    """Real 4-DOF harmonic solution for a rotating force exp(i w t) (x: cos, y: sin)."""
    D = rotor.K - w * w * rotor.M + 1j * w * (rotor.C + w * rotor.G)
    X = np.linalg.solve(D, force_dof)
    return X


@pytest.mark.parametrize("w", [60.0, 122.914, 200.0])
def test_receptance_and_unbalance_response_match_the_real_4dof_solution(rotor, w):
    T = rotor.damper_matrix
    X = _real_forced(rotor, w, T.T @ np.array([1.0, -1j]))   # F_x = cos wt, F_y = sin wt at the damper
    ux, uy = T @ X
    assert (ux + 1j * uy) / 2 == pytest.approx(linear.receptance(rotor, w), rel=1e-10)
    assert abs(ux - 1j * uy) < 1e-10 * abs(ux + 1j * uy)     # no backward part: axisymmetric
    delta = 3.5e-3
    X = _real_forced(rotor, w, np.array([delta * w * w, -1j * delta * w * w, 0, 0]))
    for z in (rotor.damper_z, 0.0, -0.62):
        ux, uy = rotor.station_matrix(z) @ X
        assert (ux + 1j * uy) / 2 == pytest.approx(linear.unbalance_response(rotor, w, z), rel=1e-10)


def test_synchronous_criticals_make_the_undamped_dynamic_stiffness_singular(rotor):
    M, K, G = rotor.M, rotor.K, rotor.G
    for direction in ("forward", "backward"):
        for w in linear.synchronous_critical_speeds(rotor, direction):
            D = K - w * w * M + 1j * w * w * G
            sv = np.linalg.svd(D, compute_uv=False)
            assert sv[-1] < 1e-10 * sv[0]
    assert len(linear.synchronous_critical_speeds(rotor, "backward")) == 2
    with pytest.raises(ValueError, match="direction"):
        linear.synchronous_critical_speeds(rotor, "sideways")
