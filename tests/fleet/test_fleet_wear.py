"""Wear laws by their closed forms; the oil law through Walther's viscosity."""
import math

import pytest

from ersfd_rig.fleet.viscosity import iso_vg_oil
from ersfd_rig.fleet.wear import parse_wear
from ersfd_rig.physics.parameters import ParameterError, load_parameters

BASE = load_parameters()


def test_linear_growths_and_update_steps():
    wear = parse_wear({"unbalance_growth": {"rate": 1e-7}, "clearance_growth": {"rate": 2e-11},
                       "update_interval": 60.0})
    v = wear.values(BASE, 3600.0)
    assert v["unbalance.delta"] == pytest.approx(3.5e-3 + 3.6e-4, rel=1e-12)
    assert v["damper.clearance"] == pytest.approx(3.0e-4 + 7.2e-8, rel=1e-12)
    updates = wear.updates(BASE, 600.0)
    assert [t for t, _ in updates] == [60.0 * k for k in range(1, 11)]
    assert "damper.viscosity" not in v


def test_oil_warms_first_order_and_viscosity_follows():
    wear = parse_wear({"oil_temperature": {"start": 40.0, "end": 70.0, "time_constant": 600.0, "grade": "VG46"}})
    oil = iso_vg_oil("VG46")
    assert wear.oil.temperature(600.0) == pytest.approx(70.0 - 30.0 * math.exp(-1.0))
    assert wear.values(BASE, 0.0)["damper.viscosity"] == pytest.approx(oil.dynamic_viscosity(40.0))
    assert wear.values(BASE, 1e6)["damper.viscosity"] == pytest.approx(oil.dynamic_viscosity(70.0), rel=1e-9)


def test_no_wear_gives_no_updates():
    assert parse_wear(None).updates(BASE, 1e4) == []


def test_bad_wear_names_key_value_unit_range():
    with pytest.raises(ParameterError, match=r"wear.unbalance_growth.rate = -1 kg m/s; allowed: a number in \[0, 0.01\]"):
        parse_wear({"unbalance_growth": {"rate": -1}})
    with pytest.raises(ParameterError, match=r"wear: law 'rust' unknown"):
        parse_wear({"rust": {}})
    with pytest.raises(ParameterError, match=r"oil temperature = 199 C.*below the 2 mm\^2/s"):
        parse_wear({"oil_temperature": {"start": 40.0, "end": 199.0, "time_constant": 10.0, "grade": "VG10"}})


def test_a_wear_step_as_a_fault_brings_the_rig_to_the_laws_values():
    from ersfd_rig.fleet.wear import wear_fault
    from ersfd_rig.physics.faults import FaultSchedule
    wear = parse_wear({"unbalance_growth": {"rate": 1e-7}, "clearance_growth": {"rate": 1e-11},
                       "oil_temperature": {"start": 40.0, "end": 60.0, "time_constant": 300.0}})
    schedule = FaultSchedule(BASE)
    values = wear.values(BASE, 600.0)
    schedule.add(wear_fault(values))
    _, rig = schedule.step(600.0, 170.0)
    assert rig.unbalance.delta == pytest.approx(values["unbalance.delta"], rel=1e-12)
    assert rig.damper.clearance == pytest.approx(values["damper.clearance"], rel=1e-12)
    assert rig.damper.viscosity == pytest.approx(values["damper.viscosity"], rel=1e-12)
