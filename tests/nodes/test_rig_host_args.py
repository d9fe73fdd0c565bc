"""The rig host's command line and parameter file, without starting ROS."""
import pytest
import yaml

from ersfd_rig.nodes.rig_host import parse_rigs
from ersfd_rig.ros.launcher import HostSpec


def test_rig_names_are_checked():
    assert parse_rigs("rig00, rig01,/rig_b") == ["rig00", "rig01", "rig_b"]
    assert parse_rigs("site_a/rig1,site_b/rig1") == ["site_a/rig1", "site_b/rig1"]   # a fleet's nested names
    for bad in ("", "rig0,rig0", "0rig", "rig-1", "a,,b b", "a/0b", "a//b", "a__b"):
        with pytest.raises(ValueError, match="--rigs"):
            parse_rigs(bad)


def test_host_parameter_file_names_each_rigs_node_and_has_no_aliases():
    shared = {"required_consumers": ["analysis"], "real_time_factor": 1.0}
    spec = HostSpec("simulators", "simulator", {"a": {}, "b": {"rig_overrides": ["unbalance.delta=7e-3"]}}, shared)
    text = yaml.safe_dump(spec.parameters_document())
    assert "&id" not in text and "*id" not in text     # rcl's parser refuses YAML aliases
    doc = yaml.safe_load(text)
    assert doc["/a/simulator"]["ros__parameters"] == shared
    assert doc["/b/simulator"]["ros__parameters"] == {**shared, "rig_overrides": ["unbalance.delta=7e-3"]}
    cmd = spec.command("P.yaml")
    assert cmd[1:] == ["-m", "ersfd_rig.nodes.rig_host", "--node", "simulator", "--rigs", "a,b", "--ros-args",
                       "--params-file", "P.yaml"]
