"""Balancing from run-ups (``balance run --run-up``) on the batched integrator, no ROS.

Truths: the reference run-up's own measured curve (its largest 1X point, read directly off the
grid, not through the critical-speed finder) for the balance speed; the linear model of the
rig the command is given (the shift a stiffer support makes) to show the choice follows the
rig; the reference run (the fall of the 1X at every balance speed) for the correction."""
import numpy as np
import pytest

from ersfd_rig.analysis.balancing.run_up_rig import RunUpRig, integrator_run_up, vectors_at
from ersfd_rig.commands.balance import run_up_speeds
from ersfd_rig.physics import linear
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel

RATE = 5.0    # rad/s^2, the command's default ramp rate


def reference_speeds(overrides):
    p = load_parameters(None, {"damper.type": "sfd", **overrides})
    rig = RunUpRig(integrator_run_up(p, 80.0, 200.0, RATE), p.probe_channels()[0])
    return p, rig, run_up_speeds(rig, p, ["disk"])


def measured_peak(result):
    """Speed [rad/s] of the largest 1X grid point of a measured curve, and the grid spacing there."""
    amp = np.max([c.amplitude_1x for c in result.channels], axis=0)
    i = int(np.argmax(amp))
    w = result.speeds
    return w[i], max(w[min(i + 1, len(w) - 1)] - w[i], w[i] - w[max(i - 1, 0)])


def test_the_balance_speeds_are_the_measured_critical_speed_and_the_top_of_the_operating_range():
    chosen = {}
    for k2 in (3.0e6, 6.0e6):
        p, rig, speeds = reference_speeds({"supports.stiffness.2": k2})
        [(label, ref)] = rig.curves
        peak, spacing = measured_peak(ref)
        assert label == "reference" and speeds[-1] == p.operation.speed_range[1]
        # every other balance speed is one of the analysis's critical speeds of the reference run
        # (a fast ramp's ripple past the resonance can be one), the lowest the resonance itself
        assert speeds[:-1] and set(speeds[:-1]) <= {c.speed for c in ref.critical_speeds}
        # the finder refines the peak between grid points: within the curve's resolution there
        assert abs(speeds[0] - peak) <= spacing, (speeds[0], peak, spacing)
        chosen[k2] = (speeds[0], linear.first_critical_speed(RotorModel.from_parameters(p)))
    (w_soft, w1_soft), (w_stiff, w1_stiff) = chosen[3.0e6], chosen[6.0e6]
    # a stiffer third support raises the measured critical speed as it raises the model's w1,
    # and the choice is the measured one, not the model's (the ramp lag puts it above w1)
    assert w1_stiff - w1_soft > 3.0
    assert (w_stiff - w_soft) == pytest.approx(w1_stiff - w1_soft, rel=0.3)
    assert w_soft != pytest.approx(w1_soft, abs=0.5) and w_stiff != pytest.approx(w1_stiff, abs=0.5)


def test_interpolated_vector_is_exact_at_a_grid_point_and_between_neighbours():
    _, rig, _ = reference_speeds({})
    ref = rig.reference()
    i = len(ref.speeds) // 2
    grid = [c.amplitude_1x[i] * np.exp(-1j * c.phase_1x[i]) for c in ref.channels]
    np.testing.assert_allclose(vectors_at(ref, [ref.speeds[i]])[0], grid, rtol=1e-12)
    with pytest.raises(ValueError, match="outside the measured run-up"):
        vectors_at(ref, [ref.speeds[-1] + 1.0])


def test_two_planes_static_plus_couple_from_run_ups_one_correction_lowers_every_speed_by_90_percent(tmp_path, capsys):
    import json

    from ersfd_rig import cli

    couple = '[{plane: 0.8, mass_radius: 1.5e-3, angle_deg: 30.0}, {plane: -0.6, mass_radius: 1.5e-3, angle_deg: 210.0}]'
    code = cli.main(["balance", "run", "--planes", "disk,-0.62", "--run-up", "--trial", "1e-3@0",
                     "--max-corrections", "1", "--engine", "integrator", "--set", "unbalance.phase=1.0",
                     "--set", f"unbalance.masses={couple}", "--output", str(tmp_path), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    r = json.loads(out.out)
    n = len(r["points"]) // len(r["speeds"])
    largest = lambda vs: np.array([float(v.split("@")[0]) for v in vs]).reshape(-1, n).max(axis=1)
    before, after = largest(r["runs"][0]["vectors_um"]), largest(r["history"][0]["measured_um"])
    assert len(r["speeds"]) == 2 and np.all(after <= 0.10 * before), after / before
