"""The rig namespace rule and the names under it, checked against rclpy's own validators (rcl's
rmw_validate_namespace), the other side of the rule."""
import pytest
from rclpy.exceptions import InvalidNamespaceException
from rclpy.validate_namespace import validate_namespace

from ersfd_rig.recording import rig_namespace as rn

CANDIDATES = ["rig_a", "/rig_a", "fleet/rig_07", "a", "_x", "RigA", "", "/",
              "7rig", "rig-a", "rig a", "rig__a", "rig/", "/rig//a", "rig/9", "~rig", "{ns}", "rig.a",
              "ü", "a" * 201]


def rclpy_accepts(name: str) -> bool:
    try:
        validate_namespace(name if name.startswith("/") else "/" + name)
    except InvalidNamespaceException:
        return False
    return True


@pytest.mark.parametrize("name", CANDIDATES)
def test_the_rule_is_rclpys(name):
    """rclpy accepts '/' (the root) and names up to 255 characters; the rig takes '' and '/' as no
    namespace and keeps 55 characters for its topic names. Beyond that, the verdicts agree; ROS
    also forbids '__' in a name (the design article's rule), which the rig refuses too."""
    ours = True
    try:
        rn.check_namespace(name)
    except ValueError as exc:
        ours = False
        assert f"namespace = {name!r}" in str(exc) and "letters, digits and '_'" in str(exc)
    expected = rclpy_accepts(name) and "__" not in name and len(name) <= rn.MAX_LENGTH
    assert ours == expected, name


def test_names_under_a_namespace_and_without_one():
    assert rn.check_namespace("/rig_a") == "rig_a"
    assert rn.topic("rig_a", "probes") == "/rig_a/probes" and rn.topic("", "probes") == "/probes"
    assert rn.clock_topic("rig_a") == "/rig_a/clock" and rn.clock_topic("") == "/clock"
    assert rn.ros_arguments("rig_a") == ["-r", "__ns:=/rig_a", "-r", "/clock:=/rig_a/clock"]
    assert rn.ros_arguments("") == []
    assert rn.status_name("rig_a", "analysis") == "rig_a/analysis" and rn.status_name("", "analysis") == "analysis"
    assert rn.hardware_id("rig_a") != rn.hardware_id("rig_b") != rn.hardware_id("")
    assert rn.logger_name("fleet/rig_a", "ramp_controller") == "fleet.rig_a.ramp_controller"
    assert rn.in_namespace("rig_a", "/rig_a/probes") and not rn.in_namespace("rig_a", "/rig_ab/probes")
    assert not rn.in_namespace("rig_a", "/diagnostics") and rn.in_namespace("", "/rig_b/probes")
    assert rn.relative("rig_a", "/rig_a/forces/support1") == "forces/support1"


def test_choosing_one_rig_of_a_recording():
    assert rn.namespaces_of(["/a/probes", "/b/probes", "/fleet/c/probes", "/b/probes"]) == ["a", "b", "fleet/c"]
    assert rn.namespaces_of(["/probes"]) == [""]
    assert rn.choose_namespace(["a"], None, "x.mcap") == "a"
    assert rn.choose_namespace(["a", "b"], "/b", "x.mcap") == "b"
    assert rn.choose_namespace([""], None, "x.mcap") == ""
    with pytest.raises(ValueError, match=r"x.mcap holds 2 rigs \(/, b\): choose one with --namespace NAME"):
        rn.choose_namespace(["", "b"], None, "x.mcap")
    with pytest.raises(ValueError, match=r"--namespace 'c': x.mcap holds no rig under /c; rig namespaces in it: a, b"):
        rn.choose_namespace(["a", "b"], "c", "x.mcap")
    with pytest.raises(ValueError, match="not a valid ROS namespace"):
        rn.choose_namespace(["a"], "9a", "x.mcap")
