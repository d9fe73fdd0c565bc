"""How ``ros/fleet_launch`` turns a fleet's rigs into processes, without starting them.

The truth for each rig is its own plan (``fleet_timelines``): the parameters file a host hands
each hosted node must load back to that rig's parameters, the node parameters the host's
lock-step needs equal (sample_rate, block_duration, start, rtol, the pace) must be one value
for all rigs, and rigs whose probe stations differ must be refused by the host layout."""
import pytest
import yaml

from ersfd_rig.fleet.scenario import fleet_timelines
from ersfd_rig.fleet.schema import fleet_of, load_fleet
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.ros.fleet_launch import FLEET_BLOCK_RATE, block_wall_period, fleet_processes, host_refusal
from ersfd_rig.ros.launcher import HostSpec, NodeSpec

LOCK_STEP = ("sample_rate", "block_duration", "start", "rtol", "real_time_factor", "block_wall_period")


def test_hosts_layout_is_two_processes_whose_nodes_load_each_rigs_plan(tmp_path):
    timelines = fleet_timelines(fleet_of(5, 2, 60.0), 60.0)
    nodes = fleet_processes(timelines, tmp_path, record=None)
    assert [(type(s), s.qualified_name) for s in nodes.specs] == [(HostSpec, "simulator_host"),
                                                                (HostSpec, "analysis_host")]
    for spec in nodes.specs:
        doc = spec.parameters_document()
        assert sorted(doc) == sorted(f"/{t.name}/{spec.kind}" for t in timelines)
        for t in timelines:
            own = doc[f"/{t.name}/{spec.kind}"]["ros__parameters"]
            assert load_parameters(own["rig_file"]) == t.params   # spreads applied, rig by rig
        for key in LOCK_STEP:
            assert len({repr(d["ros__parameters"].get(key)) for d in doc.values()}) == 1, key
    spreads = {load_parameters(p["ros__parameters"]["rig_file"]).damper.clearance
               for p in nodes.specs[0].parameters_document().values()}
    assert len(spreads) == 5   # the rigs do differ where the fleet spreads them


def test_recorders_stay_per_rig_and_per_rig_layout_is_a_pair_per_rig(tmp_path):
    timelines = fleet_timelines(fleet_of(3, 0, 10.0), 10.0)
    hosted = fleet_processes(timelines, tmp_path / "h", record="rig_parameters", foxglove=8765)
    names = [s.qualified_name for s in hosted.specs]
    assert names == ["simulator_host", "analysis_host", "rig00/recorder", "rig01/recorder", "rig02/recorder",
                     "foxglove_bridge"]
    sim = hosted.specs[0].parameters_document()["/rig01/simulator"]["ros__parameters"]
    assert sim["required_consumers"] == ["analysis", "recorder"]
    per_rig = fleet_processes(timelines, tmp_path / "p", layout="per-rig")
    assert all(isinstance(s, NodeSpec) for s in per_rig.specs)
    assert sorted(s.qualified_name for s in per_rig.specs) == sorted(
        f"{t.name}/{k}" for t in timelines for k in ("simulator", "analysis"))
    with pytest.raises(ValueError, match="layout = 'one'; allowed: hosts, per-rig"):
        fleet_processes(timelines, tmp_path / "x", layout="one")


def test_rigs_with_other_probe_stations_are_refused_a_host(tmp_path):
    path = tmp_path / "FLEET.yaml"
    path.write_text(yaml.safe_dump({"rigs": [{"name": "a"}, {"name": "b", "overrides": {"probes.0.station": "support1"}}]}))
    timelines = fleet_timelines(load_fleet(path), 10.0)
    assert "parameter probes" in host_refusal(timelines)
    assert host_refusal(timelines[:1]) is None
    with pytest.raises(ValueError, match="probe stations differ"):
        fleet_processes(timelines, tmp_path, layout="hosts")
    assert len(fleet_processes(timelines, tmp_path, layout="per-rig").specs) == 4


def test_blocks_grow_with_the_part_to_keep_its_message_rate():
    assert block_wall_period(1) == pytest.approx(0.02)
    for n in (4, 16, 32, 64):
        assert n / block_wall_period(n) <= FLEET_BLOCK_RATE + 1e-9
    assert block_wall_period(32) == pytest.approx(0.5)   # bench_fleet's 0.5 s blocks at 32 rigs
