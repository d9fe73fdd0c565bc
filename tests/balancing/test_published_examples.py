"""The solvers against published worked examples of influence-coefficient balancing.

Each example's data and its published correction are quoted from the source named in the
test (the tables were cross-read with the test data of the open-source hsbalance package,
github.com/MagedMohamedTurk/Turbomachinery-Rotors-Balancing, test/config.yaml). Tolerances
are those of the published figures' rounding (2 or 3 significant figures, whole degrees)
unless stated.
"""
import numpy as np
import pytest

from ersfd_rig.analysis.balancing.influence import influence_from_trials
from ersfd_rig.analysis.balancing.notation import parse_vector, parse_vectors
from ersfd_rig.analysis.balancing.solvers import least_squares, min_max, residual


def vectors(items):
    return parse_vectors(items, "test")


def matrix(rows):
    return np.array([vectors(r) for r in rows])


def assert_vector(z, published, rel, deg):
    p = parse_vector(published)
    assert abs(abs(z) - abs(p)) <= rel * abs(p), f"|{z}| vs {published}"
    diff = (np.degrees(np.angle(z / p)) + 180.0) % 360.0 - 180.0
    assert abs(diff) <= deg, f"angle of {z} vs {published}: {diff:.2f} deg"


# J. Vaughan, "Static and Dynamic Balancing using portable measuring equipment", Brüel & Kjær
# Application Note 17-227, two-plane example (accelerometers at both bearings, 1.15 g trials).
BK_INITIAL = ["170@112", "53@78"]
BK_TRIALS = [["235@94", "58@68"], ["189@115", "77@104"]]
BK_INFLUENCE = [["78.26@58", "18.26@140"], ["9.48@10", "32.96@142"]]
BK_CORRECTION = ["1.96@238", "1.06@121"]


def test_bruel_kjaer_two_plane_from_trial_runs():
    h = influence_from_trials(vectors(BK_INITIAL), matrix(BK_TRIALS), vectors(["1.15@0", "1.15@0"]))
    for got, published in zip(h.ravel(), np.array(BK_INFLUENCE).ravel()):
        assert_vector(got, published, rel=0.015, deg=0.6)   # H from the rounded readings
    w = least_squares(h, vectors(BK_INITIAL))
    for got, published in zip(w, BK_CORRECTION):
        assert_vector(got, published, rel=0.015, deg=1.0)
    assert np.max(np.abs(residual(h, vectors(BK_INITIAL), w))) < 1e-9 * 170


def test_bruel_kjaer_two_plane_from_influence_coefficients():
    w = least_squares(matrix(BK_INFLUENCE), vectors(BK_INITIAL))
    for got, published in zip(w, BK_CORRECTION):
        assert_vector(got, published, rel=0.005, deg=0.6)


def test_goodman_least_squares_three_points_two_planes():
    """T. P. Goodman, "A least-squares method for computing balance corrections", J. Eng. Ind.
    86 (1964) 273-277, the worked example: 3 points, 2 planes, real coefficients. Published
    corrections 0.81 and 1.48 at 0 deg."""
    h = matrix([["3@0", "2@180"], ["5@0", "2@180"], ["5@0", "3@180"]])
    a = vectors(["1@0", "1@180", "0@0"])
    w = least_squares(h, a)
    assert_vector(w[0], "0.81@0", rel=0.006, deg=0.01)
    assert_vector(w[1], "1.48@0", rel=0.004, deg=0.01)
    # the least-squares optimum: the residual is orthogonal to every plane's coefficients
    assert np.abs(h.conj().T @ residual(h, a, w)) == pytest.approx([0, 0], abs=1e-12)


def test_feese_grazier_two_plane_with_trials_left_on():
    """T. D. Feese and P. E. Grazier, "Balance This! Case Histories from Difficult Balance
    Jobs", Proc. 33rd Turbomachinery Symposium, Texas A&M, 2004: a two-plane job with 4 probes
    where the first trial stayed on for the second trial run. Published corrections: aft 15.3 @
    3 deg, fwd 6.6 @ 113 deg."""
    a = vectors([".68@32", ".56@86", "1.94@231", "2.07@335"])
    runs = np.array([vectors(["1.31@1", "1.25@75", ".93@251", "1@342"]),
                     vectors([".54@9", ".52@75", ".81@196", ".9@296"])])
    h = influence_from_trials(a, runs, vectors(["11.1@35", "3.7@135"]), keep_trial=True)
    w = least_squares(h, a)
    assert_vector(w[0], "15.3@3", rel=0.005, deg=0.6)
    assert_vector(w[1], "6.6@113", rel=0.006, deg=0.6)


# W. C. Foiles, P. E. Allaire and E. J. Gunter, "Min-max optimum flexible rotor balancing
# compared to weighted least squares", Proc. 7th Int. Conf. on Vibrations in Rotating Machinery,
# IMechE C576/097/2000, Nottingham 2000, pp. 141-148: 11 points, 4 planes.
FOILES_H = [["9.8@117", "17@124", "7.2@114", "38.5@77"], ["2.7@43", "14.3@317", "4.5@213", "14.3@270"],
            ["12.5@323", "25@261", "15.2@158", "30@238"], ["22.4@92", "32.6@45", "23.3@315", "27.8@210"],
            ["26@94", "40.3@9", "25@330", "34@213"], ["40.3@355", "43@144", "29.6@61", "65.4@322"],
            ["20.6@339", "32.3@152", "36.7@41", "61.8@322"], ["12.6@226", "37.6@52", "18.8@153", "26@176"],
            ["13.4@209", "26.9@76", "47.5@98", "71.7@312"], ["13.4@154", "22.4@307", "52@299", "102@165"],
            ["5.4@24", "7.2@199", "22.4@2", "27.8@99"]]
FOILES_A = ["55@259", "45@118", "124@21", "138@349", "107@349", "90@280", "58@354", "108@201", "88@190",
            "56@48", "73@158"]


def test_foiles_min_max_unconstrained():
    """Published min-max corrections 4.42@88, 2.92@352, 1.588@322, 1.928@304. Ours must reach
    a largest residual no higher than the published corrections' (they are rounded), and lie
    within 3.5 % and 2 deg of them (plane 3's published mass is 3.3 % above ours)."""
    h, a = matrix(FOILES_H), vectors(FOILES_A)
    w = min_max(h, a)
    published = vectors(["4.42@88", "2.92@352", "1.588@322", "1.928@304"])
    assert np.max(np.abs(residual(h, a, w))) <= np.max(np.abs(residual(h, a, published)))
    for got, p in zip(w, ["4.42@88", "2.92@352", "1.588@322", "1.928@304"]):
        assert_vector(got, p, rel=0.035, deg=2.0)
    # and it beats least squares on the largest residual, the point of min-max
    assert np.max(np.abs(residual(h, a, w))) < 0.7 * np.max(np.abs(residual(h, a, least_squares(h, a))))


def test_foiles_min_max_with_mass_limits():
    """Published corrections with every plane limited to 3.402: 3.402@91, 2.325@354, 1.361@318,
    1.786@305 (largest residual 75.8 with the rounded figures). Ours meets the limits, reaches a
    lower largest residual, and agrees within 0.5 % in mass; in angle within 1 deg except plane
    4 (305 published, ours 309.7: the optimum is flat there, the published point is 4 % worse)."""
    h, a = matrix(FOILES_H), vectors(FOILES_A)
    w = min_max(h, a, max_mass=[3.402] * 4)
    published = ["3.402@91", "2.325@354", "1.361@318", "1.786@305"]
    assert np.all(np.abs(w) <= 3.402 * (1 + 1e-6))
    assert np.max(np.abs(residual(h, a, w))) <= np.max(np.abs(residual(h, a, vectors(published))))
    for got, p, deg in zip(w, published, (1.0, 1.0, 1.0, 5.0)):
        assert_vector(got, p, rel=0.005, deg=deg)
