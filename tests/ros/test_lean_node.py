"""LeanNode with real rclpy (the session's isolated domain): its publishers and subscriptions,
its /parameter_events publisher and its /clock subscription add no waitables to the wait set,
where rclpy's Node adds two event handlers per entity; event callbacks given explicitly are
kept and fire; and the rig's nodes and client nodes are LeanNodes."""
import time

import pytest
import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

from ersfd_rig.ros.lean_node import LeanNode

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _with_entities(cls, context, name):
    node = cls(name, context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    node.create_publisher(Float64, "lean_node_a", RELIABLE)
    node.create_subscription(Float64, "lean_node_b", lambda msg: None, RELIABLE)
    return node


def test_a_lean_node_adds_no_event_handlers_where_rclpy_adds_them(context):
    plain = _with_entities(Node, context, "plain_node")
    lean = _with_entities(LeanNode, context, "lean_node")
    try:
        # the control: rclpy's own Node gives its publisher, subscription, /parameter_events
        # publisher and /clock subscription event handlers of their own
        assert len(list(plain.waitables)) >= 4
        assert list(lean.waitables) == []
        assert len(list(lean.publishers)) == len(list(plain.publishers)) == 2     # with /parameter_events
        assert len(list(lean.subscriptions)) == len(list(plain.subscriptions)) == 2   # with /clock
    finally:
        plain.destroy_node()
        lean.destroy_node()


def test_event_callbacks_given_to_a_lean_node_are_kept_and_fire(context):
    publisher_node = LeanNode("lean_node_offers_best_effort", context=context)
    subscriber_node = LeanNode("lean_node_asks_reliable", context=context)
    policies = []
    publisher_node.create_publisher(Float64, "lean_node_mismatch", BEST_EFFORT)
    subscriber_node.create_subscription(
        Float64, "lean_node_mismatch", lambda msg: None, RELIABLE,
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=lambda event: policies.append(event.last_policy_kind),
                                                   use_default_callbacks=False))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(publisher_node)
    executor.add_node(subscriber_node)
    try:
        assert len(list(subscriber_node.waitables)) == 1
        deadline = time.monotonic() + 10.0
        while not policies and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert policies, "no incompatible-QoS event within 10 s"
        assert "RELIABILITY" in str(policies[0])
    finally:
        executor.shutdown()
        publisher_node.destroy_node()
        subscriber_node.destroy_node()


def test_the_rigs_nodes_and_clients_are_lean():
    from ersfd_rig.nodes.analysis import Analysis
    from ersfd_rig.nodes.foxglove_bridge import FoxgloveBridge
    from ersfd_rig.nodes.ramp_controller import RampController
    from ersfd_rig.nodes.recorder import Recorder
    from ersfd_rig.nodes.simulator import Simulator
    from ersfd_rig.ros.spin_thread import SpinThread

    for cls in (Analysis, FoxgloveBridge, RampController, Recorder, Simulator):
        assert issubclass(cls, LeanNode), cls
    spin = SpinThread("lean_node_client")
    try:
        assert isinstance(spin.node, LeanNode)
        assert list(spin.node.waitables) == []
    finally:
        spin.close()
