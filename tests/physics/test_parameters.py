"""The rig parameter set: Table 1 loads, and every kind of bad input fails with a clear message.

A good message names the dotted key, the offending value and the allowed range (or choices).
"""
import math
import re

import pytest

from ersfd_rig.physics.parameters import (DEFAULT_CONFIG, ParameterError, load_parameters,
                                          parse_overrides, read_yaml)


def test_table1_loads_with_the_papers_values():
    p = load_parameters()
    r, d = p.rotor, p.damper
    assert (r.mass, r.inertia_diametral, r.inertia_polar) == (643.0, 15.0, 30.0)
    assert (r.l1, r.l2, r.l3) == (0.28, 1.28, 0.62)
    assert p.supports.stiffness == (1.0e6, 3.0e6, 6.0e6)
    assert (d.clearance, d.radius, d.length, d.viscosity) == (3.0e-4, 0.265, 0.015, 6.76e-3)
    assert p.unbalance.delta == 3.5e-3
    assert p.support_z == pytest.approx((1.56, 1.28, -0.62), abs=1e-15)
    assert p.station_z("damper") == 1.28 and p.station_z("disk") == 0.0


def test_replace_and_overrides_change_one_key_and_keep_the_rest():
    p = load_parameters()
    q = p.replace(**{"damper.type": "sfd", "probes.0.noise": 1e-6})
    assert q.damper.type == "sfd" and q.probes[0].noise == 1e-6
    assert q.rotor == p.rotor and p.damper.type == "ersfd"
    over = parse_overrides(["supports.stiffness=[2e6, 3e6, 6e6]", "supports.damping=[100, 200, 300]"])
    s = load_parameters(None, over).supports
    assert s.stiffness == (2e6, 3e6, 6e6) and s.damping == (100.0, 200.0, 300.0)


def _message(overrides=None, source=None) -> str:
    with pytest.raises(ParameterError) as info:
        load_parameters(source, overrides)
    return str(info.value)


@pytest.mark.parametrize("key, value, why, allowed", [
    ("rotor.mass", -1.0, "out of range", "(0, 1e+06] kg"),
    ("rotor.mass", 0.0, "out of range", "(0, 1e+06] kg"),
    ("damper.clearance", 0.5, "out of range", "(0, 0.1] m"),
    ("damper.eps_max", 0.2, "out of range", "[0.5, 0.9999]"),
    ("damper.clearance", math.nan, "not finite", "(0, 0.1] m"),
    ("supports.zeta1", math.inf, "not finite", "[0, 1]"),
    ("rotor.mass", "heavy", "not a number", "(0, 1e+06] kg"),
    ("rotor.mass", True, "not a number", "(0, 1e+06] kg"),
    ("rotor.mass", None, "empty", "(0, 1e+06] kg"),
    ("bearing.n_elements", 12.5, "not a whole number", "[3, 200]"),
    ("damper.type", "journal", "not allowed", "one of ersfd, sfd"),
    ("supports.stiffness", [1e6, 3e6], "must be a list of 3 numbers", "(0, 1e+12] N/m"),
])
def test_bad_values_name_key_value_and_range(key, value, why, allowed):
    text = _message({key: value})
    assert key in text and why in text and allowed in text, text
    assert repr(value) in text or str(value) in text, text


def test_bad_list_element_names_its_index():
    text = _message({"supports.stiffness": [1e6, -3e6, 6e6]})
    assert "supports.stiffness[1] = -3000000.0" in text and "out of range" in text


def test_nan_from_a_set_option_is_rejected():
    text = _message(parse_overrides(["damper.viscosity=.nan"]))
    assert "damper.viscosity" in text and "nan" in text and "not finite" in text


def test_missing_key_names_key_and_range(tmp_path):
    data = read_yaml(DEFAULT_CONFIG)
    del data["damper"]["clearance"]
    text = _message(source=data)
    assert "damper.clearance is missing" in text and "(0, 0.1] m" in text


def test_missing_section_and_unknown_keys():
    data = read_yaml(DEFAULT_CONFIG)
    del data["unbalance"]
    assert "section unbalance is missing" in _message(source=data)
    data = read_yaml(DEFAULT_CONFIG)
    data["damper"]["clearence"] = 3e-4
    text = _message(source=data)
    assert "unknown parameter damper.clearence" in text and "clearance" in text
    data = read_yaml(DEFAULT_CONFIG)
    data["gearbox"] = {}
    assert "unknown parameter section gearbox" in _message(source=data)
    assert "unknown parameter damper.clearence" in _message({"damper.clearence": 1e-4})
    assert "unknown parameter probes.7.noise" in _message({"probes.7.noise": 0.0})


@pytest.mark.parametrize("item, fragment", [
    ("damper.clearance", "expected KEY=VALUE"),
    ("=3", "expected KEY=VALUE"),
    ("supports.stiffness=[1e6, 3e6", "not valid YAML"),
])
def test_bad_set_syntax(item, fragment):
    with pytest.raises(ParameterError, match=re.escape(fragment)) as info:
        parse_overrides([item])
    assert repr(item) in str(info.value)


def test_bad_probe_station_and_cross_checks():
    text = _message({"probes.0.station": "gearbox"})
    assert "probes.0.station = 'gearbox'" in text and "damper, disk" in text
    text = _message({"rotor.inertia_polar": 31.0})
    assert "rotor.inertia_polar = 31" in text and "2 J_d = 30" in text
    text = _message({"operation.speed_range": [185.0, 160.0]})
    assert "operation.speed_range" in text and "increasing" in text
    text = _message({"bearing.outer_race_radius": 0.03})
    assert "bearing.outer_race_radius = 0.03 m" in text


def test_bad_files(tmp_path):
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        load_parameters(tmp_path / "absent.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("rotor: [1, 2\n")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_parameters(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ParameterError, match="must hold a mapping"):
        load_parameters(bad)


def test_probe_channels_follow_the_probe_pairs_in_block_order():
    """Two channels per probe pair, x then y: name, axial z of its station, angle in rad."""
    p = load_parameters()
    names, z, angles = p.probe_channels()
    assert len(names) == len(z) == len(angles) == 2 * len(p.probes)
    for i, probe in enumerate(p.probes):
        assert names[2 * i:2 * i + 2] == [f"{probe.name}_x", f"{probe.name}_y"]
        assert z[2 * i] == z[2 * i + 1] == p.station_z(probe.station)
        assert angles[2 * i] == math.radians(probe.angle_x_deg) and angles[2 * i + 1] == math.radians(probe.angle_y_deg)
    assert names[:2] == ["damper_x", "damper_y"] and z[0] == p.rotor.l2           # Table 1 default: damper first
