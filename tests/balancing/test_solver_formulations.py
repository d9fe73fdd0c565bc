"""The solvers against independent formulations: the normal equations against numpy's lstsq
(weighted least squares), and min-max against polygon linear programmes (scipy's HiGHS) that
bound the second-order cone optimum from below and above."""
import numpy as np
import pytest
from scipy.optimize import linprog

from ersfd_rig.analysis.balancing.solvers import least_squares, min_max, residual

RNG = np.random.default_rng(7)


def random_problem(m, n):
    h = RNG.normal(size=(m, n)) + 1j * RNG.normal(size=(m, n))
    a = RNG.normal(size=m) * 10 + 1j * RNG.normal(size=m) * 10
    return h, a


@pytest.mark.parametrize("m, n", [(2, 2), (6, 2), (11, 4)])
def test_weighted_least_squares_equals_the_normal_equations(m, n):
    h, a = random_problem(m, n)
    w8 = RNG.uniform(0.2, 3.0, size=m)
    got = least_squares(h, a, weights=w8)
    hw = h.conj().T * w8                      # H^H W
    normal = np.linalg.solve(hw @ h, -hw @ a)
    np.testing.assert_allclose(got, normal, rtol=1e-9, atol=1e-12)


def polygon_lp(h, a, limits, sides, inner):
    """min t s.t. Re(e^{-j th_k} R_i) <= c t for K directions th_k (c = 1: the polygon around the
    circle |R_i| <= t, a relaxation; c = cos(pi/K): the polygon inside it, a restriction), and the
    same for |W_j| <= limit_j. Variables [Re W, Im W, t]."""
    m, n = h.shape
    th = 2 * np.pi * np.arange(sides) / sides
    c = np.cos(np.pi / sides) if inner else 1.0
    rows, rhs = [], []
    for i in range(m):
        for t in th:
            e = np.exp(-1j * t)
            g = e * h[i]                         # Re(e R) = Re(e a) + Re(g) x - Im(g) y
            rows.append(np.concatenate([g.real, -g.imag, [-c]]))
            rhs.append(-(e * a[i]).real)
    for j in range(n):
        for t in th:
            row = np.zeros(2 * n + 1)
            row[j], row[n + j] = np.cos(t), np.sin(t)
            rows.append(row)
            rhs.append(c * limits[j])
    cost = np.zeros(2 * n + 1)
    cost[-1] = 1.0
    res = linprog(cost, A_ub=np.array(rows), b_ub=np.array(rhs), bounds=[(None, None)] * (2 * n + 1),
                  method="highs")
    assert res.success
    return res.x[-1], res.x[:n] + 1j * res.x[n:2 * n]


@pytest.mark.parametrize("m, n, limit_factor", [(6, 2, 10.0), (11, 4, 10.0), (11, 4, 0.5), (8, 3, 0.3)])
def test_min_max_lies_between_the_polygon_bounds(m, n, limit_factor):
    h, a = random_problem(m, n)
    limits = np.abs(least_squares(h, a)) * limit_factor
    w = min_max(h, a, max_mass=limits)
    t = np.max(np.abs(residual(h, a, w)))
    lower, _ = polygon_lp(h, a, limits, sides=90, inner=False)
    upper, w_inner = polygon_lp(h, a, limits, sides=90, inner=True)
    assert np.all(np.abs(w_inner) <= limits * (1 + 1e-9))     # the restriction's answer is feasible
    assert lower * (1 - 1e-7) <= t <= upper * (1 + 1e-7)
    assert upper / lower < 1.0 / np.cos(np.pi / 90) ** 2 + 1e-6   # the bounds are tight: 0.12 %
    assert np.all(np.abs(w) <= limits * (1 + 1e-6))


def test_least_squares_with_mass_limits_is_the_constrained_minimum():
    h, a = random_problem(8, 3)
    free = least_squares(h, a)
    limits = np.abs(free) * 0.5
    w = least_squares(h, a, max_mass=limits)
    assert np.all(np.abs(w) <= limits * (1 + 1e-6))
    cost = np.sum(np.abs(residual(h, a, w)) ** 2)
    # no feasible point nearby does better (a convex problem: a local check is a global one)
    for _ in range(200):
        trial = w + 0.02 * np.max(limits) * (RNG.normal(size=3) + 1j * RNG.normal(size=3))
        trial *= np.minimum(1.0, limits / np.abs(trial))
        assert np.sum(np.abs(residual(h, a, trial)) ** 2) >= cost * (1 - 1e-9)


def test_bad_shapes_are_named():
    h, a = random_problem(3, 2)
    with pytest.raises(ValueError, match="2 correction planes need at least as many measurement points"):
        least_squares(h[:1], a[:1])
    with pytest.raises(ValueError, match="max_mass = .* must be 2 finite numbers > 0"):
        min_max(h, a, max_mass=[1.0, 0.0])
    with pytest.raises(ValueError, match="weights = .* must be 3 finite numbers >= 0"):
        least_squares(h, a, weights=[1, -1, 1])
