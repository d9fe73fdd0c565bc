"""The balancing procedure (reference, trials, correction, verification, iteration) driven by the
batched integrator as the rig: the same session logic as over ROS, at test speed.

Truths: the applied unbalance (a correction must be its negative), the reference run (the
fall of the 1X), and the dwell rule's settling."""
import math

import numpy as np
import pytest

from ersfd_rig.analysis.balancing.one_x import DwellRule, one_x
from ersfd_rig.analysis.balancing.procedure import BalancingSession, suggest_trial
from ersfd_rig.analysis.balancing.simulated_rig import SimulatedRig, linear_influence
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state import harmonic_balance

SPEEDS = [100.0, 123.0, 150.0]   # rad/s: below, at and above the first critical speed (w1 = 123)


def session(params, planes, speeds=SPEEDS, **kw):
    rig = SimulatedRig(params)
    return BalancingSession(rig, planes, speeds, rotor_mass=params.rotor.mass,
                            service_speed=params.operation.speed_range[1],
                            plane_z=[params.station_z(p) for p in planes],
                            suggest=lambda plane, sp, ref: suggest_trial(params, plane, sp, ref, len(rig.channel_names)),
                            **kw)


def per_speed_largest(vectors, n_channels):
    return np.abs(vectors).reshape(-1, n_channels).max(axis=1)


def test_one_x_of_a_known_signal():
    """1X + DC over any span is fitted exactly; a 2X is orthogonal over whole revolutions."""
    phi = np.linspace(0.0, 7.3 * 2 * math.pi, 3001)
    x = np.stack([2.0 * np.cos(phi + 0.4) + 0.7, 0.5 * np.cos(phi - 2.0)])
    np.testing.assert_allclose(one_x(x, phi), [2.0 * np.exp(0.4j), 0.5 * np.exp(-2.0j)], atol=1e-12)
    phi = np.arange(7 * 400) * (2 * math.pi / 400)
    x = 0.5 * np.cos(phi - 2.0) + 0.3 * np.cos(2 * phi + 1.0)
    np.testing.assert_allclose(one_x(x, phi), [0.5 * np.exp(-2.0j)], atol=1e-12)
    with pytest.raises(ValueError, match="at least one revolution"):
        one_x(x[:100], phi[:100])


def test_single_plane_on_the_sfd_is_minus_the_applied_unbalance():
    """Near-linear film (SFD type, e/c < 0.2 at the balance speeds, checked by the harmonic
    balance): the correction from the trial run, with the trial from the 30 % rule, equals minus
    the rig's unbalance within 2 % and 2 deg."""
    p = load_parameters(None, {"damper.type": "sfd", "unbalance.phase": 1.0})
    speeds = [100.0, 150.0]
    rotor = RotorModel.from_parameters(p)
    assert all(o.eps < 0.2 for w in speeds for o in harmonic_balance(rotor, w).orbits)
    s = session(p, ["disk"], speeds=speeds, max_corrections=1)
    result = s.run().to_dict()
    c = result["corrections"][0]
    assert c["mass_radius"] == pytest.approx(p.unbalance.delta, rel=0.02)
    assert (c["angle_deg"] - (math.degrees(1.0) + 180.0) + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=2.0)
    # the trial changed the largest 1X by about 30 % (the rule, through the linear model)
    change = np.max(np.abs(s.runs[1].vectors - s.runs[0].vectors)) / s.runs[0].largest
    assert 0.2 < change < 0.45
    assert all(r["settled"] == [True] * len(speeds) for r in result["runs"])


def test_two_planes_static_plus_couple_one_correction_lowers_every_speed_by_90_percent():
    couple = [{"plane": 0.8, "mass_radius": 1.5e-3, "angle_deg": 30.0},
              {"plane": -0.6, "mass_radius": 1.5e-3, "angle_deg": 210.0}]
    p = load_parameters(None, {"unbalance.phase": 1.0, "unbalance.masses": couple})
    s = session(p, ["disk", -0.62], max_corrections=1, trials=[1e-3 + 0j])
    s.run()
    n = len(s.rig.channel_names)
    before = per_speed_largest(s.runs[0].vectors, n)
    after = per_speed_largest(s.iterations[0].measured, n)
    assert np.all(after <= 0.10 * before), after / before


@pytest.mark.parametrize("delta", [3.5e-3, 7.0e-3])
def test_ersfd_iteration_reaches_95_percent_within_three_corrections(delta):
    """Table 1's unbalance and twice it, where the film is strongly nonlinear at w1: the
    verification departs from the linear prediction and the Broyden update recovers."""
    p = load_parameters(None, {"unbalance.phase": 1.0, "unbalance.delta": delta})
    s = session(p, ["disk"])
    result = s.run().to_dict()
    assert result["iterations"] <= 3
    assert result["reduction_percent"] >= 95.0
    # the result's reduction is the fall from the reference run to the last verification run,
    # which is of the corrections reported
    last = s.runs[-1]
    assert last.label.startswith("verification")
    assert result["reduction_percent"] == pytest.approx(100 * (1 - last.largest / s.runs[0].largest))
    assert result["corrections"][0]["mass_radius"] == pytest.approx(abs(last.masses[0]), rel=1e-12)


def test_linear_influence_matches_the_sfd_trial_coefficients():
    """The trial-mass rule's linear model against the coefficients measured in the time domain,
    away from the critical speed where the film is near linear (at w1 they differ by 12 %)."""
    p = load_parameters(None, {"damper.type": "sfd"})
    speeds = [100.0, 150.0]
    s = session(p, ["disk"], speeds=speeds, max_corrections=1)
    s.reference()
    s.trial(0)
    h = s.coefficients()[:, 0]
    model = np.concatenate([linear_influence(p, "disk", w) for w in speeds])
    np.testing.assert_allclose(h, model, rtol=0.02, atol=0.02 * np.abs(model).max())


def test_dwell_rule_needs_two_agreeing_windows():
    rule = DwellRule(tolerance=0.01)
    a = np.array([1.0 + 0j, 0.5j])
    assert not rule.settled(None, a)
    assert rule.settled(a, a * 1.005)
    assert not rule.settled(a, a * 1.02)


class ScatterRig:
    """A linear rig, 1X = h (u0 + W), plus run-to-run scatter s (-1)^run: a correction can only
    bring the 1X down to |s|, and chasing the scatter makes the next run worse."""

    channel_names = ("x",)

    def __init__(self):
        self.h, self.u0, self.scatter, self.count = 2.0 + 1.0j, 1.0 + 0j, 0.05, 0

    def measure(self, label, masses, speeds):
        from ersfd_rig.analysis.balancing.one_x import SpeedReading

        w = sum(m for _, m in masses)
        self.count += 1
        v = self.h * (self.u0 + w) + self.scatter * (-1) ** self.count
        return [SpeedReading(float(speeds[0]), np.array([v]), 1.0, True)], ""


def test_a_correction_that_does_not_help_is_undone_and_the_better_one_verified_again():
    rig = ScatterRig()
    s = BalancingSession(rig, ["disk"], [100.0], trials=[0.5 + 0j], target_reduction=99.9, max_corrections=3)
    result = s.run().to_dict()
    assert result["stop_reason"].startswith("no improvement")
    # two corrections improve (down to the scatter), the third chases the scatter and is undone
    assert result["iterations"] == 3
    kept = s.iterations[1].corrections[0]
    assert result["corrections"][0]["mass_radius"] == pytest.approx(abs(kept), rel=1e-12)
    assert s.runs[-1].label == "verification 4" and s.runs[-1].masses[0] == kept
    assert s.runs[-1].largest == pytest.approx(s.runs[3].largest)   # verification 2 again: the same run
    assert s.iterations[2].measured[0] != pytest.approx(s.runs[-1].vectors[0])
    assert result["reduction_percent"] == pytest.approx(100 * (1 - s.runs[-1].largest / s.runs[0].largest))


def test_slow_roll_subtraction_removes_the_probes_runout():
    """Runout (a 1X pattern fixed to the shaft, 20 um at every probe) biases the reference 1X;
    read at a slow-roll speed and subtracted, the correction is the one of the runout-free rig."""
    base = {"damper.type": "sfd", "unbalance.phase": 1.0}
    runout = {f"probes.{i}.runout": 2e-5 for i in range(3)}
    clean = session(load_parameters(None, base), ["disk"], speeds=[100.0, 150.0], max_corrections=1,
                    trials=[2e-3 + 0j])
    dirty = session(load_parameters(None, {**base, **runout}), ["disk"], speeds=[100.0, 150.0],
                    max_corrections=1, trials=[2e-3 + 0j], slow_roll_speed=30.0)
    w_clean = clean.run().to_dict()["corrections"][0]
    w_dirty = dirty.run().to_dict()["corrections"][0]
    assert np.max(np.abs(dirty.slow_roll)) == pytest.approx(2e-5, rel=0.02)
    assert w_dirty["mass_radius"] == pytest.approx(w_clean["mass_radius"], rel=0.01)
    assert w_dirty["angle_deg"] == pytest.approx(w_clean["angle_deg"], abs=0.5)


def test_the_grade_stops_the_iteration_when_met():
    """ISO 21940-11 on ScatterRig (1 kg rotor, n = 1 rad/s): the first correction leaves the
    residual unbalance |V| / |H| kg m, i.e. G = U [g mm] n [r/min] / (9549 m)."""
    s = BalancingSession(ScatterRig(), ["disk"], [100.0], trials=[0.5 + 0j], target_reduction=99.9,
                         grade=1000.0, rotor_mass=1.0, service_speed=1.0)
    result = s.run().to_dict()
    assert result["iterations"] == 1 and result["stop_reason"] == "grade G 1000 met"
    left = abs(s.runs[-1].vectors[0] / s.influence[0, 0]) * 1e6          # g mm
    assert result["iso"]["grade_achieved"] == pytest.approx(left * (60 / (2 * math.pi)) / 9549.0, rel=1e-9)
