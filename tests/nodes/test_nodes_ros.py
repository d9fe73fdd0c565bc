"""The node processes over real DDS: parameter and goal rejection, cancel, clean SIGINT shutdown."""
import math
import time

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from action_msgs.msg import GoalStatus

from ersfd_msgs.action import RunUp
from diagnostic_msgs.msg import DiagnosticArray
from ersfd_msgs.msg import AmplitudeFrequencyCurve, AmplitudeFrequencyCurveUpdate, BearingForces, RigState, SpeedSetpoint
from ersfd_rig.ros.launcher import NodeSet, NodeSpec, rig_nodes
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, PROBE_QOS, SETPOINT_QOS, STATE_QOS
from ersfd_rig.nodes.action_client import ThreadSafeActionClient
from ersfd_rig.nodes.analysis import UPDATE_QOS
from ros_harness import analysis_status, wait_until

NODE_NAMES = ("simulator", "ramp_controller", "analysis")
HOLD_CHECK = 5.0   # s of simulated time over which a cancelled run's rig must hold its speed


def _sim_seconds(state) -> float:
    return state.sim_time.sec + state.sim_time.nanosec * 1e-9


@pytest.fixture(scope="module")
def node_set(tmp_path_factory):
    specs = rig_nodes(None, [], simulator={"real_time_factor": 5.0, "initial_speed": 50.0},
                      ramp_controller={"settle_time": 0.2}, analysis={"theory_points": 0})
    nodes = NodeSet(specs, tmp_path_factory.mktemp("logs"))
    nodes.start()
    yield nodes
    nodes.stop()


@pytest.fixture
def rig(ros, node_set):
    """The harness with the node set up: a rig state arrived, the action server is ready and the
    analysis node has published its first curve (its subscriptions exist), as ersfd-rig run-up waits."""
    node = ros.node("test_client")
    states = ros.collect("rig_state", RigState, qos=STATE_QOS, node=node)
    curves = ros.collect("amplitude_frequency_curve", AmplitudeFrequencyCurve, qos=LATCHED_QOS, node=node)
    client = ThreadSafeActionClient(node, RunUp, "run_up")   # goals go from the test's thread
    wait_until(lambda: states.messages and curves.messages and client.server_is_ready(), 60.0, "the node set",
               poll=0.05)
    node_set.check()
    return node, states, client


def set_parameter(ros, node, target, name, value):
    client = node.create_client(SetParameters, f"{target}/set_parameters")
    assert client.wait_for_service(timeout_sec=10.0)
    kind = ParameterType.PARAMETER_DOUBLE
    request = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(type=kind, double_value=value))])
    [result] = ros.wait_future(client.call_async(request), 10.0, "set_parameters").results
    return result


def test_invalid_parameter_changes_are_rejected_with_their_reason(ros, rig):
    node, _, _ = rig
    r = set_parameter(ros, node, "simulator", "real_time_factor", -1.0)
    assert not r.successful
    assert "real_time_factor out of range Min: 0.0, Max: 10000.0, value: -1.0" in r.reason, r.reason
    r = set_parameter(ros, node, "simulator", "force_rate", 20_000.0)
    assert not r.successful and "exceeds sample_rate = 10000 Hz" in r.reason, r.reason
    r = set_parameter(ros, node, "simulator", "sample_rate", 5000.0)
    assert not r.successful and "read-only" in r.reason.lower(), r.reason
    r = set_parameter(ros, node, "simulator", "real_time_factor", 8.0)   # a valid change goes through
    assert r.successful


@pytest.mark.parametrize("goal", [
    RunUp.Goal(start_speed=-5.0, end_speed=100.0, ramp_rate=1.0),
    RunUp.Goal(start_speed=50.0, end_speed=math.nan, ramp_rate=1.0),
    RunUp.Goal(start_speed=50.0, end_speed=100.0, ramp_rate=0.0),
    RunUp.Goal(start_speed=50.0, end_speed=100.0, ramp_rate=1e6),
    RunUp.Goal(start_speed=50.0, end_speed=1e4, ramp_rate=1.0),
    RunUp.Goal(start_speed=50.0, end_speed=100.0, ramp_rate=1.0, record=True),   # no recorder running
], ids=["negative", "nan", "zero-rate", "rate-above-max", "above-max-speed", "record-without-recorder"])
def test_impossible_goal_is_rejected(ros, rig, goal):
    _, _, client = rig
    handle = ros.wait_future(client.send_goal_async(goal), 20.0, "goal response")   # record: 10 s for a recorder
    assert not handle.accepted


def test_a_record_goal_waits_for_a_recorder_the_controller_has_not_seen_yet(ros, rig, tmp_path):
    """A recorder that is not in the controller's graph when the goal comes (here: its process is
    only starting; under load: discovered by the client before the controller) is waited for."""
    node, _, client = rig
    assert "recorder" not in node.get_node_names()
    with NodeSet([NodeSpec("recorder", "recorder", {"output": str(tmp_path / "bag")})], tmp_path / "logs") as rec:
        sent = time.monotonic()
        handle = ros.wait_future(client.send_goal_async(RunUp.Goal(start_speed=50.0, end_speed=52.0, ramp_rate=2.0,
                                                                   record=True)), 20.0, "goal response")
        waited = time.monotonic() - sent
        rec.check()
        assert handle.accepted, f"rejected after {waited:.2f} s"
        assert waited > 0.2   # the recorder process took this long to come up: the goal waited for it
        ros.wait_future(handle.cancel_goal_async(), 10.0, "cancel response")
        ros.wait_future(handle.get_result_async(), 30.0, "partial result")


def test_cancelled_run_up_holds_speed_and_returns_a_partial_result(ros, rig):
    _, states, client = rig
    feedback = []
    goal = RunUp.Goal(start_speed=50.0, end_speed=150.0, ramp_rate=2.0)
    handle = ros.wait_future(client.send_goal_async(goal, feedback_callback=feedback.append), 10.0, "goal response")
    assert handle.accepted
    wait_until(lambda: any(f.feedback.progress > 0.1 for f in feedback), 30.0, "ramp progress", poll=0.05)
    ros.wait_future(handle.cancel_goal_async(), 10.0, "cancel response")
    wrapped = ros.wait_future(handle.get_result_async(), 30.0, "partial result")
    assert wrapped.status == GoalStatus.STATUS_CANCELED
    result = wrapped.result
    assert not result.success and "cancelled" in result.message
    # the collector has caught up with the rig once two states in a row hold one speed (the ramp
    # at 2 rad/s^2 changes it from one state to the next)
    wait_until(lambda: len(states.messages) >= 2 and states.messages[-1].speed == states.messages[-2].speed,
               10.0, "two states at the held speed", poll=0.05)
    held_state = states.messages[-1]
    held = held_state.speed
    assert f"cancelled at {held:.6g} rad/s" in result.message
    assert 52.0 < held < 140.0                       # stopped part-way up the ramp
    assert len(result.curve.speeds) > 10             # the partial curve up to the cancel
    assert max(result.curve.speeds) <= held + 0.5   # ends at the hold (speed grid cells of 0.1 rad/s)
    later = _sim_seconds(held_state) + HOLD_CHECK
    wait_until(lambda: _sim_seconds(states.messages[-1]) >= later, 30.0, f"{HOLD_CHECK} s more of simulated time",
               poll=0.05)
    assert states.messages[-1].speed == pytest.approx(held, abs=1e-9)


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_curve_updates_rebuild_the_published_curve(ros, rig):
    """Merging the changed cells of the AmplitudeFrequencyCurveUpdates of a run-up up to a full
    curve's stamp, as a client would, gives exactly that AmplitudeFrequencyCurve, cell by cell."""
    node, _, client = rig
    updates = ros.collect("amplitude_frequency_curve_updates", AmplitudeFrequencyCurveUpdate, qos=UPDATE_QOS,
                          node=node)
    curves = ros.collect("amplitude_frequency_curve", AmplitudeFrequencyCurve, qos=LATCHED_QOS, node=node)
    # volatile topic: be matched before the run starts, or its first update (sequence 0) is not ours
    # matched on both sides once an update of the spinning rig (it holds a speed) has arrived
    wait_until(lambda: updates.subscription.get_publisher_count() > 0 and updates.messages, 30.0,
               "an update from the update publisher", poll=0.05)
    goal = RunUp.Goal(start_speed=60.0, end_speed=70.0, ramp_rate=2.0)
    handle = ros.wait_future(client.send_goal_async(goal), 10.0, "goal response")
    assert handle.accepted
    wrapped = ros.wait_future(handle.get_result_async(), 60.0, "run-up result")
    assert wrapped.result.success, wrapped.result.message
    # the rig holds 70 rad/s: curves and updates go on (that cell grows); take a curve published
    # after the result, so that the run's last updates are older than it
    done = len(curves.messages)
    wait_until(lambda: len(curves.messages) > done, 10.0, "a full curve after the run", poll=0.05)
    curve = curves.messages[-1]
    wait_until(lambda: stamp_ns(updates.messages[-1]) >= stamp_ns(curve), 10.0, "updates past the last curve")
    i = max(k for k, u in enumerate(updates.messages) if u.sequence == 0)    # this run's first update
    run = [u for u in updates.messages[i:] if stamp_ns(u) <= stamp_ns(curve)]
    assert [u.sequence for u in run] == list(range(len(run)))               # none missed
    assert len(run) > 10                                                    # live, not one at the end
    held = {}
    for u in run:
        assert list(u.cells) == sorted(u.cells) and len(u.speeds) == len(u.cells) == len(u.revolution_counts)
        assert u.speed_resolution == 0.1
        for j, cell in enumerate(u.cells):
            held[cell] = (u.speeds[j], u.revolution_counts[j],
                          [(c.amplitude_1x[j], c.phase_1x[j], c.amplitude_2x[j], c.phase_2x[j]) for c in u.channels])
    cells = sorted(held)
    assert [held[c][0] for c in cells] == list(curve.speeds)
    assert 60.0 - 1e-9 <= curve.speeds[0] and curve.speeds[-1] <= 70.1 and len(cells) > 50   # 1e-9: round-off of a mean speed
    for k, ch in enumerate(curve.channels):
        assert [held[c][2][k] for c in cells] == list(zip(ch.amplitude_1x, ch.phase_1x, ch.amplitude_2x,
                                                          ch.phase_2x))
    assert sum(held[c][1] for c in cells) == run[-1].revolutions


def test_a_reader_that_matches_after_the_ramp_still_gets_its_ramp_set_point(ros, rig):
    """The analysis node's curve starts at the RAMP set-point, and under load its subscription can
    match the controller's publisher after the ramp (at max pace a ramp lasts a tenth of a wall
    second; discovery can take a second): the controller keeps the goal's set-points for a reader
    that matches late, not only the latest (the DWELL that followed the RAMP)."""
    node, _, client = rig
    goal = RunUp.Goal(start_speed=60.0, end_speed=62.0, ramp_rate=2.0)
    handle = ros.wait_future(client.send_goal_async(goal), 10.0, "goal response")
    assert handle.accepted
    wrapped = ros.wait_future(handle.get_result_async(), 60.0, "run-up result")
    assert wrapped.result.success, wrapped.result.message
    late = ros.collect("speed_setpoint", SpeedSetpoint, qos=SETPOINT_QOS, node=node)
    # the writer's history holds the module's earlier goals too, and comes in order, possibly in
    # several bursts: wait for this goal's DWELL, the newest set-point, not for any DWELL
    end = (SpeedSetpoint.PHASE_DWELL, 62.0)
    wait_until(lambda: late.messages and (late.messages[-1].phase, late.messages[-1].speed) == end, 10.0,
               "the goal's set-points", poll=0.05)
    assert [(m.phase, m.speed) for m in late.messages[-2:]] == [(SpeedSetpoint.PHASE_RAMP, 62.0),
                                                                 (SpeedSetpoint.PHASE_DWELL, 62.0)]


def test_a_malformed_force_block_is_rejected_and_the_analysis_goes_on(ros, rig, node_set):
    """A BearingForces block whose arrays do not fit its sample count (a foreign publisher's) is
    counted in the analysis node's diagnostics as rejected; the node keeps publishing curves."""
    node, _, _ = rig
    diagnostics = ros.collect("/diagnostics", DiagnosticArray, qos=STATE_QOS, node=node)
    bad = ros.own(node.create_publisher(BearingForces, "bearing_forces", PROBE_QOS))
    wait_until(lambda: bad.get_subscription_count() > 0, 10.0, "the analysis node's force subscription")

    def rejected():
        if any(int(s["rejected_blocks"]) > 0 for s in map(analysis_status, list(diagnostics.messages)) if s):
            return True
        bad.publish(BearingForces(sample_rate=50.0, samples=3, damper_force_radial=[1.0]))
        return False

    wait_until(rejected, 15.0, "a rejected block in the diagnostics", poll=0.2)
    before = len(diagnostics.messages)
    wait_until(lambda: len(diagnostics.messages) > before + 2, 10.0, "more diagnostics after the bad block")
    node_set.check()                                  # every node process still running


def test_nodes_shut_down_cleanly_on_sigint(node_set):
    started = time.monotonic()
    codes = node_set.stop(grace=10.0)
    assert time.monotonic() - started < 10.0, "a node needed SIGTERM/SIGKILL"
    assert codes == {name: 0 for name in NODE_NAMES}, "\n".join(   # a crash's stacks (faulthandler) are in its log
        f"--- {name} exited {code}:\n{node_set.process(name).log_tail(60)}" for name, code in codes.items() if code)
    for name in NODE_NAMES:
        log = node_set.process(name).log_path.read_text()
        assert "Traceback" not in log and "terminate called" not in log and "Error" not in log, log
