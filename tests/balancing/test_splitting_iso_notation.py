"""Splitting onto holes against the closed-form vector split, ISO 21940-11's U_per against the
standard's formula and the Table 1 rotor's figure, and the amp@phase parser's errors."""
import math

import numpy as np
import pytest

from ersfd_rig.analysis.balancing import iso21940
from ersfd_rig.analysis.balancing.notation import format_vector, parse_vector
from ersfd_rig.analysis.balancing.splitting import split_correction


@pytest.mark.parametrize("target_deg, mass", [(37.0, 2.3), (341.0, 0.8), (195.0, 1.7)])
def test_split_with_fine_weights_is_the_closed_form_two_hole_split(target_deg, mass):
    """Away from a hole (both closed-form masses well above the weight step) the lightest split
    within tolerance is the bracketing pair, each mass within one step of the closed form."""
    holes = np.arange(0.0, 360.0, 30.0)
    weights = np.round(np.arange(0.01, 3.0, 0.01), 2)
    target = mass * np.exp(1j * math.radians(target_deg))
    s = split_correction(target, holes, weights, tolerance=0.01)
    # closed form for the two holes bracketing the target: m_a = |W| sin(b - th)/sin(b - a), ...
    a = math.floor(target_deg / 30.0) * 30.0
    b = a + 30.0
    th = target_deg
    m_a = mass * math.sin(math.radians(b - th)) / math.sin(math.radians(b - a))
    m_b = mass * math.sin(math.radians(th - a)) / math.sin(math.radians(b - a))
    placed = {p.angle_deg: p.mass for p in s.placements}
    assert placed.get(a % 360.0, 0.0) == pytest.approx(m_a, abs=0.011)
    assert placed.get(b % 360.0, 0.0) == pytest.approx(m_b, abs=0.011)
    assert s.error <= 0.01 * mass


def test_split_with_coarse_weights_picks_the_least_error_over_all_pairs():
    """No split lies within tolerance: the least error over every pair and weight wins."""
    holes = [0.0, 90.0, 200.0]
    weights = [1.0, 2.0]
    target = 1.5 * np.exp(1j * math.radians(60.0))
    s = split_correction(target, holes, weights, tolerance=0.0)
    best = min(abs(ma * np.exp(1j * math.radians(ha)) + mb * np.exp(1j * math.radians(hb)) - target)
               for ha in holes for hb in holes if ha < hb for ma in (0, 1, 2) for mb in (0, 1, 2))
    assert s.error == pytest.approx(best, abs=1e-12)


def test_split_rejects_bad_weights():
    with pytest.raises(ValueError, match=r"weights = \[1.0, -2.0\] must be a non-empty list of masses > 0"):
        split_correction(1.0, [0, 90], [1.0, -2.0])


def test_iso_permissible_residual_unbalance_of_the_table1_rotor():
    # Table 1's rotor: 643 kg at 1767 r/min with 3500 g mm is about G 1; U_per = 9549 G m / n
    u = iso21940.permissible_residual_unbalance(1.0, 643.0, 1767.0)
    assert u == pytest.approx(9549.0 * 643.0 / 1767.0)
    assert 3500.0 / u == pytest.approx(1.0, abs=0.01)
    # e_per = G / omega: U_per / m [um] equals G [mm/s] / omega [rad/s] * 1000
    assert u / 643.0 == pytest.approx(1.0 / (1767.0 * 2 * math.pi / 60.0) * 1000.0, rel=1e-4)


def test_iso_allocation_lever_rule_and_limits():
    assert iso21940.plane_shares([-1.0, 1.0]) == pytest.approx([0.5, 0.5])
    assert iso21940.plane_shares([-0.5, 1.5]) == pytest.approx([0.7, 0.3])     # 0.75 held at 0.7
    assert iso21940.plane_shares([-0.8, 1.2]) == pytest.approx([0.6, 0.4])
    assert iso21940.plane_shares([0.0]) == pytest.approx([1.0])
    assert iso21940.plane_shares([-1, 0, 1]) == pytest.approx([1 / 3] * 3)
    g = iso21940.grade_achieved([1000.0, 400.0], [0.5, 0.5], 643.0, 1767.0)
    assert g == pytest.approx(1000.0 / (0.5 * 9549.0 * 643.0 / 1767.0))


def test_notation_round_trip_and_errors():
    z = parse_vector("170@112")
    assert abs(z) == pytest.approx(170.0) and math.degrees(np.angle(z)) == pytest.approx(112.0)
    assert format_vector(parse_vector("5@-30")) == "5@330.0"
    assert parse_vector(2.5) == 2.5
    for bad, message in (("170", "is not an amplitude@phase_deg vector"),
                         ("a@12", "amplitude and phase must be numbers"),
                         ("-3@10", "amplitude -3 must be >= 0"),
                         ("nan@10", "is not finite"),
                         (True, "is not an amplitude@phase_deg vector")):
        with pytest.raises(ValueError, match=message):
            parse_vector(bad, "initial[0]")
