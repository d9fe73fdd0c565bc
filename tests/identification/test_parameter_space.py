"""The fitted keys: which are accepted, how each is moved, and the clear errors for the rest."""
import math

import pytest

from ersfd_rig.identification.parameter_space import LOG, PERIODIC, SCALE_SPAN, ParameterSpace, wrap_phase
from ersfd_rig.physics.parameters import ParameterError, load_parameters


def test_the_issue_keys_are_accepted_with_their_coordinates(table1):
    keys = ["unbalance.delta", "unbalance.phase", "supports.zeta1", "supports.stiffness.1", "damper.viscosity",
            "damper.clearance", "rotor.mass"]
    space = ParameterSpace(table1, keys)
    kinds = {k.name: k.coordinate for k in space.keys}
    assert kinds["unbalance.phase"] == PERIODIC
    assert all(kinds[k] == LOG for k in keys if k != "unbalance.phase")
    k2 = next(k for k in space.keys if k.name == "supports.stiffness.1")
    assert k2.start == 3.0e6 and math.isclose(k2.lower, 3.0e6 / SCALE_SPAN) and math.isclose(k2.upper, 3.0e7)
    high = ParameterSpace(load_parameters(None, {"supports.zeta1": 0.5}).to_dict(), ["supports.zeta1"]).keys[0]
    assert high.upper == 1.0 and high.lower == pytest.approx(0.05)   # the schema's range caps the span
    # coordinates round-trip and the overrides load as a rig
    x = space.x0 + 0.1
    params = load_parameters(table1, space.overrides(x))
    assert math.isclose(params.supports.stiffness[1], 3.0e6 * math.exp(0.1))
    assert math.isclose(params.unbalance.phase, 0.1)


def test_several_recordings_get_their_own_unbalance(table1):
    space = ParameterSpace(table1, ["damper.viscosity", "unbalance.delta", "unbalance.phase"], recordings=2)
    assert space.names == ["damper.viscosity", "unbalance.delta@0", "unbalance.delta@1", "unbalance.phase@0",
                           "unbalance.phase@1"]
    x = space.x0.copy()
    x[2] = math.log(7e-3)
    assert space.overrides(x, 0)["unbalance.delta"] == pytest.approx(3.5e-3)
    assert space.overrides(x, 1)["unbalance.delta"] == pytest.approx(7e-3)


@pytest.mark.parametrize("key, words", [
    ("damper.boss_count", "integer"),
    ("supports.stiffness", "a list"),
    ("supports.model", "a choice"),
    ("probes.0.noise", "no effect"),
    ("operation.speed_range", "no effect"),
    ("damper.nonsense", "unknown"),
    ("supports.stiffness.5", "unknown"),
    ("supports.damping.0", "empty"),
    ("unbalance.masses.0.mass_radius", "plane masses are known"),
])
def test_keys_that_cannot_be_fitted_are_refused_with_the_reason(table1, key, words):
    with pytest.raises(ParameterError, match=words):
        ParameterSpace(table1, [key])


def test_zeta1_has_no_effect_while_the_support_damping_is_given():
    given = load_parameters(None, {"supports.damping": [100.0, 300.0, 600.0]}).to_dict()
    with pytest.raises(ParameterError, match="no effect.*supports.damping"):
        ParameterSpace(given, ["supports.zeta1"])
    assert ParameterSpace(given, ["supports.damping.1"]).keys[0].coordinate == LOG


def test_a_scale_parameter_needs_a_positive_start(table1):
    with pytest.raises(ParameterError, match="must be > 0"):
        ParameterSpace(load_parameters(None, {"unbalance.delta": 0.0}).to_dict(), ["unbalance.delta"])


def test_the_phase_wraps_into_minus_pi_to_pi():
    assert wrap_phase(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_phase(-math.pi) == pytest.approx(math.pi)
    assert wrap_phase(0.3) == pytest.approx(0.3)
