"""Recover known machines from rig-format run-ups (1 um rms probe noise), starting from Table 1.

The recordings are made off ROS by the batched integrator at rtol 1e-9 (twin_recordings.py);
the fit's model runs at its own, looser numerics. Tolerances are the requirement's.
"""
import math

import numpy as np
import pytest

import twin_recordings as tr
from ersfd_rig.identification.fit import fit
from ersfd_rig.identification.problem import FitProblem
from ersfd_rig.identification.measured_response import measured_response

UNBALANCE = {"unbalance.delta": 5.0e-3, "unbalance.phase": 1.2, "supports.zeta1": 0.03}


def _check_unbalance_and_zeta(values, truth):
    assert values["unbalance.delta"]["value"] == pytest.approx(truth["unbalance.delta"], rel=0.02)
    dphase = math.remainder(values["unbalance.phase"]["value"] - truth["unbalance.phase"], 2 * math.pi)
    assert abs(math.degrees(dphase)) < 2.0
    assert values["supports.zeta1"]["value"] == pytest.approx(truth["supports.zeta1"], rel=0.05)


@pytest.fixture(scope="module")
def unbalance_fit(tmp_path_factory, table1):
    """Unbalance and zeta1 fitted to an MCAP recording whose stored parameters are the truth."""
    rig = tr.machine(UNBALANCE)
    path = tr.write_recording(tmp_path_factory.mktemp("rec") / "run.mcap", rig, tr.run_up([rig], seeds=[3])[0])
    return rig, fit(FitProblem(table1, list(UNBALANCE), [measured_response(path)]), starts=1)


def test_unbalance_and_zeta1_from_a_recording(unbalance_fit):
    _, result = unbalance_fit
    values = result.intervals()
    _check_unbalance_and_zeta(values, UNBALANCE)
    for name, p in values.items():      # a start of Table 1 (3.5e-3 kg m, 0 rad, 0.02): not the recording's
        assert p["start"] != UNBALANCE[name]
    assert max(result.nrmse().values()) < 0.01


def test_one_support_stiffness_with_the_unbalance(table1):
    truth = {"unbalance.delta": 4.0e-3, "unbalance.phase": -0.7, "supports.stiffness.1": 3.6e6}
    rig = tr.machine(truth)
    m = tr.measured(rig, tr.run_up([rig], seeds=[4])[0])
    values = fit(FitProblem(table1, list(truth), [m]), starts=1).intervals()
    assert values["supports.stiffness.1"]["value"] == pytest.approx(3.6e6, rel=0.03)


def test_viscosity_from_two_recordings_at_unbalances_a_factor_two_apart(table1):
    """One run-up tells viscosity from zeta1 only by the film's amplitude dependence; two at
    different unbalance (each its own, fitted) separate them."""
    common = {"damper.viscosity": 8.5e-3, "supports.zeta1": 0.025}
    rigs = [tr.machine({**common, "unbalance.delta": 3.0e-3, "unbalance.phase": 0.5}),
            tr.machine({**common, "unbalance.delta": 6.0e-3, "unbalance.phase": -1.0})]
    ms = [tr.measured(r, s) for r, s in zip(rigs, tr.run_up(rigs, band=(112.0, 133.0), rate=5.0, seeds=[5, 6]))]
    keys = ["damper.viscosity", "supports.zeta1", "unbalance.delta", "unbalance.phase"]
    values = fit(FitProblem(table1, keys, ms), starts=1).intervals()
    assert values["damper.viscosity"]["value"] == pytest.approx(8.5e-3, rel=0.05)
    assert values["unbalance.delta@1"]["value"] / values["unbalance.delta@0"]["value"] == pytest.approx(2.0, rel=0.02)


def test_a_fast_ramp_recovers_unbalance_and_zeta1(table1):
    """30 rad/s^2: the measured peak is late and low (transient lag), which the model on the
    recording's ramp carries; a steady-state model would misread it as more damping."""
    rig = tr.machine(UNBALANCE)
    m = tr.measured(rig, tr.run_up([rig], band=(95.0, 150.0), rate=30.0, seeds=[7])[0])
    assert m.ramp.alpha == pytest.approx(30.0)
    _check_unbalance_and_zeta(fit(FitProblem(table1, list(UNBALANCE), [m]), starts=1).intervals(), UNBALANCE)
