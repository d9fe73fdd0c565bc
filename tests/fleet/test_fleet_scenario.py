"""FLEET.yaml to per-rig timelines: seeded spreads, scheduled and random faults, parts."""
import math

import numpy as np
import pytest
import yaml

from ersfd_rig.fleet.scenario import fleet_timelines, parse_part, part_indices, rig_parameters, rig_timeline
from ersfd_rig.fleet.schema import fleet_of, load_fleet, parse_fleet
from ersfd_rig.physics.parameters import ParameterError, load_parameters

BASE = load_parameters()


def test_spread_rigs_are_seeded_and_independent_of_fleet_size():
    small, large = fleet_of(3, seed=5), fleet_of(40, seed=5)
    for i in range(3):
        a = rig_parameters(small, BASE, i, small.rigs[i])
        b = rig_parameters(large, BASE, i, large.rigs[i])
        assert a == b
    assert rig_parameters(fleet_of(3, seed=6), BASE, 0, small.rigs[0]) != rig_parameters(small, BASE, 0, small.rigs[0])


def test_relative_spread_has_its_stated_width():
    """x = x0 (1 + s z), z ~ N(0, 1): over 400 rigs the sample std of x / x0 - 1 is s within 4
    standard errors (s / sqrt(2 n))."""
    spec = parse_fleet({"rigs": 400, "seed": 1, "spreads": {"damper.clearance": {"relative": 0.03}}})
    ratio = np.array([rig_parameters(spec, BASE, i, r).damper.clearance / 3e-4 - 1 for i, r in enumerate(spec.rigs)])
    assert abs(ratio.std(ddof=1) - 0.03) < 4 * 0.03 / math.sqrt(800)
    assert abs(ratio.mean()) < 4 * 0.03 / math.sqrt(400)
    assert np.abs(ratio).max() <= 3 * 0.03 + 1e-12


def test_fleet_file_with_profile_overrides_wear_and_faults(tmp_path):
    path = tmp_path / "FLEET.yaml"
    path.write_text(yaml.safe_dump({
        "seed": 3, "duration": 120.0,
        "profiles": {"duty": [{"ramp": {"to": 170.0, "duration": 20.0}}, {"hold": {"duration": 60.0}}, {"trip": {}}]},
        "profile": "duty",
        "wear": {"unbalance_growth": {"rate": 1e-6}, "update_interval": 30.0},
        "rigs": [{"name": "north", "overrides": {"damper.clearance": 2.8e-4},
                  "faults": [{"at": 50.0, "fault": "rub:clearance=2e-4"}]},
                 {"name": "south", "wear": {}}]}))
    north, south = fleet_timelines(load_fleet(path))
    assert north.params.damper.clearance == 2.8e-4
    kinds = [(e.time, e.event) for e in north.events]
    assert kinds == [(0.0, "start"), (0.0, "ramp"), (20.0, "hold"), (30.0, "wear"), (50.0, "fault"),
                     (60.0, "wear"), (80.0, "trip"), (90.0, "wear"), (120.0, "wear")]
    fault = [e for e in north.events if e.event == "fault"][0]
    assert fault.fault.kind == "rub" and fault.values["clearance"] == 2e-4
    wear = [e for e in north.events if e.event == "wear"]
    assert wear[-1].values["unbalance.delta"] == pytest.approx(north.params.unbalance.delta + 120e-6)
    assert [e.event for e in south.events] == ["start", "ramp", "hold", "trip"]
    assert north.speed(80.0 + 60.0) == pytest.approx((170.0 + 4.0) * math.exp(-1.0) - 4.0)


def test_random_faults_are_a_poisson_process():
    """Mean count per rig = window / mean_interval; over 200 rigs within 4 standard errors."""
    spec = parse_fleet({"rigs": 200, "seed": 2, "duration": 1000.0,
                        "random_faults": {"mean_interval": 250.0, "kinds": ["rub:clearance=2e-4", "oil_loss:duration=5"],
                                          "window": [100.0, 900.0]}})
    counts, times, kinds = [], [], set()
    for i in range(len(spec.rigs)):
        faults = [e for e in rig_timeline(spec, BASE, i).events if e.event == "fault"]
        counts.append(len(faults))
        times += [e.time for e in faults]
        kinds |= {e.fault.kind for e in faults}
    expected = 800.0 / 250.0
    assert abs(np.mean(counts) - expected) < 4 * math.sqrt(expected / 200)
    assert min(times) >= 100.0 and max(times) <= 900.0
    assert kinds == {"rub", "oil_loss"}


def test_parts_split_the_fleet_once_and_evenly():
    for count in (1, 7, 32):
        for n in (1, 2, 3, 5):
            parts = [part_indices(count, k, n) for k in range(1, n + 1)]
            flat = sorted(i for p in parts for i in p)
            assert flat == list(range(count))
            assert max(map(len, parts)) - min(map(len, parts)) <= 1
    spec = fleet_of(5, seed=9)
    whole = {t.name: t.params for t in fleet_timelines(spec)}
    for k in (1, 2):
        for t in fleet_timelines(spec, part=(k, 2)):
            assert whole[t.name] == t.params
    assert parse_part("2/3") == (2, 3)
    for bad in ("0/2", "3/2", "a/b", "2"):
        with pytest.raises(ParameterError, match=r"--part = .*allowed: K/N"):
            parse_part(bad)


def test_schema_errors_name_the_key():
    cases = [({"rigs": 0}, r"fleet rigs = 0; allowed: a count in \[1, 4096\]"),
             ({"rigs": [{"name": "a"}, {"name": "a"}]}, r"rigs\[\].name = 'a'"),
             ({"rigs": [{"name": "9x"}]}, r"rigs\[0\].name = '9x'; allowed: a rig's ROS namespace: tokens"),
             ({"rigs": [{"name": ""}]}, r"rigs\[0\].name = ''; allowed: a rig's ROS namespace"),
             ({"rigs": 1, "colour": 1}, r"fleet colour = 1"),
             ({"rigs": 1, "profile": "nope"}, r"profile of rig00 = 'nope'"),
             ({"rigs": [{"faults": [{"at": 1, "fault": "rub:clearance=1e-4@time=3"}]}]}, r"without @"),
             ({"rigs": 1, "duration": -1}, r"fleet duration = -1; allowed: a number in \[0, 1e\+09\] s")]
    for data, message in cases:
        with pytest.raises(ParameterError, match=message):
            parse_fleet(data)
    with pytest.raises(ParameterError, match=r"rig rig00: fault 'rub:gap=1'"):
        fleet_timelines(parse_fleet({"rigs": [{"faults": [{"at": 1, "fault": "rub:gap=1"}]}]}))
    with pytest.raises(ParameterError, match=r"spreads key 'damper.gap'"):
        fleet_timelines(parse_fleet({"rigs": 1, "spreads": {"damper.gap": {"relative": 0.1}}}))


def test_the_documented_example_fleet_builds():
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "docs" / "fleet_example.yaml"
    rigs = fleet_timelines(load_fleet(path))
    assert [r.name for r in rigs] == ["north", "south", "east", "west"]
    south = rigs[1]
    assert [s.kind for s in south.profile.segments] == ["ramp", "hold", "change", "hold", "coast", "ramp", "hold"]
    east = [e for e in rigs[2].events if e.event == "fault" and e.time == 1200.0]
    assert east and east[0].fault.kind == "blade_loss"
    assert sum(e.event == "wear" for e in rigs[0].events) == 360
    assert [e for e in rigs[3].events if e.event == "wear"][-1].values.keys() == {"damper.clearance"}
